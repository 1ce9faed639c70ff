// SPDX-License-Identifier: BSD-3-Clause
#include "vtkHexahedralEXRWriter.h"

#include "vtkAlgorithm.h"
#include "vtkDataArray.h"
#include "vtkErrorCode.h"
#include "vtkImageData.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>

#include <exception>
#include <vector>

vtkStandardNewMacro(vtkHexahedralEXRWriter);

//------------------------------------------------------------------------------
void vtkHexahedralEXRWriter::Write()
{
  this->SetErrorCode(vtkErrorCode::NoError);
  if (this->GetInputAlgorithm())
  {
    this->GetInputAlgorithm()->Update();
  }
  vtkImageData* image = this->GetInput();
  vtkDataArray* rgba = image ? image->GetPointData()->GetArray("RGBA") : nullptr;
  if (!this->FileName || !rgba || rgba->GetNumberOfComponents() != 4)
  {
    vtkErrorMacro(<< "Need a file name and an input image with a 4-component \"RGBA\" point array.");
    this->SetErrorCode(this->FileName ? vtkErrorCode::UnknownError : vtkErrorCode::NoFileNameError);
    return;
  }
  int dims[3];
  image->GetDimensions(dims);
  const int width = dims[0], height = dims[1];
  // OpenEXR stores the top row first; VTK's first row is the bottom one.
  std::vector<float> pixels(4 * static_cast<size_t>(width) * height);
  for (int y = 0; y < height; ++y)
  {
    for (int x = 0; x < width; ++x)
    {
      for (int c = 0; c < 4; ++c)
      {
        pixels[4 * (static_cast<size_t>(height - 1 - y) * width + x) + c] =
          static_cast<float>(rgba->GetComponent(static_cast<vtkIdType>(y) * width + x, c));
      }
    }
  }
  try
  {
    Imf::Header header(width, height);
    header.compression() = Imf::NO_COMPRESSION;
    Imf::FrameBuffer frame;
    const char* names[4] = { "R", "G", "B", "A" };
    for (int c = 0; c < 4; ++c)
    {
      header.channels().insert(names[c], Imf::Channel(Imf::FLOAT));
      frame.insert(names[c],
        Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pixels.data() + c), 4 * sizeof(float),
          4 * sizeof(float) * width));
    }
    Imf::OutputFile file(this->FileName, header);
    file.setFrameBuffer(frame);
    file.writePixels(height);
  }
  catch (const std::exception& e)
  {
    vtkErrorMacro(<< "Could not write " << this->FileName << ": " << e.what());
    this->SetErrorCode(vtkErrorCode::CannotOpenFileError);
  }
}

//------------------------------------------------------------------------------
void vtkHexahedralEXRWriter::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
}
