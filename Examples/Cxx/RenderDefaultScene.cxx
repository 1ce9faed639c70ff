// SPDX-License-Identifier: BSD-3-Clause
// Renders the built-in scene (a curvilinear three-quarter annulus of
// hexahedra with an analytic field) with the mapper to a PNG, and prints the
// frame time and the path it took (the CPU path where OpenGL is software,
// the GPU path otherwise). It needs an OpenGL 3.2 context (a display or Xvfb).
//
//   RenderDefaultScene [output.png] [size]
#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkHexahedralLatticeSource.h"
#include "vtkHexahedralRayCastMapper.h"
#include "vtkNew.h"
#include "vtkPNGWriter.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkTimerLog.h"
#include "vtkWindowToImageFilter.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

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

  vtkNew<vtkHexahedralRayCastMapper> mapper;
  mapper->SetInputConnection(source->GetOutputPort());
  volume->SetMapper(mapper);
  vtkNew<vtkRenderer> renderer;
  renderer->AddVolume(volume);
  renderer->SetActiveCamera(camera);
  vtkNew<vtkRenderWindow> window;
  window->SetOffScreenRendering(1);
  window->SetMultiSamples(0);
  window->SetSize(size, size);
  window->AddRenderer(renderer);

  vtkNew<vtkTimerLog> timer;
  for (int frame = 0; frame < 2; ++frame)
  {
    timer->StartTimer();
    window->Render();
    window->WaitForCompletion();
    timer->StopTimer();
    std::cout << (frame == 0 ? "first frame (packing and upload included) " : "frame ")
              << timer->GetElapsedTime() << " s, " << size << "x" << size << ", "
              << (mapper->GetLastUsedRenderMode() == vtkHexahedralRayCastMapper::GPURenderMode
                     ? "GPU path"
                     : "CPU path")
              << std::endl;
  }

  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->ReadFrontBufferOff();
  vtkNew<vtkPNGWriter> writer;
  writer->SetFileName(output);
  writer->SetInputConnection(grab->GetOutputPort());
  writer->Write();
  return EXIT_SUCCESS;
}
