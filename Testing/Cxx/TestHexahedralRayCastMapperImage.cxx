// SPDX-License-Identifier: BSD-3-Clause
// Image regression test of the GPU mapper: the blunt fin with an opaque
// outline, and the default scene (a non-convex annulus that needs two
// depth-peeling passes) side by side, against Testing/Data/Baseline.
// Accuracy is tested tightly elsewhere (test_gpu_mapper.py); this test
// catches what the image comparison can see: orientation, blending,
// peeling, the scene's depth.
#include "HexRayCastTestUtilities.h"

#include "vtkActor.h"
#include "vtkCamera.h"
#include "vtkHexahedralLatticeSource.h"
#include "vtkHexahedralRayCastMapper.h"
#include "vtkOutlineFilter.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRegressionTestImage.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"

using namespace hexraycast_test;

namespace
{
vtkSmartPointer<vtkVolume> MappedVolume(vtkUnstructuredGrid* grid, double unitDistance)
{
  vtkSmartPointer<vtkVolume> volume = RampVolume(grid, unitDistance);
  vtkNew<vtkHexahedralRayCastMapper> mapper;
  mapper->SetRequestedRenderModeToGPU();
  mapper->SetInputData(grid);
  volume->SetMapper(mapper);
  return volume;
}
} // namespace

int TestHexahedralRayCastMapperImage(int argc, char* argv[])
{
  vtkNew<vtkRenderWindow> window;
  window->SetMultiSamples(0);
  window->SetSize(400, 200);

  // Left: the blunt fin inside its opaque outline.
  auto fin = ReadPlot3D(argc, argv, "bluntfin");
  double bounds[6];
  fin->GetBounds(bounds);
  vtkNew<vtkRenderer> left;
  left->SetViewport(0.0, 0.0, 0.5, 1.0);
  left->AddVolume(MappedVolume(fin, 0.05 * (bounds[1] - bounds[0])));
  vtkNew<vtkOutlineFilter> outline;
  outline->SetInputData(fin);
  vtkNew<vtkPolyDataMapper> outlineMapper;
  outlineMapper->SetInputConnection(outline->GetOutputPort());
  vtkNew<vtkActor> outlineActor;
  outlineActor->SetMapper(outlineMapper);
  outlineActor->GetProperty()->SetColor(1.0, 1.0, 0.2);
  left->AddActor(outlineActor);
  left->GetActiveCamera()->SetPosition(-20.0, -25.0, 20.0);
  left->GetActiveCamera()->SetViewUp(0.0, 0.0, 1.0);
  left->ResetCamera();
  window->AddRenderer(left);

  // Right: the default scene, not convex.
  vtkNew<vtkHexahedralLatticeSource> annulus;
  annulus->SetShape(vtkHexahedralLatticeSource::ANNULUS);
  annulus->SetDimensions(24, 48, 12);
  annulus->Update();
  vtkNew<vtkRenderer> right;
  right->SetViewport(0.5, 0.0, 1.0, 1.0);
  right->AddVolume(MappedVolume(annulus->GetOutput(), 0.5));
  right->GetActiveCamera()->SetPosition(5.0, -6.0, 6.0);
  right->GetActiveCamera()->SetViewUp(0.0, 0.0, 1.0);
  right->ResetCamera();
  window->AddRenderer(right);

  window->Render();
  const int result = vtkRegressionTestImage(window);
  return result == vtkRegressionTester::PASSED ? EXIT_SUCCESS : EXIT_FAILURE;
}
