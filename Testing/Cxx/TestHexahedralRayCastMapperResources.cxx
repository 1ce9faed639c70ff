// SPDX-License-Identifier: BSD-3-Clause
// The GPU mapper's OpenGL objects, counted in the window's context: changing
// the grid, the array, the transfer function, the precision, the blend mode
// and the capture between frames, and removing the volume and adding it back,
// must not leave objects behind. After one round through every state the
// counts stay the same round after round, and with the volume removed the
// window holds no buffer, texture, vertex array, framebuffer or query of
// the mapper's (programs stay in the window's shader cache, as VTK's own
// mappers leave them).
#include "HexRayCastTestUtilities.h"

#include "vtkCamera.h"
#include "vtkContourValues.h"
#include "vtkDoubleArray.h"
#include "vtkHexahedralLatticeSource.h"
#include "vtkHexahedralRayCastMapper.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtk_glew.h"

#include <array>

using namespace hexraycast_test;

namespace
{
// Object kinds by their glIs* query; programs and shaders share names.
struct ObjectCounts
{
  std::array<int, 7> Count{};
  static constexpr const char* Names[7] = { "buffers", "textures", "vertex arrays",
    "framebuffers", "renderbuffers", "queries", "programs and shaders" };
  bool operator==(const ObjectCounts& other) const { return this->Count == other.Count; }
};

std::ostream& operator<<(std::ostream& os, const ObjectCounts& counts)
{
  for (size_t i = 0; i < counts.Count.size(); ++i)
  {
    os << (i ? ", " : "") << counts.Count[i] << " " << ObjectCounts::Names[i];
  }
  return os;
}

// Every name below `names` that is an object of each kind. Mesa hands out
// names in increasing order, so a bound well above what the test creates
// sees them all.
ObjectCounts CountObjects(vtkRenderWindow* window, GLuint names = 1u << 16)
{
  window->MakeCurrent();
  ObjectCounts counts;
  for (GLuint name = 1; name < names; ++name)
  {
    counts.Count[0] += glIsBuffer(name) ? 1 : 0;
    counts.Count[1] += glIsTexture(name) ? 1 : 0;
    counts.Count[2] += glIsVertexArray(name) ? 1 : 0;
    counts.Count[3] += glIsFramebuffer(name) ? 1 : 0;
    counts.Count[4] += glIsRenderbuffer(name) ? 1 : 0;
    counts.Count[5] += glIsQuery(name) ? 1 : 0;
    counts.Count[6] += (glIsProgram(name) || glIsShader(name)) ? 1 : 0;
  }
  return counts;
}

vtkSmartPointer<vtkUnstructuredGrid> Lattice(int n)
{
  vtkNew<vtkHexahedralLatticeSource> source;
  source->SetDimensions(n, n + 1, n + 2);
  source->Update();
  vtkSmartPointer<vtkUnstructuredGrid> grid = source->GetOutput();
  // A second point array, for selecting another array between frames.
  vtkDataArray* scalars = grid->GetPointData()->GetScalars();
  vtkNew<vtkDoubleArray> other;
  other->SetName("Other");
  other->SetNumberOfTuples(scalars->GetNumberOfTuples());
  for (vtkIdType i = 0; i < scalars->GetNumberOfTuples(); ++i)
  {
    const double s = scalars->GetTuple1(i);
    other->SetValue(i, s * s);
  }
  grid->GetPointData()->AddArray(other);
  return grid;
}

// One round through every state the mapper can change between frames.
void ChangeEverything(vtkRenderWindow* window, vtkRenderer* renderer, vtkVolume* volume,
  vtkHexahedralRayCastMapper* mapper, vtkUnstructuredGrid* grids[2], int round)
{
  for (int g = 0; g < 2; ++g)
  {
    mapper->SetInputData(grids[g]);
    window->Render();
    mapper->SetScalarModeToUsePointFieldData();
    mapper->SelectScalarArray("Other");
    window->Render();
    mapper->SetScalarModeToDefault();
    volume->GetProperty()->GetRGBTransferFunction()->AddRGBPoint(
      0.5, 0.1 * (round % 10), 0.5, 0.9);
    window->Render();
    for (bool fp64 : { true, false })
    {
      mapper->SetUseDoublePrecision(fp64);
      mapper->SetCaptureFloatImage(fp64);
      mapper->SetBlendMode(fp64 ? vtkHexahedralRayCastMapper::COMPOSITE_ISOSURFACE_BLEND
                                : vtkHexahedralRayCastMapper::COMPOSITE_BLEND);
      window->Render();
    }
    renderer->RemoveVolume(volume);
    window->Render();
    renderer->AddVolume(volume);
    window->Render();
  }
}
} // namespace

int TestHexahedralRayCastMapperResources(int, char*[])
{
  vtkNew<vtkRenderWindow> window;
  window->SetMultiSamples(0);
  window->SetSize(64, 48);
  vtkNew<vtkRenderer> renderer;
  window->AddRenderer(renderer);
  window->Render();
  const ObjectCounts empty = CountObjects(window);
  std::cout << "window alone: " << empty << std::endl;

  vtkSmartPointer<vtkUnstructuredGrid> a = Lattice(6), b = Lattice(9);
  vtkUnstructuredGrid* grids[2] = { a, b };
  vtkSmartPointer<vtkVolume> volume = RampVolume(a, 0.3);
  volume->GetProperty()->GetIsoSurfaceValues()->SetValue(0, 0.4);
  vtkNew<vtkHexahedralRayCastMapper> mapper;
  mapper->SetRequestedRenderModeToGPU();
  mapper->SetInputData(a);
  volume->SetMapper(mapper);
  renderer->AddVolume(volume);
  renderer->GetActiveCamera()->SetPosition(2.0, -3.0, 2.5);
  renderer->ResetCamera();
  MessageObserver* messages = MessageObserver::New();
  messages->Watch(mapper);

  ChangeEverything(window, renderer, volume, mapper, grids, 0);
  const ObjectCounts steady = CountObjects(window);
  std::cout << "after the first round: " << steady << std::endl;
  const int uploads = mapper->GetNumberOfCellUploads();
  for (int round = 1; round <= 6; ++round)
  {
    ChangeEverything(window, renderer, volume, mapper, grids, round);
    const ObjectCounts now = CountObjects(window);
    HRC_CHECK(now == steady, "round " << round << ": " << now << " against " << steady);
  }
  HRC_CHECK(mapper->GetNumberOfCellUploads() > uploads, "the rounds re-packed the mesh");
  HRC_CHECK(messages->Errors == 0, messages->ErrorText);

  renderer->RemoveVolume(volume);
  window->Render();
  ObjectCounts removed = CountObjects(window);
  std::cout << "volume removed: " << removed << std::endl;
  removed.Count[6] = empty.Count[6]; // the shader cache keeps its programs
  HRC_CHECK(removed == empty, "the mapper's objects are released: " << removed << " against " << empty);
  messages->Delete();
  return Result("TestHexahedralRayCastMapperResources");
}
