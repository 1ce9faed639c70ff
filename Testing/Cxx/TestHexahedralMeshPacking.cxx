// SPDX-License-Identifier: BSD-3-Clause
// The packed mesh: the fit reproduces the vertex scalars, is exactly
// trilinear in parallelepipeds and well conditioned whatever the position or
// orientation of the cell; face adjacency is symmetric, shared faces are
// split along the same diagonal, the boundary is closed; packing is redone
// only when its input changes, and reports progress; the packing's loops
// run on threads whatever vtkSMPTools' default backend (vtkHexahedralThreads).
#include "HexRayCastTestUtilities.h"

#include "vtkCallbackCommand.h"
#include "vtkCellArray.h"
#include "vtkDataArray.h"
#include "vtkHexahedralLatticeSource.h"
#include "vtkHexahedralMesh.h"
#include "vtkHexahedralMeshBuffers.h"
#include "vtkHexahedralThreads.h"
#include "vtkMinimalStandardRandomSequence.h"
#include "vtkPoints.h"
#include "vtkTransform.h"
#include "vtkTransformFilter.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

using namespace hexraycast_test;

namespace
{
vtkSmartPointer<vtkUnstructuredGrid> Lattice(int n, int field, double rotationZ = 0.0,
  double offset = 0.0, double jitter = 0.0, int shape = vtkHexahedralLatticeSource::BOX)
{
  vtkNew<vtkHexahedralLatticeSource> source;
  source->SetDimensions(n, n + 1, n + 2);
  source->SetField(field);
  source->SetShape(shape);
  source->SetRotationZ(rotationZ);
  source->SetTranslation(offset, offset, offset);
  source->SetJitter(jitter);
  source->Update();
  return source->GetOutput();
}

double Range(vtkDataArray* a)
{
  double r[2];
  a->GetRange(r);
  return std::max(std::abs(r[0]), std::abs(r[1]));
}

// Every cell's fit, evaluated at its 8 vertices, gives their scalars.
void CheckVertexValues(vtkUnstructuredGrid* grid, vtkHexahedralMesh* mesh, const char* what)
{
  vtkDataArray* scalars = grid->GetPointData()->GetScalars();
  const double scale = Range(scalars);
  double worst = 0.0;
  for (vtkIdType c = 0; c < mesh->GetNumberOfCells(); ++c)
  {
    vtkIdType npts;
    const vtkIdType* pts;
    grid->GetCellPoints(mesh->GetInputCellId(c), npts, pts);
    for (int v = 0; v < npts; ++v)
    {
      double p[3];
      grid->GetPoint(pts[v], p);
      worst = std::max(worst, std::abs(mesh->EvaluateField(c, p) - scalars->GetTuple1(pts[v])));
    }
  }
  HRC_CHECK(worst <= 1e-12 * scale, what << ": vertex scalars reproduced to " << worst / scale);
}

void TestVertexValuesAndConditioning(int argc, char* argv[])
{
  vtkNew<vtkHexahedralMesh> mesh;
  // Twisted cells with non-planar faces, the curvilinear default scene, real data.
  auto twisted = Lattice(6, vtkHexahedralLatticeSource::WAVE, 0.0, 0.0, 0.3);
  mesh->Update(twisted, twisted->GetPointData()->GetScalars());
  CheckVertexValues(twisted, mesh, "jittered lattice");
  auto annulus = Lattice(6, vtkHexahedralLatticeSource::WAVE, 0.0, 0.0, 0.0,
    vtkHexahedralLatticeSource::ANNULUS);
  mesh->Update(annulus, annulus->GetPointData()->GetScalars());
  CheckVertexValues(annulus, mesh, "annulus");
  auto hexa = ReadHexa(argc, argv);
  mesh->Update(hexa, hexa->GetPointData()->GetScalars());
  HRC_CHECK(mesh->GetNumberOfCells() == 10648, "hexa.vtk packs " << mesh->GetNumberOfCells());
  CheckVertexValues(hexa, mesh, "hexa.vtk");
  auto fin = ReadPlot3D(argc, argv, "bluntfin");
  mesh->Update(fin, fin->GetPointData()->GetScalars());
  CheckVertexValues(fin, mesh, "blunt fin");
  std::cout << "blunt fin: worst condition number " << mesh->GetWorstConditionNumber()
            << ", " << vtkHexahedralMeshBuffers::GetBytesPerCell(mesh, false) << " B per cell on the GPU" << std::endl;
  // The C++ ray caster's copy in single precision: at most 450 B per cell on
  // the shared meshes of 10,000 cells or more.
  for (vtkUnstructuredGrid* grid : { hexa.GetPointer(), fin.GetPointer() })
  {
    vtkNew<vtkHexahedralMesh> singles;
    singles->UseDoublePrecisionOff();
    singles->Update(grid, grid->GetPointData()->GetScalars());
    const double bytes = static_cast<double>(singles->GetArrayBytes()) / singles->GetNumberOfCells();
    std::cout << grid->GetNumberOfCells() << " cells: " << bytes << " B per cell in single precision"
              << std::endl;
    HRC_CHECK(bytes <= 450.0, "single precision takes " << bytes << " B per cell");
  }

  // A parallelepiped's local system is a Hadamard matrix: 1-norm condition 8,
  // wherever it is and however it is turned.
  for (double rotation : { 0.0, 45.0, 30.0 })
  {
    for (double offset : { 0.0, 1e6 })
    {
      auto lattice = Lattice(4, vtkHexahedralLatticeSource::WAVE, rotation, offset);
      mesh->SetCoefficientFrame(vtkHexahedralMesh::LOCAL_FRAME);
      mesh->Update(lattice, lattice->GetPointData()->GetScalars());
      HRC_CHECK(std::abs(mesh->GetWorstConditionNumber() - 8.0) < 1e-6,
        "local frame, rotation " << rotation << ", offset " << offset << ": condition "
                                 << mesh->GetWorstConditionNumber());
      CheckVertexValues(lattice, mesh, "lattice in the local frame");
      mesh->SetCoefficientFrame(vtkHexahedralMesh::GLOBAL_FRAME);
      mesh->Update(lattice, lattice->GetPointData()->GetScalars());
      std::cout << "global frame, rotation " << rotation << ", offset " << offset
                << ": condition " << mesh->GetWorstConditionNumber() << std::endl;
      if (rotation == 45.0 || offset != 0.0)
      {
        HRC_CHECK(mesh->GetWorstConditionNumber() > 1e8,
          "the global fit should be (nearly) singular here, condition "
            << mesh->GetWorstConditionNumber());
      }
    }
  }
}

void TestTrilinearInsideParallelepipeds()
{
  // A box lattice under a general affine map: every cell is a parallelepiped
  // and the TRILINEAR field is trilinear in each cell's parametric coordinates.
  vtkNew<vtkHexahedralLatticeSource> source;
  source->SetDimensions(3, 4, 5);
  source->SetField(vtkHexahedralLatticeSource::TRILINEAR);
  vtkNew<vtkTransform> affine;
  const double matrix[16] = { 1.3, 0.4, -0.2, 10.0, 0.1, 0.9, 0.5, -3.0, -0.3, 0.2, 1.7, 5.0, 0, 0,
    0, 1 };
  affine->SetMatrix(matrix);
  vtkNew<vtkTransformFilter> mapped;
  mapped->SetInputConnection(source->GetOutputPort());
  mapped->SetTransform(affine);
  mapped->Update();
  vtkUnstructuredGrid* grid = vtkUnstructuredGrid::SafeDownCast(mapped->GetOutput());
  vtkNew<vtkHexahedralMesh> mesh;
  mesh->Update(grid, grid->GetPointData()->GetScalars());
  vtkNew<vtkMinimalStandardRandomSequence> random;
  double worst = 0.0;
  const int dims[3] = { 3, 4, 5 };
  for (vtkIdType c = 0; c < mesh->GetNumberOfCells(); ++c)
  {
    const vtkIdType id = mesh->GetInputCellId(c);
    const int i = id % 3, j = (id / 3) % 4, k = static_cast<int>(id / 12);
    for (int sample = 0; sample < 10; ++sample)
    {
      const double u = (i + random->GetNextValue()) / dims[0];
      const double v = (j + random->GetNextValue()) / dims[1];
      const double w = (k + random->GetNextValue()) / dims[2];
      double p[3] = { u, v, w }, world[3];
      affine->TransformPoint(p, world);
      worst = std::max(worst, std::abs(mesh->EvaluateField(c, world) - source->EvaluateField(u, v, w)));
    }
  }
  HRC_CHECK(worst < 1e-12, "trilinear field inside parallelepipeds off by " << worst);
}

void TestTopology(vtkUnstructuredGrid* grid, const char* what, vtkIdType expectedBoundaryFaces)
{
  vtkNew<vtkHexahedralMesh> mesh;
  mesh->Update(grid, grid->GetPointData()->GetScalars());
  // Neighbours are symmetric, across a face with the same 4 points.
  constexpr int hexFaces[6][4] = { { 0, 4, 7, 3 }, { 1, 2, 6, 5 }, { 0, 1, 5, 4 }, { 3, 7, 6, 2 },
    { 0, 3, 2, 1 }, { 4, 5, 6, 7 } };
  const auto facePoints = [&](vtkIdType cell, int f) {
    vtkIdType npts;
    const vtkIdType* pts;
    grid->GetCellPoints(mesh->GetInputCellId(cell), npts, pts);
    std::array<vtkIdType, 4> ids = { pts[hexFaces[f][0]], pts[hexFaces[f][1]], pts[hexFaces[f][2]],
      pts[hexFaces[f][3]] };
    std::sort(ids.begin(), ids.end());
    return ids;
  };
  int asymmetric = 0;
  vtkIdType boundaryFaces = 0, sharedFaces = 0;
  for (vtkIdType c = 0; c < mesh->GetNumberOfCells(); ++c)
  {
    for (int f = 0; f < 6; ++f)
    {
      const vtkIdType n = mesh->GetCellNeighbor(c, f);
      if (n < 0)
      {
        ++boundaryFaces;
        continue;
      }
      ++sharedFaces;
      bool found = false;
      for (int g = 0; g < 6; ++g)
      {
        found = found || (mesh->GetCellNeighbor(n, g) == c && facePoints(n, g) == facePoints(c, f));
      }
      asymmetric += found ? 0 : 1;
    }
  }
  HRC_CHECK(asymmetric == 0, what << ": " << asymmetric << " one-sided neighbours");
  HRC_CHECK(mesh->GetNumberOfFaces() == boundaryFaces + sharedFaces / 2,
    what << ": " << mesh->GetNumberOfFaces() << " faces counted, "
         << boundaryFaces + sharedFaces / 2 << " listed by the cells");

  // Each face's two planes both hold the diagonal through its lowest point id.
  double worstOffPlane = 0.0;
  for (vtkIdType c = 0; c < mesh->GetNumberOfCells(); ++c)
  {
    vtkIdType npts;
    const vtkIdType* pts;
    grid->GetCellPoints(mesh->GetInputCellId(c), npts, pts);
    for (int f = 0; f < 6; ++f)
    {
      int lowest = 0;
      for (int k = 1; k < 4; ++k)
      {
        lowest = pts[hexFaces[f][k]] < pts[hexFaces[f][lowest]] ? k : lowest;
      }
      const vtkIdType diagonal[2] = { pts[hexFaces[f][lowest]], pts[hexFaces[f][(lowest + 2) % 4]] };
      for (int t = 0; t < 2; ++t)
      {
        double plane[4];
        mesh->GetCellFacePlane(c, f, t, plane);
        for (vtkIdType id : diagonal)
        {
          double p[3];
          grid->GetPoint(id, p);
          worstOffPlane = std::max(worstOffPlane,
            std::abs(plane[0] * p[0] + plane[1] * p[1] + plane[2] * p[2] - plane[3]));
        }
      }
    }
  }
  HRC_CHECK(worstOffPlane < 1e-12, what << ": diagonal off its planes by " << worstOffPlane);

  // The walk's data: each cell's packed points are its input points in
  // order, numbered in the order of their input ids (so an edge's canonical
  // direction is the same in both numberings); its topology bits say which
  // diagonal splits each face (the one through its lowest point id) and
  // whether its vertex order is inverted.
  vtkHexahedralMesh::ArraysOf<double> walkData;
  mesh->GetArrays(walkData);
  const double* shift = mesh->GetShift();
  int wrongPoint = 0, wrongOrder = 0, wrongSplit = 0, inverted = 0;
  for (vtkIdType c = 0; c < mesh->GetNumberOfCells(); ++c)
  {
    vtkIdType npts;
    const vtkIdType* pts;
    grid->GetCellPoints(mesh->GetInputCellId(c), npts, pts);
    const vtkHexahedralMesh::Cell& cell = walkData.Cells[c];
    for (int i = 0; i < 8; ++i)
    {
      double p[3];
      grid->GetPoint(pts[i], p);
      const double* q = walkData.Points + 3 * cell.PointIds[i];
      wrongPoint += (q[0] == p[0] - shift[0] && q[1] == p[1] - shift[1] && q[2] == p[2] - shift[2]) ? 0 : 1;
      for (int j = 0; j < 8; ++j)
      {
        wrongOrder += ((pts[i] < pts[j]) == (cell.PointIds[i] < cell.PointIds[j])) ? 0 : 1;
      }
    }
    for (int f = 0; f < 6; ++f)
    {
      int lowest = 0;
      for (int k = 1; k < 4; ++k)
      {
        lowest = pts[hexFaces[f][k]] < pts[hexFaces[f][lowest]] ? k : lowest;
      }
      wrongSplit += ((cell.Topology >> f) & 1) == lowest % 2 ? 0 : 1;
    }
    inverted += (cell.Topology >> vtkHexahedralMesh::InvertedBit) & 1;
  }
  HRC_CHECK(wrongPoint == 0 && wrongOrder == 0,
    what << ": " << wrongPoint << " packed points not the input's, " << wrongOrder
         << " pairs out of input id order");
  HRC_CHECK(wrongSplit == 0, what << ": " << wrongSplit << " faces split off their lowest point id");
  HRC_CHECK(inverted == mesh->GetNumberOfInvertedCells(),
    what << ": " << inverted << " cells marked inverted, " << mesh->GetNumberOfInvertedCells()
         << " counted");

  // The boundary is closed: every edge of a boundary triangle is on exactly two.
  std::map<std::pair<std::vector<double>, std::vector<double>>, int> edges;
  vtkHexahedralMesh::ArraysOf<double> arrays;
  HRC_CHECK(mesh->GetArrays(arrays), what << ": packed in double precision by default");
  const vtkHexahedralMesh::BoundaryTriangle* triangles = arrays.BoundaryTriangles;
  for (vtkIdType t = 0; t < mesh->GetNumberOfBoundaryTriangles(); ++t)
  {
    for (int k = 0; k < 3; ++k)
    {
      std::vector<double> a(triangles[t].Points[k], triangles[t].Points[k] + 3);
      std::vector<double> b(triangles[t].Points[(k + 1) % 3], triangles[t].Points[(k + 1) % 3] + 3);
      if (b < a)
      {
        std::swap(a, b);
      }
      ++edges[{ a, b }];
    }
  }
  int open = 0;
  for (const auto& edge : edges)
  {
    open += edge.second == 2 ? 0 : 1;
  }
  HRC_CHECK(open == 0, what << ": " << open << " boundary edges not on exactly two triangles");
  HRC_CHECK(mesh->GetNumberOfBoundaryTriangles() == 2 * expectedBoundaryFaces,
    what << ": " << mesh->GetNumberOfBoundaryTriangles() << " boundary triangles, expected "
         << 2 * expectedBoundaryFaces);
}

void TestRepackOnlyOnChange()
{
  auto grid = Lattice(3, vtkHexahedralLatticeSource::WAVE);
  vtkNew<vtkHexahedralMesh> mesh;
  std::vector<double> progress;
  vtkNew<vtkCallbackCommand> onProgress;
  onProgress->SetClientData(&progress);
  onProgress->SetCallback([](vtkObject*, unsigned long, void* clientData, void* callData) {
    static_cast<std::vector<double>*>(clientData)->push_back(*static_cast<double*>(callData));
  });
  mesh->AddObserver(vtkCommand::ProgressEvent, onProgress);
  vtkDataArray* scalars = grid->GetPointData()->GetScalars();
  HRC_CHECK(mesh->Update(grid, scalars), "first update packs");
  HRC_CHECK(!mesh->Update(grid, scalars), "an unchanged input is not repacked");
  HRC_CHECK(mesh->GetPackCount() == 1, "pack count " << mesh->GetPackCount());
  HRC_CHECK(progress.size() >= 3 && progress.front() == 0.0 && progress.back() == 1.0 &&
      std::is_sorted(progress.begin(), progress.end()),
    "progress goes from 0 to 1 (" << progress.size() << " events)");
  scalars->SetTuple1(0, 7.0);
  scalars->Modified();
  HRC_CHECK(mesh->Update(grid, scalars), "a modified array is repacked");
  double coefficients[8];
  mesh->GetCellCoefficients(0, coefficients);
  double origin[3];
  grid->GetPoint(0, origin);
  HRC_CHECK(std::abs(mesh->EvaluateField(0, origin) - 7.0) < 1e-12, "repacked with the new value");
  grid->GetPoints()->Modified();
  HRC_CHECK(mesh->Update(grid, scalars), "moved points are repacked");
  mesh->SetCoefficientFrame(vtkHexahedralMesh::GLOBAL_FRAME);
  HRC_CHECK(mesh->Update(grid, scalars), "a new setting is repacked");
  HRC_CHECK(mesh->Update(grid, scalars, -1), "another component is repacked");
  mesh->UseDoublePrecisionOff();
  HRC_CHECK(mesh->Update(grid, scalars, -1), "another precision is repacked");
}

// Single precision holds the double packing rounded once, in about half the
// bytes, except the frames: each is computed in single precision from the
// rounded points (what the GPU computes again), and the coefficients are
// fitted to in it, so they still interpolate the vertex values.
void TestSinglePrecision(vtkUnstructuredGrid* grid, const char* what)
{
  vtkNew<vtkHexahedralMesh> doubles, singles;
  singles->UseDoublePrecisionOff();
  vtkDataArray* scalars = grid->GetPointData()->GetScalars();
  doubles->Update(grid, scalars);
  singles->Update(grid, scalars);
  vtkHexahedralMesh::ArraysOf<double> d;
  vtkHexahedralMesh::ArraysOf<float> f, none;
  vtkHexahedralMesh::ArraysOf<double> noDoubles;
  HRC_CHECK(doubles->GetArrays(d) && !doubles->GetArrays(none) && none.Cells == nullptr,
    what << ": the double mesh holds only double arrays");
  HRC_CHECK(singles->GetArrays(f) && !singles->GetArrays(noDoubles) && noDoubles.Cells == nullptr,
    what << ": the single mesh holds only float arrays");
  const vtkIdType cells = doubles->GetNumberOfCells();
  HRC_CHECK(cells > 0 && singles->GetNumberOfCells() == cells &&
      singles->GetNumberOfFaces() == doubles->GetNumberOfFaces() &&
      singles->GetNumberOfBoundaryTriangles() == doubles->GetNumberOfBoundaryTriangles() &&
      singles->GetNumberOfPoints() == doubles->GetNumberOfPoints(),
    what << ": the same sizes in both precisions");
  int mismatches = 0, misfits = 0;
  for (vtkIdType c = 0; c < cells; ++c)
  {
    float vertices[8][3], origin[3], toLocal[3][3];
    for (int i = 0; i < 8; ++i)
    {
      std::copy(f.Points + 3 * f.Cells[c].PointIds[i], f.Points + 3 * f.Cells[c].PointIds[i] + 3,
        vertices[i]);
    }
    vtkHexahedralMesh::ComputeCellFrame(vertices, origin, toLocal);
    for (int i = 0; i < 3; ++i)
    {
      mismatches += f.Cells[c].Origin[i] == origin[i] ? 0 : 1;
    }
    for (int i = 0; i < 9; ++i)
    {
      mismatches += f.Cells[c].ToLocal[i / 3][i % 3] == toLocal[i / 3][i % 3] ? 0 : 1;
    }
    // The fit in that frame, at the (rounded) vertices: exact but for the
    // coefficients' rounding, 8 terms of at most the cell's field range
    // times the condition number, each rounded by 2^-24.
    if (std::isfinite(singles->GetCellConditionNumber(c)))
    {
      vtkIdType size;
      const vtkIdType* ids;
      grid->GetCellPoints(singles->GetInputCellId(c), size, ids);
      double low = scalars->GetTuple1(ids[0]), high = low;
      for (int i = 1; i < 8; ++i)
      {
        low = std::min(low, scalars->GetTuple1(ids[i]));
        high = std::max(high, scalars->GetTuple1(ids[i]));
      }
      const double bound = 8 * 8 * std::ldexp(1.0, -24) * singles->GetCellConditionNumber(c) *
        std::max({ std::abs(low), std::abs(high), 1e-300 });
      for (int i = 0; i < 8; ++i)
      {
        double p[3];
        for (int k = 0; k < 3; ++k)
        {
          p[k] = static_cast<double>(vertices[i][k]) + singles->GetShift()[k];
        }
        misfits += std::abs(singles->EvaluateField(c, p) - scalars->GetTuple1(ids[i])) <= bound ? 0 : 1;
      }
    }
    for (int k = 0; k < 6; ++k)
    {
      mismatches += f.Cells[c].Neighbors[k] == d.Cells[c].Neighbors[k] ? 0 : 1;
    }
    for (int k = 0; k < 8; ++k)
    {
      mismatches += f.Cells[c].PointIds[k] == d.Cells[c].PointIds[k] ? 0 : 1;
    }
    mismatches += f.Cells[c].Topology == d.Cells[c].Topology ? 0 : 1;
  }
  for (vtkIdType k = 0; k < 3 * doubles->GetNumberOfPoints(); ++k)
  {
    mismatches += f.Points[k] == static_cast<float>(d.Points[k]) ? 0 : 1;
  }
  HRC_CHECK(mismatches == 0, what << ": " << mismatches << " values not the double packing rounded");
  HRC_CHECK(misfits == 0, what << ": " << misfits << " vertices off the single precision fit");
  const double doubleBytes = static_cast<double>(doubles->GetArrayBytes()) / cells;
  const double singleBytes = static_cast<double>(singles->GetArrayBytes()) / cells;
  std::cout << what << ": " << doubleBytes << " B per cell in double, " << singleBytes
            << " in single" << std::endl;
  HRC_CHECK(singleBytes < doubleBytes, what << ": single precision takes " << singleBytes
                                            << " B per cell against " << doubleBytes);
  double point[3];
  vtkIdType size;
  const vtkIdType* ids;
  grid->GetCellPoints(singles->GetInputCellId(0), size, ids);
  grid->GetPoint(ids[0], point);
  const vtkIdType first = 0;
  const double a = doubles->EvaluateField(first, point), b = singles->EvaluateField(first, point);
  HRC_CHECK(std::abs(a - b) <= 1e-5 * (std::abs(a) + 1.0),
    what << ": the field of cell 0 is " << a << " in double and " << b << " in single");
}

void TestVoxelsMatchHexahedra()
{
  vtkNew<vtkHexahedralLatticeSource> source;
  source->SetDimensions(3, 3, 3);
  source->Update();
  vtkNew<vtkUnstructuredGrid> hexahedra;
  hexahedra->DeepCopy(source->GetOutput());
  source->UseVoxelsOn();
  source->Update();
  vtkUnstructuredGrid* voxels = source->GetOutput();
  HRC_CHECK(voxels->GetCellType(0) == VTK_VOXEL, "the source makes voxels");
  vtkNew<vtkHexahedralMesh> a, b;
  a->Update(hexahedra, hexahedra->GetPointData()->GetScalars());
  b->Update(voxels, voxels->GetPointData()->GetScalars());
  double worst = 0.0;
  for (vtkIdType c = 0; c < a->GetNumberOfCells(); ++c)
  {
    double ca[8], cb[8];
    a->GetCellCoefficients(c, ca);
    b->GetCellCoefficients(c, cb);
    for (int i = 0; i < 8; ++i)
    {
      worst = std::max(worst, std::abs(ca[i] - cb[i]));
    }
    for (int f = 0; f < 6; ++f)
    {
      HRC_CHECK(a->GetCellNeighbor(c, f) == b->GetCellNeighbor(c, f), "voxel neighbours");
    }
  }
  HRC_CHECK(worst < 1e-14, "voxel coefficients differ by " << worst);
}
} // namespace

// vtkHexahedralThreads::For runs on more than one thread where no backend is
// chosen (Debian's default is Sequential), and leaves the default as it was.
void TestThreadsByDefault()
{
  if (std::getenv("VTK_SMP_BACKEND_IN_USE") || std::thread::hardware_concurrency() < 2)
  {
    std::cout << "threads by default: not checked (a backend is chosen, or one core)\n";
    return;
  }
  const std::string before = vtkSMPTools::GetBackend() ? vtkSMPTools::GetBackend() : "";
  std::mutex mutex;
  std::set<std::thread::id> threads;
  std::vector<double> work(20000, 0.0);
  vtkHexahedralThreads::For(0, static_cast<vtkIdType>(work.size()), [&](vtkIdType b, vtkIdType e) {
    for (vtkIdType i = b; i < e; ++i)
    {
      for (int k = 1; k < 2000; ++k)
      {
        work[i] += std::sqrt(static_cast<double>(i + k));
      }
    }
    std::lock_guard<std::mutex> lock(mutex);
    threads.insert(std::this_thread::get_id());
  });
  const std::string after = vtkSMPTools::GetBackend() ? vtkSMPTools::GetBackend() : "";
  std::cout << "threads by default: " << threads.size() << " threads (default backend " << before
            << ")\n";
  HRC_CHECK(threads.size() > 1, "the loop ran on " << threads.size() << " thread");
  HRC_CHECK(after == before, "the default backend changed from " << before << " to " << after);
}

// GetCellScalarRanges bounds the fitted field everywhere inside each cell:
// at random points of the trilinear cell (its vertices' trilinear blend),
// for both precisions. A range taken at the vertices only fails on the
// jittered lattice (the field of a twisted cell has interior extremes).
void TestCellRangesHoldTheField(vtkUnstructuredGrid* grid, const char* what)
{
  vtkNew<vtkMinimalStandardRandomSequence> random;
  random->SetSeed(7);
  for (bool doublePrecision : { true, false })
  {
    vtkNew<vtkHexahedralMesh> mesh;
    mesh->SetUseDoublePrecision(doublePrecision);
    mesh->Update(grid, grid->GetPointData()->GetScalars());
    const float* ranges = mesh->GetCellScalarRanges();
    int outside = 0, samples = 0;
    double vertexSpan = 0.0, rangeSpan = 0.0;
    for (vtkIdType c = 0; c < mesh->GetNumberOfCells(); ++c)
    {
      vtkIdType npts;
      const vtkIdType* pts;
      grid->GetCellPoints(mesh->GetInputCellId(c), npts, pts);
      double x[8][3], low = 1e300, high = -1e300;
      for (int i = 0; i < 8; ++i)
      {
        grid->GetPoint(pts[i], x[i]);
        const double f = grid->GetPointData()->GetScalars()->GetTuple1(pts[i]);
        low = std::min(low, f);
        high = std::max(high, f);
      }
      vertexSpan += high - low;
      rangeSpan += ranges[2 * c + 1] - ranges[2 * c];
      for (int k = 0; k < 8; ++k, ++samples)
      {
        double r[3], p[3] = { 0.0, 0.0, 0.0 };
        for (double& ri : r)
        {
          random->Next();
          ri = random->GetValue();
        }
        // VTK_HEXAHEDRON's vertex order: (0,0,0) (1,0,0) (1,1,0) (0,1,0), then z = 1.
        const int corner[8][3] = { { 0, 0, 0 }, { 1, 0, 0 }, { 1, 1, 0 }, { 0, 1, 0 }, { 0, 0, 1 },
          { 1, 0, 1 }, { 1, 1, 1 }, { 0, 1, 1 } };
        for (int i = 0; i < 8; ++i)
        {
          double w = 1.0;
          for (int d = 0; d < 3; ++d)
          {
            w *= corner[i][d] ? r[d] : 1.0 - r[d];
          }
          for (int d = 0; d < 3; ++d)
          {
            p[d] += w * x[i][d];
          }
        }
        const double f = mesh->EvaluateField(c, p);
        outside += (f >= ranges[2 * c] && f <= ranges[2 * c + 1]) ? 0 : 1;
      }
    }
    std::cout << what << (doublePrecision ? ", double" : ", single") << ": " << samples
              << " points, mean range " << rangeSpan / mesh->GetNumberOfCells()
              << " against the vertices' " << vertexSpan / mesh->GetNumberOfCells() << std::endl;
    HRC_CHECK(outside == 0, what << ": " << outside << " of " << samples
                                 << " points inside cells outside their cell's range");
  }
}

int TestHexahedralMeshPacking(int argc, char* argv[])
{
  TestThreadsByDefault();
  TestVertexValuesAndConditioning(argc, argv);
  TestTrilinearInsideParallelepipeds();
  // n x (n+1) x (n+2) cells: 2 (n(n+1) + (n+1)(n+2) + n(n+2)) boundary faces.
  const int n = 5;
  const vtkIdType boundaryFaces = 2 * (n * (n + 1) + (n + 1) * (n + 2) + n * (n + 2));
  TestTopology(Lattice(n, vtkHexahedralLatticeSource::WAVE, 0.0, 0.0, 0.35), "jittered lattice",
    boundaryFaces);
  TestTopology(Lattice(n, vtkHexahedralLatticeSource::WAVE, 0.0, 0.0, 0.0,
                 vtkHexahedralLatticeSource::ANNULUS),
    "annulus", boundaryFaces);
  TestCellRangesHoldTheField(
    Lattice(n, vtkHexahedralLatticeSource::WAVE, 0.0, 0.0, 0.35), "jittered lattice");
  TestCellRangesHoldTheField(ReadHexa(argc, argv), "hexa.vtk");
  TestRepackOnlyOnChange();
  TestVoxelsMatchHexahedra();
  TestSinglePrecision(Lattice(n, vtkHexahedralLatticeSource::WAVE, 0.0, 0.0, 0.35), "jittered lattice");
  TestSinglePrecision(Lattice(n, vtkHexahedralLatticeSource::WAVE, 0.0, 0.0, 0.0,
                        vtkHexahedralLatticeSource::ANNULUS),
    "annulus");
  return Result("TestHexahedralMeshPacking");
}
