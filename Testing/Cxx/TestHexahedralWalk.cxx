// SPDX-License-Identifier: BSD-3-Clause
// The GLSL walk against its C++ twin, and the walk's watertightness.
//
// Compiles Rendering/shaders/vtkHexahedralWalk.glsl (the file the GPU mapper
// uses) into a compute shader in an OSMesa 4.5 core context, and walks the
// same rays through the same packed meshes on both sides, in single and in
// double precision: the crushed can and the combustor (the shared meshes
// whose faces are least planar), a lattice whose interior points are
// jittered by 0.4 of a cell (twisted cells), a lattice with one vertex
// pushed through its neighbours (folded cells), one with every cell's
// vertex order inverted, and hexahedra, wedges, pyramids and tetrahedra
// sharing whole faces (vtkHexahedralLatticeSource's MixedCells), plain and
// twisted.
//
// - Twins. Both sides get the same line (anchor and direction in the
//   mesh's precision) and the same first cell and entry t, found in C++ by
//   the boundary triangles' own test. Each walks with ExitCrossing until it
//   leaves the mesh, and must visit the same cells in the same order, with
//   bit-identical exit t; then each finds every visited cell's entry back
//   from its exit (CellCrossing inwards, as the walk back to a camera inside
//   the mesh does), alike. The only exceptions allowed are rays on which the
//   C++ walk meets a tie within rounding: a cell it leaves by its near miss
//   (no triangle crossed) or whose nearest exits lie within rounding of each
//   other. They are counted and reported, and so are the rays that a fold
//   traps (two overlapping cells that each leave through their shared face
//   at one t), which only the can and the folded lattice may have.
// - Watertight. Rays exactly through vertices and along edges of an
//   axis-aligned lattice (every side product of those edges is 0), of the
//   same lattice as two blocks whose shared face's points are not merged and
//   as mixed cells, and random rays through its vertices: the walk must cross the box from its
//   entry to its exit with no cell left by a near miss, its exits' t never
//   decreasing, and the length walked equal to the box's chord.
//
// - Vector sides. In single precision, where the processor runs it, every
//   visited cell's edge sides by ComputeEdgeSidesVector (which the CPU
//   path's walk uses) equal ComputeEdgeSides's bit for bit, ties included.
//
// - Frames. Every cell's frame from its stored points, in GLSL
//   (vtkHexahedralCellFrame.glsl) and by vtkHexahedralMesh::ComputeCellFrame,
//   within the bound CheckFrames derives.
//
//   vtkRenderingHexRayCastOSMesaTests TestHexahedralWalk
//     [number of rays per mesh, default 4000] [-D data folder]
#include "vtkHexahedralLatticeSource.h"
#include "vtkHexahedralMesh.h"
#include "vtkHexahedralWalk.h"

#include "vtkHexahedralCellFrameGLSL.h"
#include "vtkHexahedralWalkGLSL.h"

#include "vtkCellArray.h"
#include "vtkDataSet.h"
#include "vtkDoubleArray.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkSmartPointer.h"
#include "vtkUnstructuredGrid.h"
#include "vtkXMLUnstructuredGridReader.h"

#include "HexRayCastOSMesa.h"
#include "HexRayCastTestUtilities.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace walk = vtkHexahedralWalk;
using hexraycast_osmesa::Buffer;
using hexraycast_osmesa::Compile;
using hexraycast_osmesa::ReadBuffer;
using hexraycast_osmesa::Replace;
using hexraycast_test::DataFile;

namespace
{
constexpr int MaximumSteps = 1024;
constexpr int CellInts = 15; // 8 point indices, topology, 6 neighbours

const char* ComputeMain = R"(
layout(std430, binding = 0) readonly buffer Points { hrc_real points[]; };
layout(std430, binding = 1) readonly buffer Cells { int cells[]; };
layout(std430, binding = 2) readonly buffer Rays { hrc_real rays[]; };
layout(std430, binding = 3) buffer Paths { int paths[]; };
layout(std430, binding = 4) buffer Exits { hrc_real exits[]; };
layout(std430, binding = 5) writeonly buffer Entries { int entries[]; };
layout(std430, binding = 6) writeonly buffer EntryT { hrc_real entryT[]; };
uniform int rayCount;
uniform int maximumSteps;
hrc_vec3 hrcMeshPoint(int i)
{
  return hrc_vec3(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
}
//VTK::Walk
void main()
{
  int id = int(gl_GlobalInvocationID.x);
  if (id >= rayCount)
  {
    return;
  }
  int r = 8 * id;
  hrcLine line = hrcLineThrough(hrc_vec3(rays[r], rays[r + 1], rays[r + 2]),
    hrc_vec3(rays[r + 3], rays[r + 4], rays[r + 5]));
  hrc_real t = rays[r + 6];
  int cell = int(rays[r + 7]);
  int stalled = 0;
  int k = 0;
  for (; k < maximumSteps && cell >= 0; ++k)
  {
    int ids[8];
    for (int v = 0; v < 8; ++v)
    {
      ids[v] = cells[15 * cell + v];
    }
    paths[maximumSteps * id + k] = cell;
    hrcCrossing exit = hrcExitCrossing(ids, cells[15 * cell + 8], line, t, stalled);
    exits[maximumSteps * id + k] = exit.T;
    if (exit.Face < 0)
    {
      cell = -2;
      ++k;
      break;
    }
    t = exit.T;
    cell = cells[15 * cell + 9 + exit.Face];
  }
  if (k < maximumSteps)
  {
    paths[maximumSteps * id + k] = cell < -1 ? -2 : -1;
  }
  // Back through every cell visited: the crossing it was entered by.
  for (int j = 0; j < k && j < maximumSteps; ++j)
  {
    int c = paths[maximumSteps * id + j];
    if (c < 0)
    {
      break;
    }
    int ids[8];
    for (int v = 0; v < 8; ++v)
    {
      ids[v] = cells[15 * c + v];
    }
    hrcCrossing entry = hrcCellCrossing(ids, cells[15 * c + 8], line, false, exits[maximumSteps * id + j], false);
    entries[maximumSteps * id + j] = 8 * entry.Face + entry.Triangle;
    entryT[maximumSteps * id + j] = entry.T;
  }
}
)";

// The frames of all cells from their stored points (hrcFrameOfPoints), 12
// values each: origin, then the rows.
const char* FrameMain = R"(
layout(std430, binding = 0) readonly buffer Points { hrc_real points[]; };
layout(std430, binding = 1) readonly buffer Cells { int cells[]; };
layout(std430, binding = 2) writeonly buffer Frames { hrc_real frames[]; };
uniform int cellCount;
void main()
{
  int c = int(gl_GlobalInvocationID.x);
  if (c >= cellCount)
  {
    return;
  }
  hrc_vec3 p[8];
  for (int v = 0; v < 8; ++v)
  {
    int i = cells[15 * c + v];
    p[v] = hrc_vec3(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
  }
  hrc_vec3 origin, rows[3];
  hrcFrameOfPoints(p, origin, rows);
  for (int k = 0; k < 3; ++k)
  {
    frames[12 * c + k] = origin[k];
    frames[12 * c + 3 + k] = rows[0][k];
    frames[12 * c + 6 + k] = rows[1][k];
    frames[12 * c + 9 + k] = rows[2][k];
  }
}
)";

// A point array the packing can take (the walk does not read the field).
void AddCoordinateField(vtkUnstructuredGrid* grid)
{
  vtkNew<vtkDoubleArray> field;
  field->SetName("x");
  field->SetNumberOfTuples(grid->GetNumberOfPoints());
  for (vtkIdType i = 0; i < grid->GetNumberOfPoints(); ++i)
  {
    field->SetValue(i, grid->GetPoint(i)[0]);
  }
  grid->GetPointData()->SetScalars(field);
}

// An n^3 lattice of unit cubes; `move(i, j, k, p)` may move point (i, j, k).
// With `seam` in 1..n-1, the cells from i = seam on use copies of the points
// of the plane i = seam, as two blocks appended without merging their points.
template <class Move>
vtkSmartPointer<vtkUnstructuredGrid> Lattice(int n, Move&& move, bool inverted = false, int seam = -1)
{
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  for (int k = 0; k <= n; ++k)
  {
    for (int j = 0; j <= n; ++j)
    {
      for (int i = 0; i <= n; ++i)
      {
        double p[3] = { double(i), double(j), double(k) };
        move(i, j, k, p);
        points->InsertNextPoint(p);
      }
    }
  }
  const vtkIdType copies = points->GetNumberOfPoints();
  for (int k = 0; seam > 0 && k <= n; ++k)
  {
    for (int j = 0; j <= n; ++j)
    {
      points->InsertNextPoint(points->GetPoint(seam + (n + 1) * (j + (n + 1) * k)));
    }
  }
  auto grid = vtkSmartPointer<vtkUnstructuredGrid>::New();
  grid->SetPoints(points);
  int cellI = 0; // the cell's i, for the seam
  const auto id = [&](int i, int j, int k) {
    return i == seam && cellI >= seam ? copies + j + (n + 1) * k
                                      : vtkIdType(i + (n + 1) * (j + (n + 1) * k));
  };
  for (int k = 0; k < n; ++k)
  {
    for (int j = 0; j < n; ++j)
    {
      for (int i = 0; i < n; ++i)
      {
        cellI = i;
        vtkIdType ids[8] = { id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k),
          id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1) };
        if (inverted)
        {
          std::swap(ids[1], ids[3]);
          std::swap(ids[5], ids[7]);
        }
        grid->InsertNextCell(VTK_HEXAHEDRON, 8, ids);
      }
    }
  }
  AddCoordinateField(grid);
  return grid;
}

struct Ray
{
  double Origin[3];
  double Direction[3];
  bool Exact = false; // through vertices or along edges of the plain lattice
};

// What the C++ twin did with one ray.
template <typename Real>
struct Walked
{
  std::vector<int> Cells; // then -1 (left the mesh) or -2 (no way out)
  std::vector<Real> Exits;
  std::vector<int> Entries; // 8 face + triangle of each cell's entry, back from its exit
  std::vector<Real> EntryT;
  bool Tie = false; // a near miss, or exits within rounding of each other
  bool Trapped = false; // left with no way out after StallLimit zero-length steps
  int VectorCells = 0;  // cells whose edge sides the vector version computed too
  int VectorTies = 0;   // of those, with a side of exactly 0 on an edge of two points
  int VectorMismatches = 0; // of those, where it differs from ComputeEdgeSides
};

// The edge sides of cell c by ComputeEdgeSidesVector (single precision,
// where the processor runs it) against ComputeEdgeSides, bit for bit.
template <typename Real>
void CompareVectorSides(const Real*, const int*, const walk::Line<Real>&, Walked<Real>&)
{
}

void CompareVectorSides(const float* points, const int* c, const walk::Line<float>& line, Walked<float>& w)
{
  static const bool vector = walk::HasVectorEdgeSides();
  if (!vector)
  {
    return;
  }
  walk::EdgeSides<float> scalar, simd;
  walk::ComputeEdgeSides(points, c, c[8], line, scalar);
  walk::ComputeEdgeSidesVector(points, c, c[8], line, simd);
  bool tie = false;
  for (int e = 0; e < walk::NumberOfEdges; ++e)
  {
    const int s = e < 12 ? 0 : (c[8] >> (e - 12)) & 1;
    tie = tie || (scalar.Side[e] == 0.0f && c[walk::EdgeEnd(e, s, 0)] != c[walk::EdgeEnd(e, s, 1)]);
  }
  ++w.VectorCells;
  w.VectorTies += tie ? 1 : 0;
  w.VectorMismatches += std::memcmp(scalar.Side, simd.Side, sizeof(float) * walk::NumberOfEdges) != 0 ||
      std::memcmp(scalar.U, simd.U, sizeof(scalar.U)) != 0 || scalar.Positive != simd.Positive ||
      scalar.Negative != simd.Negative
    ? 1
    : 0;
}

template <typename Real>
class WalkTwins
{
public:
  WalkTwins(vtkHexahedralMesh* mesh)
    : Mesh(mesh)
  {
    mesh->GetArrays(this->Arrays);
    const vtkIdType n = mesh->GetNumberOfCells();
    this->CellData.resize(CellInts * n);
    for (vtkIdType c = 0; c < n; ++c)
    {
      const auto& cell = this->Arrays.Cells[c];
      int* to = this->CellData.data() + CellInts * c;
      std::copy(cell.PointIds, cell.PointIds + 8, to);
      to[8] = cell.Topology;
      std::copy(cell.Neighbors, cell.Neighbors + 6, to + 9);
    }
  }

  // The first cell the line enters, by the boundary triangles' test, and its t.
  bool Enter(const walk::Line<Real>& line, int& cell, Real& t) const
  {
    cell = -1;
    for (vtkIdType k = 0; k < this->Mesh->GetNumberOfBoundaryTriangles(); ++k)
    {
      const auto& b = this->Arrays.BoundaryTriangles[k];
      Real tk;
      int way;
      const int crossing =
        walk::TriangleCrossing(b.Points[0], b.Points[1], b.Points[2], b.PointIds, line, tk, way);
      const int c = b.Cell;
      const int outward = (this->CellData[CellInts * c + 8] >> vtkHexahedralMesh::InvertedBit) & 1 ? -1 : 1;
      if (crossing == -outward && (cell < 0 || tk < t))
      {
        cell = c;
        t = tk;
      }
    }
    return cell >= 0;
  }

  Walked<Real> Walk(const walk::Line<Real>& line, int cell, Real t) const
  {
    Walked<Real> w;
    int stalled = 0;
    int k = 0;
    for (; k < MaximumSteps && cell >= 0; ++k)
    {
      const int* c = this->CellData.data() + CellInts * cell;
      w.Cells.push_back(cell);
      CompareVectorSides(this->Arrays.Points, c, line, w);
      const walk::Crossing<Real> exit =
        walk::ExitCrossing(this->Arrays.Points, c, c[8], line, t, stalled);
      w.Exits.push_back(exit.T);
      w.Tie = w.Tie || exit.Candidates == 0 ||
        exit.Spread <= 64 * std::numeric_limits<Real>::epsilon() * this->Mesh->GetLength();
      if (exit.Face < 0)
      {
        w.Trapped = stalled >= walk::StallLimit;
        cell = -2;
        break;
      }
      t = exit.T;
      cell = c[9 + exit.Face];
    }
    if (k < MaximumSteps)
    {
      w.Cells.push_back(cell < -1 ? -2 : -1);
    }
    for (size_t j = 0; j < w.Exits.size() && w.Cells[j] >= 0; ++j)
    {
      const int* c = this->CellData.data() + CellInts * w.Cells[j];
      const walk::Crossing<Real> entry =
        walk::CellCrossing(this->Arrays.Points, c, c[8], line, false, w.Exits[j], false);
      w.Entries.push_back(8 * entry.Face + entry.Triangle);
      w.EntryT.push_back(entry.T);
      w.Tie = w.Tie || entry.Candidates == 0 ||
        entry.Spread <= 64 * std::numeric_limits<Real>::epsilon() * this->Mesh->GetLength();
    }
    return w;
  }

  vtkHexahedralMesh* Mesh;
  vtkHexahedralMesh::ArraysOf<Real> Arrays;
  std::vector<int> CellData;
};

struct Outcome
{
  int Rays = 0, Mismatches = 0, Ties = 0, Lost = 0, Trapped = 0, ChordErrors = 0;
  double WorstChord = 0.0;
  int FrameMisfits = 0; // frame values over their bound (CheckFrames)
  int VectorCells = 0, VectorTies = 0, VectorMismatches = 0; // as in Walked, summed
};

// The GLSL frames (hrcFrameOfPoints) of every cell against
// vtkHexahedralMesh::ComputeCellFrame, from the same stored points. Both
// evaluate the same expressions; they differ by the compiler's freedom to
// fuse or reorder, each value a chain of at most m = 64 roundings of
// relative size u. The origin, a mean of the points, is then within m u P
// (P the largest coordinate of the cell's points: positions are relative to
// the mesh's centre, so a small cell far from it has larger errors). The
// axes A = (u, v, w), sums of differences, are within m u P too, and the
// rows, A's inverse R computed by cross products over the determinant, move
// by |R|^2 times that, plus the rounding of that inverse itself, m u |R| |A|
// |R|: within m u |R|^2 (P + |A|), Frobenius norms from the C++ side. Flat
// cells get the identity on both sides.
template <typename Real>
int CheckFrames(vtkHexahedralMesh* mesh, const WalkTwins<Real>& twins, GLuint program, double& worst)
{
  const vtkIdType n = mesh->GetNumberOfCells();
  std::vector<Real> points(twins.Arrays.Points, twins.Arrays.Points + 3 * mesh->GetNumberOfPoints());
  const GLuint buffers[] = { Buffer(0, points), Buffer(1, twins.CellData),
    Buffer(2, std::vector<Real>(12 * n, Real(0))) };
  glUseProgram(program);
  glUniform1i(glGetUniformLocation(program, "cellCount"), static_cast<int>(n));
  glDispatchCompute(static_cast<GLuint>((n + 63) / 64), 1, 1);
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  const std::vector<Real> frames = ReadBuffer<Real>(buffers[2], 12 * n);
  glDeleteBuffers(3, buffers);
  const double u = std::numeric_limits<Real>::epsilon() / 2;
  int over = 0;
  worst = 0.0;
  for (vtkIdType c = 0; c < n; ++c)
  {
    Real vertices[8][3], origin[3], rows[3][3];
    double p[8][3], largest = 0.0;
    for (int i = 0; i < 8; ++i)
    {
      for (int k = 0; k < 3; ++k)
      {
        vertices[i][k] = points[3 * twins.CellData[CellInts * c + i] + k];
        p[i][k] = vertices[i][k];
        largest = std::max(largest, std::abs(p[i][k]));
      }
    }
    vtkHexahedralMesh::ComputeCellFrame(vertices, origin, rows);
    double axes = 0.0, inverse = 0.0;
    for (int k = 0; k < 3; ++k)
    {
      const double a[3] = { (p[1][k] - p[0][k]) + (p[2][k] - p[3][k]) + (p[5][k] - p[4][k]) + (p[6][k] - p[7][k]),
        (p[3][k] - p[0][k]) + (p[2][k] - p[1][k]) + (p[7][k] - p[4][k]) + (p[6][k] - p[5][k]),
        (p[4][k] - p[0][k]) + (p[5][k] - p[1][k]) + (p[6][k] - p[2][k]) + (p[7][k] - p[3][k]) };
      for (int j = 0; j < 3; ++j)
      {
        axes += a[j] * a[j] / 64.0;
        inverse += static_cast<double>(rows[j][k]) * rows[j][k];
      }
    }
    const double m = 64.0;
    const double originBound = m * u * std::max(largest, std::numeric_limits<double>::min());
    const double rowBound = m * u * inverse * (largest + std::sqrt(axes));
    for (int k = 0; k < 3; ++k)
    {
      const double e = std::abs(static_cast<double>(frames[12 * c + k]) - origin[k]) / originBound;
      worst = std::max(worst, e);
      over += e > 1.0 ? 1 : 0;
      for (int r = 0; r < 3; ++r)
      {
        const double er = std::abs(static_cast<double>(frames[12 * c + 3 + 3 * r + k]) - rows[r][k]) / rowBound;
        worst = std::max(worst, er);
        over += er > 1.0 ? 1 : 0;
      }
    }
  }
  return over;
}

template <typename Real>
Outcome RunMesh(const std::string& name, vtkUnstructuredGrid* grid, const std::vector<Ray>& rays,
  GLuint program, GLuint frameProgram, const double* chordBox)
{
  const bool fp64 = std::is_same<Real, double>::value;
  vtkNew<vtkHexahedralMesh> mesh;
  mesh->SetUseDoublePrecision(fp64);
  mesh->Update(grid, grid->GetPointData()->GetScalars(), 0);
  WalkTwins<Real> twins(mesh);
  const double* shift = mesh->GetShift();

  // The rays' lines and first cells, as both sides get them.
  std::vector<Real> rayData;
  std::vector<walk::Line<Real>> lines;
  std::vector<int> used;
  for (size_t r = 0; r < rays.size(); ++r)
  {
    double origin[3];
    for (int i = 0; i < 3; ++i)
    {
      origin[i] = rays[r].Origin[i] - shift[i];
    }
    double anchorT;
    const walk::Line<Real> line = walk::MakeLine<Real>(origin, rays[r].Direction, anchorT);
    int cell;
    Real t;
    if (!twins.Enter(line, cell, t))
    {
      continue;
    }
    lines.push_back(line);
    used.push_back(static_cast<int>(r));
    rayData.insert(rayData.end(), { line.Anchor[0], line.Anchor[1], line.Anchor[2],
      line.Direction[0], line.Direction[1], line.Direction[2], t, static_cast<Real>(cell) });
  }
  const int n = static_cast<int>(lines.size());
  std::vector<Real> points(twins.Arrays.Points, twins.Arrays.Points + 3 * mesh->GetNumberOfPoints());
  const size_t slots = static_cast<size_t>(MaximumSteps) * n;
  const GLuint buffers[] = { Buffer(0, points), Buffer(1, twins.CellData), Buffer(2, rayData),
    Buffer(3, std::vector<int>(slots, -3)), Buffer(4, std::vector<Real>(slots, Real(0))),
    Buffer(5, std::vector<int>(slots, -9)), Buffer(6, std::vector<Real>(slots, Real(0))) };
  glUseProgram(program);
  glUniform1i(glGetUniformLocation(program, "rayCount"), n);
  glUniform1i(glGetUniformLocation(program, "maximumSteps"), MaximumSteps);
  glDispatchCompute((n + 63) / 64, 1, 1);
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  const std::vector<int> paths = ReadBuffer<int>(buffers[3], slots);
  const std::vector<Real> exits = ReadBuffer<Real>(buffers[4], slots);
  const std::vector<int> entries = ReadBuffer<int>(buffers[5], slots);
  const std::vector<Real> entryT = ReadBuffer<Real>(buffers[6], slots);
  glDeleteBuffers(7, buffers);

  Outcome out;
  out.Rays = n;
  for (int r = 0; r < n; ++r)
  {
    const Walked<Real> cpu = twins.Walk(lines[r], static_cast<int>(rayData[8 * r + 7]), rayData[8 * r + 6]);
    bool same = true;
    for (size_t k = 0; k < cpu.Cells.size() && same; ++k)
    {
      same = paths[MaximumSteps * r + k] == cpu.Cells[k] &&
        (k >= cpu.Exits.size() || std::memcmp(&exits[MaximumSteps * r + k], &cpu.Exits[k], sizeof(Real)) == 0);
    }
    for (size_t k = 0; k < cpu.Entries.size() && same; ++k)
    {
      same = entries[MaximumSteps * r + k] == cpu.Entries[k] &&
        std::memcmp(&entryT[MaximumSteps * r + k], &cpu.EntryT[k], sizeof(Real)) == 0;
      if (!same && std::getenv("HRC_WALK_DEBUG"))
      {
        std::cerr << "  entry " << k << ": C++ " << cpu.Entries[k] << " " << cpu.EntryT[k] << " GLSL "
                  << entries[MaximumSteps * r + k] << " " << entryT[MaximumSteps * r + k] << std::endl;
      }
    }
    out.Ties += cpu.Tie ? 1 : 0;
    out.VectorCells += cpu.VectorCells;
    out.VectorTies += cpu.VectorTies;
    out.VectorMismatches += cpu.VectorMismatches;
    out.Trapped += cpu.Trapped ? 1 : 0;
    out.Lost += cpu.Cells.back() == -2 && !cpu.Trapped ? 1 : 0;
    if (!same)
    {
      ++out.Mismatches;
      if (!cpu.Tie)
      {
        std::cerr << name << (fp64 ? " fp64" : " fp32") << ": ray " << used[r]
                  << ": the GLSL walk differs from the C++ walk with no tie" << std::endl;
        if (std::getenv("HRC_WALK_DEBUG"))
        {
          for (size_t k = 0; k < cpu.Cells.size(); ++k)
          {
            std::cerr << "  " << k << ": C++ " << cpu.Cells[k] << " "
                      << (k < cpu.Exits.size() ? cpu.Exits[k] : Real(0)) << "  GLSL "
                      << paths[MaximumSteps * r + k] << " " << exits[MaximumSteps * r + k] << std::endl;
          }
        }
      }
    }
    if (chordBox && rays[used[r]].Exact)
    {
      // The line's chord through the box, against the walk's entry and last exit.
      double low = -std::numeric_limits<double>::infinity(), high = -low;
      for (int i = 0; i < 3; ++i)
      {
        const double o = lines[r].Anchor[i], d = lines[r].Direction[i];
        if (d != 0.0)
        {
          double t0 = (chordBox[2 * i] - shift[i] - o) / d, t1 = (chordBox[2 * i + 1] - shift[i] - o) / d;
          low = std::max(low, std::min(t0, t1));
          high = std::min(high, std::max(t0, t1));
        }
      }
      const double walked = static_cast<double>(cpu.Exits.back()) - rayData[8 * r + 6];
      const double error = std::abs(walked - (high - low)) / (high - low);
      out.WorstChord = std::max(out.WorstChord, error);
      bool monotone = true;
      for (size_t k = 1; k < cpu.Exits.size(); ++k)
      {
        monotone = monotone && cpu.Exits[k] >= cpu.Exits[k - 1];
      }
      if (!(error < 1e3 * std::numeric_limits<Real>::epsilon()) || !monotone || cpu.Tie)
      {
        ++out.ChordErrors;
      }
    }
  }
  double worstFrame = 0.0;
  out.FrameMisfits = CheckFrames(mesh, twins, frameProgram, worstFrame);
  std::cout << "| " << name << " | " << (fp64 ? "double" : "single") << " | " << out.Rays << " | "
            << out.Mismatches << " | " << out.Ties << " | " << out.Trapped << " | " << out.Lost << " | "
            << worstFrame << " |";
  if (chordBox)
  {
    std::cout << " worst chord error " << out.WorstChord << ", " << out.ChordErrors << " failed";
  }
  if (out.VectorCells > 0)
  {
    std::cout << " vector edge sides: " << out.VectorMismatches << " of " << out.VectorCells
              << " cells differ (" << out.VectorTies << " with an exact 0)";
  }
  std::cout << std::endl;
  return out;
}

std::vector<Ray> RandomRays(vtkDataSet* grid, int count, std::mt19937_64& random)
{
  double b[6];
  grid->GetBounds(b);
  const double centre[3] = { 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5]) };
  const double radius = std::sqrt((b[1] - b[0]) * (b[1] - b[0]) + (b[3] - b[2]) * (b[3] - b[2]) +
    (b[5] - b[4]) * (b[5] - b[4]));
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Ray> rays(count);
  for (Ray& ray : rays)
  {
    double v[3] = { normal(random), normal(random), normal(random) };
    const double length = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    double target[3];
    for (int i = 0; i < 3; ++i)
    {
      ray.Origin[i] = centre[i] + 2.0 * radius * v[i] / length;
      target[i] = b[2 * i] + (b[2 * i + 1] - b[2 * i]) * unit(random);
    }
    double norm = 0.0;
    for (int i = 0; i < 3; ++i)
    {
      ray.Direction[i] = target[i] - ray.Origin[i];
      norm += ray.Direction[i] * ray.Direction[i];
    }
    for (int i = 0; i < 3; ++i)
    {
      ray.Direction[i] /= std::sqrt(norm);
    }
  }
  return rays;
}

// Rays of the plain n^3 lattice where every side is a tie: along grid
// lines (through edges), through vertices along the diagonals of faces and
// of cells, and from random points through random vertices.
std::vector<Ray> ExactRays(int n, std::mt19937_64& random)
{
  std::vector<Ray> rays;
  std::uniform_int_distribution<int> index(1, n - 1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double directions[][3] = { { 0, 0, 1 }, { 1, 0, 0 }, { 0, -1, 0 }, { 1, 1, 0 },
    { 1, 0, 1 }, { 0, 1, -1 }, { 1, 1, 1 }, { -1, 1, 1 } };
  for (int k = 0; k < 400; ++k)
  {
    Ray ray;
    ray.Exact = true;
    const double vertex[3] = { double(index(random)), double(index(random)), double(index(random)) };
    const double* d = directions[k % 8];
    double length = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (k >= 320)
    {
      // From anywhere outside through a vertex.
      double from[3] = { -2.0 + (n + 4) * unit(random), -2.0 + (n + 4) * unit(random), -3.0 };
      length = 0.0;
      for (int i = 0; i < 3; ++i)
      {
        ray.Direction[i] = vertex[i] - from[i];
        length += ray.Direction[i] * ray.Direction[i];
      }
      length = std::sqrt(length);
      for (int i = 0; i < 3; ++i)
      {
        ray.Direction[i] /= length;
        ray.Origin[i] = from[i];
      }
      rays.push_back(ray);
      continue;
    }
    for (int i = 0; i < 3; ++i)
    {
      ray.Direction[i] = d[i] / length;
      ray.Origin[i] = vertex[i] - 3.0 * n * ray.Direction[i];
    }
    rays.push_back(ray);
  }
  return rays;
}

template <typename Real>
int RunPrecision(int argc, char* argv[], int rayCount)
{
  const bool fp64 = std::is_same<Real, double>::value;
  std::string source = hexraycast_osmesa::ComputeHeader(fp64, true);
  std::string main = ComputeMain;
  Replace(main, "//VTK::Walk", walk::TablesGLSL() + vtkHexahedralWalkGLSL);
  source += main;
  const GLuint program = Compile(source);
  std::string frameSource = hexraycast_osmesa::ComputeHeader(fp64);
  frameSource += vtkHexahedralCellFrameGLSL;
  frameSource += FrameMain;
  const GLuint frameProgram = Compile(frameSource);
  if (!program || !frameProgram)
  {
    return 1;
  }
  std::mt19937_64 random(20261216);
  int failed = 0;
  const auto check = [&](const Outcome& o, bool exact, bool folds = false) {
    // Every difference must come with a tie on the C++ side, and the walk
    // is never left without a way out but by a tie, or where overlapping
    // cells (a fold) send it back and forth at one t (then it stops there:
    // the CPU re-enters at the next boundary entry, the GPU in its next pass).
    failed += o.Mismatches > o.Ties ? 1 : 0;
    failed += o.Lost > o.Ties ? 1 : 0;
    failed += !folds && o.Trapped > 0 ? 1 : 0;
    failed += exact && o.ChordErrors > 0 ? 1 : 0;
    failed += o.Rays < 10 ? 1 : 0;
    failed += o.FrameMisfits > 0 ? 1 : 0;
    failed += o.VectorMismatches > 0 ? 1 : 0;
  };

  vtkNew<vtkXMLUnstructuredGridReader> canReader;
  canReader->SetFileName(DataFile(argc, argv, "can.vtu").c_str());
  canReader->Update();
  vtkSmartPointer<vtkUnstructuredGrid> can = canReader->GetOutput();
  AddCoordinateField(can);
  check(RunMesh<Real>("can", can, RandomRays(can, rayCount, random), program, frameProgram, nullptr), false, true);

  vtkSmartPointer<vtkUnstructuredGrid> comb = hexraycast_test::ReadPlot3D(argc, argv, "comb");
  AddCoordinateField(comb);
  check(RunMesh<Real>("combustor", comb, RandomRays(comb, rayCount, random), program, frameProgram, nullptr), false);

  std::uniform_real_distribution<double> jitter(-0.4, 0.4);
  const int n = 6;
  auto twisted = Lattice(n, [&](int i, int j, int k, double p[3]) {
    if (i > 0 && i < n && j > 0 && j < n && k > 0 && k < n)
    {
      for (int a = 0; a < 3; ++a)
      {
        p[a] += jitter(random);
      }
    }
  });
  check(RunMesh<Real>("twisted lattice", twisted, RandomRays(twisted, rayCount, random), program, frameProgram, nullptr), false);

  auto folded = Lattice(n, [&](int i, int j, int k, double p[3]) {
    if (i == 3 && j == 3 && k == 3)
    {
      p[0] += 1.3; // through the next cells' faces
      p[1] += 0.4;
    }
  });
  check(RunMesh<Real>("folded lattice", folded, RandomRays(folded, rayCount, random), program, frameProgram, nullptr), false, true);

  auto inverted = Lattice(n, [](int, int, int, double*) {}, true);
  check(RunMesh<Real>("inverted lattice", inverted, RandomRays(inverted, rayCount, random), program, frameProgram, nullptr), false);

  auto plain = Lattice(n, [](int, int, int, double*) {});
  const double box[6] = { 0.0, double(n), 0.0, double(n), 0.0, double(n) };
  check(RunMesh<Real>("plain lattice, exact ties", plain, ExactRays(n, random), program, frameProgram, box), true);
  // The same as two blocks whose shared face's points are not merged: the
  // packing matches that face, and the walk crosses it as any other.
  auto blocks = Lattice(n, [](int, int, int, double*) {}, false, n / 2);
  check(RunMesh<Real>("two unmerged blocks, exact ties", blocks, ExactRays(n, random), program, frameProgram, box), true);
  // Hexahedra, wedges, pyramids and tetrahedra sharing whole faces: exact
  // ties through their vertices and edges, and the same cells twisted.
  const auto mixed = [&](double jitter) {
    vtkNew<vtkHexahedralLatticeSource> source;
    source->SetDimensions(n, n, n);
    source->SetLength(n, n, n);
    source->SetMixedCells(true);
    source->SetJitter(jitter);
    source->Update();
    return vtkSmartPointer<vtkUnstructuredGrid>(source->GetOutput());
  };
  auto mixedPlain = mixed(0.0);
  check(RunMesh<Real>("mixed cells, exact ties", mixedPlain, ExactRays(n, random), program, frameProgram, box), true);
  auto mixedTwisted = mixed(0.4);
  check(RunMesh<Real>("twisted mixed cells", mixedTwisted, RandomRays(mixedTwisted, rayCount, random), program, frameProgram, nullptr), false);
  glDeleteProgram(program);
  glDeleteProgram(frameProgram);
  return failed;
}
} // namespace

int TestHexahedralWalk(int argc, char* argv[])
{
  const int rayCount = argc > 1 && argv[1][0] != '-' ? std::max(1, std::atoi(argv[1])) : 4000;
  return hexraycast_osmesa::RunMain("walk", [&] {
    std::cout << "| mesh | precision | rays | GLSL differs | C++ ties | trapped by a fold | "
                 "no way out | frames: worst error / bound |"
              << std::endl;
    int failed = RunPrecision<float>(argc, argv, rayCount);
    failed += RunPrecision<double>(argc, argv, rayCount);
    return failed;
  });
}
