// SPDX-License-Identifier: BSD-3-Clause
// The float capture written as OpenEXR and read back with the OpenEXR
// library: every value exact in 32-bit float, rows in VTK's order.
#include "HexRayCastTestUtilities.h"

#include "vtkDoubleArray.h"
#include "vtkErrorCode.h"
#include "vtkHexahedralEXRWriter.h"
#include "vtkImageData.h"
#include "vtkTestUtilities.h"

#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>

#include <cstdio>
#include <vector>

using namespace hexraycast_test;

int TestHexahedralEXRWriter(int argc, char* argv[])
{
  const int width = 5, height = 3;
  vtkNew<vtkImageData> image;
  image->SetDimensions(width, height, 1);
  vtkNew<vtkDoubleArray> rgba;
  rgba->SetName("RGBA");
  rgba->SetNumberOfComponents(4);
  rgba->SetNumberOfTuples(width * height);
  for (int i = 0; i < width * height; ++i)
  {
    for (int c = 0; c < 4; ++c)
    {
      rgba->SetComponent(i, c, 0.125 * i + 1e-3 * c + 1.0 / 3.0);
    }
  }
  image->GetPointData()->AddArray(rgba);

  // In the test's output folder (-T).
  char* folder = vtkTestUtilities::GetArgOrEnvOrDefault(
    "-T", argc, argv, "VTK_TEMP_DIR", "Testing/Temporary");
  const std::string path = std::string(folder) + "/TestHexahedralEXRWriter.exr";
  delete[] folder;
  vtkNew<vtkHexahedralEXRWriter> writer;
  writer->SetFileName(path.c_str());
  writer->SetInputData(image);
  writer->Write();
  HRC_CHECK(writer->GetErrorCode() == vtkErrorCode::NoError, "write failed");

  Imf::InputFile file(path.c_str());
  const Imath::Box2i window = file.header().dataWindow();
  HRC_CHECK(window.max.x - window.min.x + 1 == width && window.max.y - window.min.y + 1 == height,
    "data window");
  std::vector<float> channels(4 * width * height);
  Imf::FrameBuffer frame;
  const char* names[4] = { "R", "G", "B", "A" };
  for (int c = 0; c < 4; ++c)
  {
    frame.insert(names[c],
      Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(channels.data() + c * width * height),
        sizeof(float), sizeof(float) * width));
  }
  file.setFrameBuffer(frame);
  file.readPixels(window.min.y, window.max.y);
  int wrong = 0;
  for (int y = 0; y < height; ++y) // file row 0 is the top: VTK row height - 1
  {
    for (int x = 0; x < width; ++x)
    {
      for (int c = 0; c < 4; ++c)
      {
        const float expected =
          static_cast<float>(rgba->GetComponent((height - 1 - y) * width + x, c));
        wrong += channels[c * width * height + y * width + x] == expected ? 0 : 1;
      }
    }
  }
  HRC_CHECK(wrong == 0, wrong << " values differ after the round trip");

  vtkNew<MessageObserver> observer;
  observer->Watch(writer);
  vtkNew<vtkImageData> empty;
  writer->SetInputData(empty);
  writer->Write();
  HRC_CHECK(writer->GetErrorCode() == vtkErrorCode::UnknownError && observer->Errors == 1,
    "an image without RGBA is refused");
  writer->SetInputData(image);
  writer->SetFileName(nullptr);
  writer->Write();
  HRC_CHECK(writer->GetErrorCode() == vtkErrorCode::NoFileNameError && observer->Errors == 2,
    "no file name is refused");
  std::remove(path.c_str());
  return Result("TestHexahedralEXRWriter");
}
