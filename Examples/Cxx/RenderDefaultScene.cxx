// SPDX-License-Identifier: BSD-3-Clause
// Renders the built-in scene (a curvilinear three-quarter annulus of
// hexahedra with an analytic field) with the reference mapper to a PNG.
//
//   RenderDefaultScene [output.png] [size]
#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkHexahedralLatticeSource.h"
#include "vtkHexahedralReferenceMapper.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPNGWriter.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkTimerLog.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <cstdlib>
#include <iostream>

int main(int argc, char* argv[])
{
  const char* output = argc > 1 ? argv[1] : "default.png";
  const int size = argc > 2 ? std::atoi(argv[2]) : 256;

  vtkNew<vtkHexahedralLatticeSource> source;
  source->SetShape(vtkHexahedralLatticeSource::ANNULUS);
  source->SetDimensions(24, 48, 12);
  source->Update();

  double range[2];
  source->GetOutput()->GetPointData()->GetScalars()->GetRange(range);
  const double span = range[1] - range[0];
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(range[0], 0.23, 0.30, 0.75);
  color->AddRGBPoint(range[0] + 0.5 * span, 0.87, 0.87, 0.87);
  color->AddRGBPoint(range[1], 0.71, 0.02, 0.15);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(range[0], 0.0);
  opacity->AddPoint(range[0] + 0.3 * span, 0.2);
  opacity->AddPoint(range[0] + 0.7 * span, 0.5);
  opacity->AddPoint(range[1], 0.9);
  vtkNew<vtkVolume> volume;
  volume->GetProperty()->SetColor(color);
  volume->GetProperty()->SetScalarOpacity(opacity);
  volume->GetProperty()->SetScalarOpacityUnitDistance(0.5);

  vtkNew<vtkCamera> camera;
  camera->SetFocalPoint(0.0, 0.0, 0.5);
  camera->SetPosition(5.0, -6.0, 6.0);
  camera->SetViewUp(0.0, 0.0, 1.0);
  camera->SetClippingRange(1.0, 20.0);

  vtkNew<vtkHexahedralReferenceMapper> mapper;
  mapper->SetInputConnection(source->GetOutputPort());
  vtkNew<vtkImageData> image;
  vtkNew<vtkTimerLog> timer;
  timer->StartTimer();
  mapper->RenderImage(volume, camera, size, size, image);
  timer->StopTimer();
  std::cout << "rendered " << size << "x" << size << " in " << timer->GetElapsedTime() << " s"
            << std::endl;

  // Premultiplied RGBA over black, to 8-bit RGB.
  vtkDataArray* rgba = image->GetPointData()->GetScalars();
  vtkNew<vtkUnsignedCharArray> rgb;
  rgb->SetNumberOfComponents(3);
  rgb->SetNumberOfTuples(rgba->GetNumberOfTuples());
  for (vtkIdType i = 0; i < rgba->GetNumberOfTuples(); ++i)
  {
    for (int c = 0; c < 3; ++c)
    {
      const double v = std::min(std::max(rgba->GetComponent(i, c), 0.0), 1.0);
      rgb->SetComponent(i, c, static_cast<unsigned char>(v * 255.0 + 0.5));
    }
  }
  vtkNew<vtkImageData> picture;
  picture->SetDimensions(size, size, 1);
  picture->GetPointData()->SetScalars(rgb);
  vtkNew<vtkPNGWriter> writer;
  writer->SetFileName(output);
  writer->SetInputData(picture);
  writer->Write();
  return EXIT_SUCCESS;
}
