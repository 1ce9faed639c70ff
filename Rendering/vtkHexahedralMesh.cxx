// SPDX-License-Identifier: BSD-3-Clause
#include "vtkHexahedralMesh.h"

#include "vtkCellArray.h"
#include "vtkCellType.h"
#include "vtkCommand.h"
#include "vtkDataArray.h"
#include "vtkHexahedralIsoparametric.h"
#include "vtkHexahedralRayIntegration.h"
#include "vtkHexahedralThreads.h"
#include "vtkHexahedralWalk.h"
#include "vtkIdList.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPoints.h"
#include "vtkUnstructuredGrid.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <numeric>
#include <thread>
#include <utility>
#include <vector>

vtkStandardNewMacro(vtkHexahedralMesh);

namespace
{
using glm::dmat3;
using glm::dvec3;
using glm::dvec4;

using vtkHexahedralWalk::DiagonalSplit;
using vtkHexahedralWalk::HexFaces;
// A quad face is split along the diagonal through its lowest point id, so the
// two cells that share it split it alike.

// VTK_VOXEL's vertex i is VTK_HEXAHEDRON's vertex VoxelToHex[i].
constexpr int VoxelToHex[8] = { 0, 1, 3, 2, 4, 5, 7, 6 };

// The other linear cells as hexahedra whose collapsed edges repeat a corner
// (hexahedron vertex i is the cell's corner ...ToHex[i]): a wedge has its
// triangles at the bottom and the top, a pyramid its apex and a tetrahedron
// its fourth point on top. A cell in VTK's vertex order is a hexahedron with
// a positive Jacobian: VTK's wedge turns its triangle (0, 1, 2) away from
// (3, 4, 5), its pyramid's base and its tetrahedron's (0, 1, 2) face their
// apex.
constexpr int WedgeToHex[8] = { 0, 2, 1, 1, 3, 5, 4, 4 };
constexpr int PyramidToHex[8] = { 0, 1, 2, 3, 4, 4, 4, 4 };
constexpr int TetraToHex[8] = { 0, 1, 2, 2, 3, 3, 3, 3 };

// The terms of the fit (bit k: coefficient k, in TrilinearRow's order) that
// a cell's corners determine, by the shape its repeated points make
// (vtkHexahedralWalk::ShapeOf): all 8 for a hexahedron; 1 u v w vw uw for a
// wedge, 1 u v w uv for a pyramid and 1 u v w for a tetrahedron, laid out as
// WedgeToHex, PyramidToHex and TetraToHex lay them out; 0 for any other
// pattern of repeated points.
template <class Ids>
unsigned FitTerms(const Ids& ids)
{
  switch (vtkHexahedralWalk::ShapeOf(ids))
  {
    case vtkHexahedralWalk::CellShape::Hexahedron:
      return 0xFF;
    case vtkHexahedralWalk::CellShape::Wedge:
      return 0x6F;
    case vtkHexahedralWalk::CellShape::Pyramid:
      return 0x1F;
    case vtkHexahedralWalk::CellShape::Tetrahedron:
      return 0x0F;
    default:
      return 0;
  }
}

using FaceKey = std::array<int, 4>;       // a face's packed point indices (same order)

// Sorts a face's 4 point ids (a sorting network of 5 exchanges).
template <class Key>
void SortQuadKey(Key& key)
{
  const auto order = [&key](int a, int b) {
    const auto low = std::min(key[a], key[b]), high = std::max(key[a], key[b]);
    key[a] = low;
    key[b] = high;
  };
  order(0, 1);
  order(2, 3);
  order(0, 2);
  order(1, 3);
  order(1, 2);
}

// The triangles of face `corners` of the cell with point ids `ids`.
const int (*FaceTriangles(const std::array<vtkIdType, 8>& ids, const int corners[4]))[3]
{
  int lowest = 0;
  for (int k = 1; k < 4; ++k)
  {
    lowest = ids[corners[k]] < ids[corners[lowest]] ? k : lowest;
  }
  return DiagonalSplit[lowest % 2];
}

// A face's key: its 4 point ids sorted, and a face with one point repeated
// (a triangle) keyed by its 3 points with the last repeated, so that the
// triangle faces of cells of any type that share their points match.
template <class Key>
void MakeFaceKey(Key& key)
{
  SortQuadKey(key);
  if (key[0] == key[1] && key[1] != key[2] && key[2] != key[3])
  {
    key = { key[1], key[2], key[3], key[3] };
  }
  else if (key[1] == key[2] && key[0] != key[1] && key[2] != key[3])
  {
    key = { key[0], key[1], key[3], key[3] };
  }
}

// Whether a face key (MakeFaceKey) has fewer than 3 points: no area, no
// neighbour.
template <class Key>
bool IsCollapsed(const Key& key)
{
  return key[0] == key[1] || key[1] == key[2];
}

// Whether a face key (MakeFaceKey) is a triangle's.
template <class Key>
bool IsTriangle(const Key& key)
{
  return !IsCollapsed(key) && key[2] == key[3];
}
// An allocator whose resize leaves the values uninitialized, as
// vtkAOSDataArrayTemplate's storage is: the arrays the packing fills in
// parallel have their pages first touched by those loops, not zeroed in a
// serial pass before them.
template <class T>
struct UninitializedAllocator : std::allocator<T>
{
  template <class U>
  struct rebind
  {
    using other = UninitializedAllocator<U>;
  };
  UninitializedAllocator() = default;
  template <class U>
  UninitializedAllocator(const UninitializedAllocator<U>&) noexcept
  {
  }
  template <class U>
  void construct(U* p) noexcept
  {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args)
  {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
// An array every element of which the packing writes before it reads it.
template <class T>
using Filled = std::vector<T, UninitializedAllocator<T>>;

// The key (MakeFaceKey) of face `corners` of the cell with point ids `ids`,
// in packed point indices.
FaceKey FaceKeyOf(
  const std::array<vtkIdType, 8>& ids, const int corners[4], const std::vector<int>& packedPoint)
{
  FaceKey key;
  for (int k = 0; k < 4; ++k)
  {
    key[k] = packedPoint[ids[corners[k]]];
  }
  MakeFaceKey(key);
  return key;
}

// The keys of the face instances (instance 6 c + lf: local face lf of cell
// c), made from the cells' point ids where they are needed rather than
// stored, where 6 keys a cell would take 96 bytes.
struct FaceKeys
{
  const Filled<std::array<vtkIdType, 8>>& CellPoints;
  const std::vector<int>& PackedPoint;

  FaceKey operator()(vtkIdType fi) const
  {
    return FaceKeyOf(this->CellPoints[fi / 6], HexFaces[fi % 6], this->PackedPoint);
  }
  vtkIdType Size() const { return 6 * static_cast<vtkIdType>(this->CellPoints.size()); }
};

// Three sorted points of a boundary face (packed indices), and the face
// instance (-1: not matched); ordered by the points.
struct PartialKey
{
  std::array<int, 3> Points;
  int Face;
  bool operator<(const PartialKey& other) const { return this->Points < other.Points; }
};

// First offending input cell and how many, for one kind of bad input.
struct Offenders
{
  vtkIdType Count = 0;
  vtkIdType First = -1;
  void Add(vtkIdType cell)
  {
    if (this->Count++ == 0)
    {
      this->First = cell;
    }
  }
  // Warns, if there are any, that "<Count> cells <what> (first: input cell <First>)."
  void Warn(vtkObject* self, const char* what) const
  {
    if (this->Count)
    {
      vtkWarningWithObjectMacro(
        self, << this->Count << " cells " << what << " (first: input cell " << this->First << ").");
    }
  }
};

// The 8 monomials of the trilinear fit at a local point.
void TrilinearRow(const dvec3& q, double row[8])
{
  row[0] = 1.0;
  row[1] = q.x;
  row[2] = q.y;
  row[3] = q.z;
  row[4] = q.x * q.y;
  row[5] = q.y * q.z;
  row[6] = q.x * q.z;
  row[7] = q.x * q.y * q.z;
}

// Whether the field VTK interpolates in a cell of vertices p (hexahedron
// order, with a wedge's, pyramid's or tetrahedron's repeats; `terms` its
// FitTerms) differs from the fitted one: the cell is not a parallelepiped
// (its trilinear map has a term in rs, rt, st or rst), not an affine wedge
// (its three edges between the triangles are not one vector), and not a
// tetrahedron. A pyramid always differs: VTK's field is rational in it.
bool NeedsIsoparametric(const dvec3 p[8], unsigned terms)
{
  double size = 0.0;
  for (int i = 1; i < 8; ++i)
  {
    size = std::max(size, glm::length(p[i] - p[0]));
  }
  const double tiny = 64.0 * std::numeric_limits<double>::epsilon() * size;
  const auto zero = [tiny](const dvec3& v) { return glm::length(v) <= tiny; };
  switch (terms)
  {
    case 0xFF: // the coefficients of rs, rt, st and rst in the trilinear map
      return !(zero(p[0] - p[1] + p[2] - p[3]) && zero(p[0] - p[1] - p[4] + p[5]) &&
        zero(p[0] - p[3] - p[4] + p[7]) && zero(-p[0] + p[1] - p[2] + p[3] + p[4] - p[5] + p[6] - p[7]));
    case 0x6F: // WedgeToHex: edges (0, 4), (1, 5) and (2, 6)
      return !(zero((p[4] - p[0]) - (p[5] - p[1])) && zero((p[4] - p[0]) - (p[6] - p[2])));
    case 0x0F:
      return false;
    default:
      return true;
  }
}

// The system that fits the terms `terms` (FitTerms, not 0) through the
// corners q (in the cell's frame): one row (TrilinearRow) per distinct
// corner, then one unit row per term left out. corner[i] is the corner
// whose value is row i's right-hand side, -1 for a unit row (0).
void FitSystem(const dvec3 q[8], unsigned terms, double m[8][8], int corner[8])
{
  // The distinct corners of each pattern: all, or the wedge's (WedgeToHex),
  // the pyramid's or the tetrahedron's.
  static constexpr int Distinct[4][8] = { { 0, 1, 2, 3, 4, 5, 6, 7 }, { 0, 1, 2, 4, 5, 6, -1, -1 },
    { 0, 1, 2, 3, 4, -1, -1, -1 }, { 0, 1, 2, 4, -1, -1, -1, -1 } };
  const int* distinct = Distinct[terms == 0xFF ? 0 : terms == 0x6F ? 1 : terms == 0x1F ? 2 : 3];
  int row = 0;
  for (; row < 8 && distinct[row] >= 0; ++row)
  {
    corner[row] = distinct[row];
    TrilinearRow(q[distinct[row]], m[row]);
  }
  for (int k = 0; k < 8; ++k)
  {
    if (!((terms >> k) & 1))
    {
      corner[row] = -1;
      std::fill(m[row], m[row] + 8, 0.0);
      m[row++][k] = 1.0;
    }
  }
}

// The range of the fitted field over the box that holds the cell's corners
// (q, in its frame), widened by 1e-3 of the box: a trilinear polynomial takes
// its extremes over a box at its corners, here evaluated as
// (c0 + c1 u) + (c2 + c4 u) v + ((c3 + c6 u) + (c5 + c7 u) v) w. Rounded
// outwards to float.
void BoundCellField(const double c[8], const dvec3 q[8], float range[2])
{
  dvec3 low(std::numeric_limits<double>::max()), high(std::numeric_limits<double>::lowest());
  for (int i = 0; i < 8; ++i)
  {
    low = glm::min(low, q[i]);
    high = glm::max(high, q[i]);
  }
  const dvec3 pad = 1e-3 * (high - low);
  low -= pad;
  high += pad;
  double fLow = std::numeric_limits<double>::infinity(), fHigh = -fLow;
  for (int a = 0; a < 2; ++a)
  {
    const double u = a ? high.x : low.x;
    const double k0 = c[0] + c[1] * u, k1 = c[2] + c[4] * u, k2 = c[3] + c[6] * u,
                 k3 = c[5] + c[7] * u;
    for (int b = 0; b < 2; ++b)
    {
      const double v = b ? high.y : low.y;
      const double e0 = k0 + k1 * v, e1 = k2 + k3 * v;
      for (int d = 0; d < 2; ++d)
      {
        const double f = e0 + e1 * (d ? high.z : low.z);
        fLow = std::min(fLow, f);
        fHigh = std::max(fHigh, f);
      }
    }
  }
  // The evaluation's rounding, generously: each monomial at its largest over the box.
  const dvec3 m = glm::max(glm::abs(low), glm::abs(high));
  const double size = std::abs(c[0]) + std::abs(c[1]) * m.x + std::abs(c[2]) * m.y +
    std::abs(c[3]) * m.z + std::abs(c[4]) * m.x * m.y + std::abs(c[5]) * m.y * m.z +
    std::abs(c[6]) * m.x * m.z + std::abs(c[7]) * m.x * m.y * m.z;
  const double rounding = 64.0 * std::numeric_limits<double>::epsilon() * size;
  range[0] = std::nextafter(static_cast<float>(fLow - rounding), -std::numeric_limits<float>::infinity());
  range[1] = std::nextafter(static_cast<float>(fHigh + rounding), std::numeric_limits<float>::infinity());
  if (!(range[0] <= range[1])) // NaN coefficients: never skip
  {
    range[0] = -std::numeric_limits<float>::infinity();
    range[1] = std::numeric_limits<float>::infinity();
  }
}

double MatrixNorm1(const double m[8][8])
{
  double norm = 0.0;
  for (int j = 0; j < 8; ++j)
  {
    double column = 0.0;
    for (int i = 0; i < 8; ++i)
    {
      column += std::abs(m[i][j]);
    }
    norm = std::max(norm, column);
  }
  return norm;
}

// The row at or below `col` with the largest entry in column col (partial
// pivoting), -1 if that entry is not above `tiny` (singular).
template <int Width>
int PivotRow(const double (&a)[8][Width], int col, double tiny)
{
  int pivot = col;
  for (int i = col + 1; i < 8; ++i)
  {
    pivot = std::abs(a[i][col]) > std::abs(a[pivot][col]) ? i : pivot;
  }
  return std::abs(a[pivot][col]) > tiny ? pivot : -1;
}

// Inverse by Gauss-Jordan elimination with partial pivoting, in place (the
// inverse's columns take the eliminated ones'); false if singular: a pivot
// not above 1e-13 of `norm`, the matrix's 1-norm.
bool InvertMatrix8(const double m[8][8], double norm, double inverse[8][8])
{
  double a[8][8];
  std::copy(&m[0][0], &m[0][0] + 64, &a[0][0]);
  int swapped[8];
  for (int col = 0; col < 8; ++col)
  {
    const int pivot = PivotRow(a, col, 1e-13 * norm);
    if (pivot < 0)
    {
      return false;
    }
    swapped[col] = pivot;
    if (pivot != col)
    {
      std::swap_ranges(a[col], a[col] + 8, a[pivot]);
    }
    const double scale = 1.0 / a[col][col];
    a[col][col] = 1.0;
    for (int j = 0; j < 8; ++j)
    {
      a[col][j] *= scale;
    }
    for (int i = 0; i < 8; ++i)
    {
      if (i != col)
      {
        const double factor = a[i][col];
        a[i][col] = 0.0;
        for (int j = 0; j < 8; ++j)
        {
          a[i][j] -= factor * a[col][j];
        }
      }
    }
  }
  // Row interchanges of the matrix are column interchanges of its inverse.
  for (int col = 7; col >= 0; --col)
  {
    if (swapped[col] != col)
    {
      for (int i = 0; i < 8; ++i)
      {
        std::swap(a[i][col], a[i][swapped[col]]);
      }
    }
  }
  std::copy(&a[0][0], &a[0][0] + 64, &inverse[0][0]);
  return true;
}

// The solution of m c = f by Gaussian elimination with partial pivoting and
// InvertMatrix8's test for a singular pivot; false if singular. A third of
// the inversion's work: the packing needs the coefficients, not the inverse.
bool SolveMatrix8(const double m[8][8], double norm, const double f[8], double c[8])
{
  double a[8][9], reciprocal[8];
  for (int i = 0; i < 8; ++i)
  {
    std::copy(m[i], m[i] + 8, a[i]);
    a[i][8] = f[i];
  }
  for (int col = 0; col < 8; ++col)
  {
    const int pivot = PivotRow(a, col, 1e-13 * norm);
    if (pivot < 0)
    {
      return false;
    }
    if (pivot != col)
    {
      std::swap(a[col], a[pivot]);
    }
    reciprocal[col] = 1.0 / a[col][col];
    for (int i = col + 1; i < 8; ++i)
    {
      const double factor = a[i][col] * reciprocal[col];
      for (int j = 0; j < 9; ++j) // the whole row: a fixed length the compiler vectorizes
      {
        a[i][j] -= factor * a[col][j];
      }
    }
  }
  for (int i = 7; i >= 0; --i)
  {
    double sum = a[i][8];
    for (int j = 7; j > i; --j) // the unknown just found last: the rest of the sum need not wait
    {
      sum -= a[i][j] * c[j];
    }
    c[i] = sum * reciprocal[i];
  }
  return true;
}

// Pseudo-inverse by one-sided Jacobi SVD, singular values below 1e-13 of the
// largest dropped (the original method's least-squares fit). Returns false
// if any was dropped.
bool PseudoInvertMatrix8(const double m[8][8], double inverse[8][8])
{
  double u[8][8], v[8][8];
  for (int i = 0; i < 8; ++i)
  {
    for (int j = 0; j < 8; ++j)
    {
      u[i][j] = m[i][j];
      v[i][j] = (i == j) ? 1.0 : 0.0;
    }
  }
  for (int sweep = 0; sweep < 60; ++sweep)
  {
    double offDiagonal = 0.0;
    for (int p = 0; p < 7; ++p)
    {
      for (int q = p + 1; q < 8; ++q)
      {
        double alpha = 0.0, beta = 0.0, gamma = 0.0;
        for (int i = 0; i < 8; ++i)
        {
          alpha += u[i][p] * u[i][p];
          beta += u[i][q] * u[i][q];
          gamma += u[i][p] * u[i][q];
        }
        if (gamma == 0.0 || std::abs(gamma) <= 1e-15 * std::sqrt(alpha * beta))
        {
          continue;
        }
        offDiagonal = std::max(offDiagonal, std::abs(gamma) / std::sqrt(alpha * beta));
        const double zeta = (beta - alpha) / (2.0 * gamma);
        const double t = std::copysign(1.0, zeta) / (std::abs(zeta) + std::sqrt(1.0 + zeta * zeta));
        const double c = 1.0 / std::sqrt(1.0 + t * t), s = c * t;
        for (int i = 0; i < 8; ++i)
        {
          const double up = u[i][p], uq = u[i][q];
          u[i][p] = c * up - s * uq;
          u[i][q] = s * up + c * uq;
          const double vp = v[i][p], vq = v[i][q];
          v[i][p] = c * vp - s * vq;
          v[i][q] = s * vp + c * vq;
        }
      }
    }
    if (offDiagonal < 1e-15)
    {
      break;
    }
  }
  double sigma[8], sigmaMax = 0.0;
  for (int j = 0; j < 8; ++j)
  {
    double norm = 0.0;
    for (int i = 0; i < 8; ++i)
    {
      norm += u[i][j] * u[i][j];
    }
    sigma[j] = std::sqrt(norm);
    sigmaMax = std::max(sigmaMax, sigma[j]);
  }
  bool fullRank = true;
  for (int i = 0; i < 8; ++i)
  {
    for (int j = 0; j < 8; ++j)
    {
      inverse[i][j] = 0.0;
    }
  }
  for (int k = 0; k < 8; ++k)
  {
    if (!(sigma[k] > 1e-13 * sigmaMax))
    {
      fullRank = false;
      continue;
    }
    // inverse += v_k (u_k / sigma_k)^T / sigma_k
    const double w = 1.0 / (sigma[k] * sigma[k]);
    for (int i = 0; i < 8; ++i)
    {
      for (int j = 0; j < 8; ++j)
      {
        inverse[i][j] += v[i][k] * u[j][k] * w;
      }
    }
  }
  return fullRank;
}

// vtkHexahedralMesh::ComputeCellFrame in the precision Real; `det`, if
// given, gets the axes' determinant.
template <typename Real>
bool CellFrameOf(const Real vertices[8][3], Real origin[3], Real toLocal[3][3], Real* det = nullptr)
{
  using vec3 = glm::vec<3, Real>;
  vec3 p[8];
  vec3 sum(0);
  for (int i = 0; i < 8; ++i)
  {
    p[i] = vec3(vertices[i][0], vertices[i][1], vertices[i][2]);
    sum += p[i];
  }
  const Real eighth(0.125);
  const vec3 o = sum * eighth;
  const vec3 u = ((p[1] - p[0]) + (p[2] - p[3]) + (p[5] - p[4]) + (p[6] - p[7])) * eighth;
  const vec3 v = ((p[3] - p[0]) + (p[2] - p[1]) + (p[7] - p[4]) + (p[6] - p[5])) * eighth;
  const vec3 w = ((p[4] - p[0]) + (p[5] - p[1]) + (p[6] - p[2]) + (p[7] - p[3])) * eighth;
  const vec3 vw = glm::cross(v, w), wu = glm::cross(w, u), uv = glm::cross(u, v);
  const Real volume = glm::dot(u, vw);
  const bool framed =
    std::abs(volume) > Real(1e-12) * (glm::length(u) * glm::length(v) * glm::length(w));
  const vec3 rows[3] = { framed ? vw / volume : vec3(1, 0, 0), framed ? wu / volume : vec3(0, 1, 0),
    framed ? uv / volume : vec3(0, 0, 1) };
  if (det)
  {
    *det = volume;
  }
  for (int i = 0; i < 3; ++i)
  {
    origin[i] = o[i];
    for (int j = 0; j < 3; ++j)
    {
      toLocal[i][j] = rows[i][j];
    }
  }
  return framed;
}

// The frame of the vertices p rounded to Real, as doubles (GLM's
// column-major toLocal); false for a flat cell. `det` gets the axes'
// determinant.
template <typename Real>
bool FrameOf(const dvec3 p[8], dvec3& origin, dmat3& toLocal, double& det)
{
  Real vertices[8][3], o[3], rows[3][3], volume;
  for (int i = 0; i < 8; ++i)
  {
    for (int k = 0; k < 3; ++k)
    {
      vertices[i][k] = static_cast<Real>(p[i][k]);
    }
  }
  const bool framed = CellFrameOf(vertices, o, rows, &volume);
  for (int i = 0; i < 3; ++i)
  {
    origin[i] = o[i];
    for (int j = 0; j < 3; ++j)
    {
      toLocal[j][i] = rows[i][j];
    }
  }
  det = volume;
  return framed;
}

double ScalarOf(vtkDataArray* array, vtkIdType tuple, int component)
{
  const int nc = array->GetNumberOfComponents();
  if (component >= 0 || nc == 1)
  {
    return array->GetComponent(tuple, std::min(std::max(component, 0), nc - 1));
  }
  double sum = 0.0;
  for (int c = 0; c < nc; ++c)
  {
    const double value = array->GetComponent(tuple, c);
    sum += value * value;
  }
  return std::sqrt(sum);
}

} // namespace

namespace
{
// A cell rounded to another precision, once each value.
template <typename From, typename To>
void RoundCell(const vtkHexahedralMesh::CellOf<From>& from, vtkHexahedralMesh::CellOf<To>& to)
{
  const auto round = [](const From* in, To* out, int n) {
    for (int i = 0; i < n; ++i)
    {
      out[i] = static_cast<To>(in[i]);
    }
  };
  round(from.Origin, to.Origin, 3);
  round(&from.ToLocal[0][0], &to.ToLocal[0][0], 9);
  round(from.Coefficients, to.Coefficients, 8);
  std::copy(from.Neighbors, from.Neighbors + 6, to.Neighbors);
  std::copy(from.PointIds, from.PointIds + 8, to.PointIds);
  to.Topology = from.Topology;
}

// Pairs the face instances that share a face. `instances` (count of them)
// are sorted by their sorted point keys, keyAt(k) the key of instances[k]:
// two instances of different cells with one key, not collapsed, are each
// other's partner; more than two make the face non-manifold (-2).
template <class KeyAt>
void PairFaceInstances(const int* instances, int count, KeyAt&& keyAt, std::vector<int>& partner)
{
  for (int run = 0; run < count;)
  {
    int runEnd = run + 1;
    while (runEnd < count && keyAt(runEnd) == keyAt(run))
    {
      ++runEnd;
    }
    const int a = instances[run];
    if (runEnd - run == 2 && !IsCollapsed(keyAt(run)) && a / 6 != instances[run + 1] / 6)
    {
      partner[a] = instances[run + 1];
      partner[instances[run + 1]] = a;
    }
    else if (runEnd - run > 2 && !IsCollapsed(keyAt(run)))
    {
      for (int i = run; i < runEnd; ++i)
      {
        partner[instances[i]] = -2;
      }
    }
    run = runEnd;
  }
}

// MatchFacesAtCoincidentPoints's parts.

// The unmatched face instances with 3 points or more (`unmatched`, in
// order) and their points (`points`, in increasing order).
void UnmatchedFaces(const FaceKeys& keys, vtkIdType nPacked, const std::vector<int>& partner,
  std::vector<int>& unmatched, std::vector<int>& points)
{
  std::vector<unsigned char> onUnmatched(nPacked, 0);
  const vtkIdType nInstances = keys.Size();
  for (vtkIdType fi = 0; fi < nInstances; ++fi)
  {
    const FaceKey key = partner[fi] == -1 ? keys(fi) : FaceKey{ 0, 0, 0, 0 }; // matched: skipped
    if (IsCollapsed(key))
    {
      continue;
    }
    unmatched.push_back(static_cast<int>(fi));
    for (int p : key)
    {
      onUnmatched[p] = 1;
    }
  }
  for (vtkIdType p = 0; p < nPacked; ++p)
  {
    if (onUnmatched[p])
    {
      points.push_back(static_cast<int>(p));
    }
  }
}

// Each of `points` that sits at the bit-identical position of a lower one
// taken as the lowest of them in `canonical` (packed point to the point it
// is taken as; filled only if some are); returns how many.
vtkIdType TakeCoincidentPoints(
  const std::vector<double>& positions, std::vector<int>& points, std::vector<int>& canonical)
{
  const auto position = [&](int p) {
    return std::array<double, 3>{ positions[3 * p], positions[3 * p + 1], positions[3 * p + 2] };
  };
  // By position, then index: the first of each run is its lowest.
  std::sort(points.begin(), points.end(), [&](int a, int b) {
    const auto pa = position(a), pb = position(b);
    return pa != pb ? pa < pb : a < b;
  });
  vtkIdType taken = 0;
  for (size_t run = 0; run < points.size();)
  {
    size_t runEnd = run + 1;
    while (runEnd < points.size() && position(points[runEnd]) == position(points[run]))
    {
      ++runEnd;
    }
    if (runEnd - run > 1 && canonical.empty())
    {
      canonical.resize(positions.size() / 3);
      std::iota(canonical.begin(), canonical.end(), 0);
    }
    for (size_t i = run + 1; i < runEnd; ++i)
    {
      canonical[points[i]] = points[run];
      ++taken;
    }
    run = runEnd;
  }
  return taken;
}

// The unmatched faces matched again (PairFaceInstances) by their keys with
// each point taken as its canonical one.
void PairWithCanonicalPoints(const FaceKeys& keys, const std::vector<int>& unmatched,
  const std::vector<int>& canonical, std::vector<int>& partner)
{
  std::vector<std::pair<FaceKey, int>> rekeyed;
  for (int fi : unmatched)
  {
    FaceKey key = keys(fi);
    for (int& p : key)
    {
      p = canonical[p];
    }
    MakeFaceKey(key);
    rekeyed.emplace_back(key, fi);
  }
  std::sort(rekeyed.begin(), rekeyed.end());
  std::vector<int> instances;
  for (const auto& entry : rekeyed)
  {
    instances.push_back(entry.second);
  }
  PairFaceInstances(instances.data(), static_cast<int>(instances.size()),
    [&](int k) -> const FaceKey& { return rekeyed[k].first; }, partner);
}

// Only the points of faces matched now are taken as another: the others
// (coincident points of a collapsed pole, say) stay themselves in
// `canonical`, which is cleared if none is left; returns how many are.
vtkIdType KeepMatchedPoints(const FaceKeys& keys, const std::vector<int>& unmatched,
  const std::vector<int>& partner, std::vector<int>& canonical)
{
  std::vector<unsigned char> matched(canonical.size(), 0);
  for (int fi : unmatched)
  {
    for (int p : keys(fi))
    {
      matched[p] |= partner[fi] >= 0 ? 1 : 0;
    }
  }
  vtkIdType merged = 0;
  for (size_t p = 0; p < canonical.size(); ++p)
  {
    canonical[p] = matched[p] ? canonical[p] : static_cast<int>(p);
    merged += canonical[p] != static_cast<int>(p) ? 1 : 0;
  }
  if (merged == 0)
  {
    canonical.clear();
  }
  return merged;
}

// Faces between blocks appended without merging their points (as
// vtkAppendFilter does by default) are two unmatched faces at one position,
// and a ray would leave the mesh between them. The points of unmatched faces
// that sit at bit-identical positions (`positions`, 3 per packed point) are
// taken as one, the lowest-numbered, and those faces are matched again
// (PairFaceInstances, as the first matching); the points of the faces so
// matched are merged.
// `canonical` (packed point to the point it is taken as) is filled only if
// some were; returns how many.
vtkIdType MatchFacesAtCoincidentPoints(const std::vector<double>& positions, const FaceKeys& keys,
  std::vector<int>& partner, std::vector<int>& canonical)
{
  std::vector<int> unmatched, points;
  UnmatchedFaces(keys, static_cast<vtkIdType>(positions.size() / 3), partner, unmatched, points);
  if (TakeCoincidentPoints(positions, points, canonical) == 0)
  {
    return 0;
  }
  PairWithCanonicalPoints(keys, unmatched, canonical, partner);
  return KeepMatchedPoints(keys, unmatched, partner, canonical);
}

// The 1-norm condition number of a packed cell's fitting system, from its
// stored points and frame (in single precision, the rounded points: the
// packing fits to the unrounded ones), infinite where the packing fitted by
// least squares or kept the mean; `excluded` where that was because the
// cell is flat or its vertices coincide.
template <typename Real>
double ConditionOf(
  const vtkHexahedralMesh::CellOf<Real>& cell, const Real* points, bool globalFrame, bool& excluded)
{
  dvec3 p[8];
  for (int i = 0; i < 8; ++i)
  {
    const Real* point = points + 3 * static_cast<size_t>(cell.PointIds[i]);
    p[i] = dvec3(point[0], point[1], point[2]);
  }
  dvec3 origin;
  dmat3 toLocal;
  double det;
  excluded = false;
  if (!FrameOf<double>(p, origin, toLocal, det) && !globalFrame)
  {
    excluded = true;
    return std::numeric_limits<double>::infinity();
  }
  double m[8][8], inverse[8][8];
  dvec3 q[8];
  for (int i = 0; i < 8; ++i)
  {
    for (int r = 0; r < 3; ++r)
    {
      q[i][r] = cell.ToLocal[r][0] * (p[i].x - cell.Origin[0]) +
        cell.ToLocal[r][1] * (p[i].y - cell.Origin[1]) + cell.ToLocal[r][2] * (p[i].z - cell.Origin[2]);
    }
    TrilinearRow(q[i], m[i]);
  }
  const unsigned terms = FitTerms(cell.PointIds);
  if (!globalFrame && terms != 0)
  {
    int corner[8];
    FitSystem(q, terms, m, corner); // the system the packing solved
  }
  const double norm = MatrixNorm1(m);
  if ((!globalFrame && InvertMatrix8(m, norm, inverse)) || PseudoInvertMatrix8(m, inverse))
  {
    return norm * MatrixNorm1(inverse);
  }
  excluded = !globalFrame;
  return std::numeric_limits<double>::infinity();
}

// The arrays a ray caster reads, in one precision.
template <typename Real>
struct MeshArrays
{
  Filled<vtkHexahedralMesh::CellOf<Real>> Cells;
  std::vector<vtkHexahedralMesh::BoundaryTriangleOf<Real>> Boundary;
  std::vector<Real> Points; // 3 per point the cells use

  void Clear() { *this = MeshArrays(); } // frees the memory too

  size_t Bytes() const
  {
    return this->Cells.size() * sizeof(this->Cells[0]) +
      this->Boundary.size() * sizeof(this->Boundary[0]) +
      this->Points.size() * sizeof(Real);
  }

  void View(vtkHexahedralMesh::ArraysOf<Real>& arrays) const
  {
    arrays.Cells = this->Cells.data();
    arrays.BoundaryTriangles = this->Boundary.data();
    arrays.Points = this->Points.data();
  }

  // These arrays' boundary and points rounded to another precision, once
  // each value (the packing writes the cells in their precision).
  template <typename To>
  void RoundTo(MeshArrays<To>& out) const
  {
    out.Boundary.resize(this->Boundary.size());
    for (size_t t = 0; t < this->Boundary.size(); ++t)
    {
      const auto& from = this->Boundary[t];
      auto& to = out.Boundary[t];
      for (int k = 0; k < 9; ++k)
      {
        (&to.Points[0][0])[k] = static_cast<To>((&from.Points[0][0])[k]);
      }
      std::copy(from.PointIds, from.PointIds + 3, to.PointIds);
      to.Cell = from.Cell;
    }
    out.Points.assign(this->Points.begin(), this->Points.end());
  }
};
}

struct vtkHexahedralMesh::vtkInternals
{
  // The packing computes in double; with single precision the result is
  // rounded into Single and Double is freed.
  MeshArrays<double> Double;
  MeshArrays<float> Single;
  std::vector<vtkIdType> InputCellIds;
  bool GlobalFrame = false;          // the frame the cells were fitted in
  std::vector<double> Condition;     // per cell, computed on first request
  std::vector<float> PointGradients; // 3 per point, computed on first request
  std::vector<float> ModelDifferences; // per cell, computed on first request
  double WorstCondition = 0.0;
  Filled<float> CellRanges;          // 2 per cell
  vtkIdType NumberOfCells = 0, NumberOfFaces = 0, NumberOfBoundaryTriangles = 0,
            NumberOfPoints = 0;

  // What the last packing was made from.
  vtkUnstructuredGrid* Grid = nullptr;
  vtkDataArray* Scalars = nullptr;
  int Component = 0;
  bool CellData = false;
  vtkMTimeType GridTime = 0;
  vtkMTimeType ScalarsTime = 0;
  vtkMTimeType SettingsTime = 0;

  void Clear()
  {
    this->Double.Clear();
    this->Single.Clear();
    this->InputCellIds.clear();
    this->Condition.clear();
    this->PointGradients.clear();
    this->ModelDifferences.clear();
    this->WorstCondition = 0.0;
    this->CellRanges.clear();
    this->NumberOfCells = this->NumberOfFaces = this->NumberOfBoundaryTriangles = 0;
    this->NumberOfPoints = 0;
  }

  // Keeps the packed arrays in the precision asked for, and their sizes.
  void Keep(bool doublePrecision)
  {
    this->NumberOfCells =
      static_cast<vtkIdType>(doublePrecision ? this->Double.Cells.size() : this->Single.Cells.size());
    this->NumberOfBoundaryTriangles = static_cast<vtkIdType>(this->Double.Boundary.size());
    this->NumberOfPoints = static_cast<vtkIdType>(this->Double.Points.size() / 3);
    if (!doublePrecision)
    {
      this->Double.RoundTo(this->Single);
      this->Double.Clear();
    }
  }

  // f(arrays) on the arrays held, whichever their precision.
  template <class F>
  auto Visit(F&& f) const
  {
    return this->Single.Cells.empty() ? f(this->Double) : f(this->Single);
  }

  // PointGradients: each cell's field gradient at its vertices, in data
  // coordinates (the frame's rows transposed), summed per point, divided by
  // the number of cells there.
  // ModelDifferences: per flagged cell, the largest difference between
  // VTK's interpolation (trilinear in the parametric point u, of the fitted
  // field's values at the vertices, as the walks take it) and the fitted
  // field, over the 5^3 points u in {0, 1/4, 1/2, 3/4, 1}^3; 0 elsewhere.
  void ComputeModelDifferences()
  {
    if (!this->ModelDifferences.empty() || this->NumberOfCells == 0)
    {
      return;
    }
    this->ModelDifferences.assign(this->NumberOfCells, 0.0f);
    this->Visit([&](const auto& arrays) {
      vtkHexahedralThreads::For(0, this->NumberOfCells, [&](vtkIdType begin, vtkIdType end) {
        for (vtkIdType c = begin; c < end; ++c)
        {
          const auto& cell = arrays.Cells[c];
          if (((cell.Topology >> IsoparametricBit) & 1) == 0)
          {
            continue;
          }
          const auto fitted = [&cell](const dvec3& x) {
            dvec3 q(0.0);
            for (int i = 0; i < 3; ++i)
            {
              for (int j = 0; j < 3; ++j)
              {
                q[i] += cell.ToLocal[i][j] * (x[j] - cell.Origin[j]);
              }
            }
            double row[8];
            TrilinearRow(q, row);
            double value = 0.0;
            for (int k = 0; k < 8; ++k)
            {
              value += row[k] * cell.Coefficients[k];
            }
            return value;
          };
          vtkHexahedralIsoparametric::Cell vtk; // VTK's interpolation, as the walks take it
          for (int v = 0; v < 8; ++v)
          {
            const auto* point = arrays.Points.data() + 3 * static_cast<size_t>(cell.PointIds[v]);
            vtk.Points[v] = dvec3(point[0], point[1], point[2]);
            vtk.Values[v] = fitted(vtk.Points[v]);
          }
          double worst = 0.0;
          for (int sample = 0; sample < 125; ++sample)
          {
            const dvec3 u(0.25 * (sample % 5), 0.25 * (sample / 5 % 5), 0.25 * (sample / 25));
            worst = std::max(worst, std::abs(vtk.Value(u) - fitted(vtk.Position(u))));
          }
          // Rounded up, so that a difference is never taken as smaller.
          this->ModelDifferences[c] = std::nextafter(static_cast<float>(worst), 3.0e38f);
        }
      });
      return 0;
    });
  }

  void ComputePointGradients()
  {
    if (!this->PointGradients.empty() || this->NumberOfCells == 0)
    {
      return;
    }
    std::vector<double> sum(3 * static_cast<size_t>(this->NumberOfPoints), 0.0);
    std::vector<int> count(this->NumberOfPoints, 0);
    this->Visit([&](const auto& arrays) {
      for (vtkIdType c = 0; c < this->NumberOfCells; ++c)
      {
        const auto& cell = arrays.Cells[c];
        double k[8];
        std::copy(cell.Coefficients, cell.Coefficients + 8, k);
        for (int v = 0; v < 8; ++v)
        {
          const int id = cell.PointIds[v];
          const auto* p = arrays.Points.data() + 3 * static_cast<size_t>(id);
          dvec3 q(0.0);
          for (int i = 0; i < 3; ++i)
          {
            for (int j = 0; j < 3; ++j)
            {
              q[i] += cell.ToLocal[i][j] * (static_cast<double>(p[j]) - cell.Origin[j]);
            }
          }
          const dvec3 local = vtkHexahedralRayIntegration::TrilinearGradient(k, q);
          for (int j = 0; j < 3; ++j)
          {
            sum[3 * id + j] += cell.ToLocal[0][j] * local.x + cell.ToLocal[1][j] * local.y +
              cell.ToLocal[2][j] * local.z;
          }
          ++count[id];
        }
      }
      return 0;
    });
    this->PointGradients.resize(sum.size());
    for (size_t i = 0; i < sum.size(); ++i)
    {
      const int n = count[i / 3];
      this->PointGradients[i] = static_cast<float>(n > 0 ? sum[i] / n : 0.0);
    }
  }

  // Condition and WorstCondition (over the cells not excluded), once per
  // packing: diagnostics, which the packing itself does not need.
  void ComputeConditionNumbers()
  {
    if (!this->Condition.empty() || this->NumberOfCells == 0)
    {
      return;
    }
    this->Condition.resize(this->NumberOfCells);
    std::vector<unsigned char> excluded(this->NumberOfCells);
    this->Visit([&](const auto& arrays) {
      vtkHexahedralThreads::For(0, this->NumberOfCells, [&](vtkIdType begin, vtkIdType end) {
        for (vtkIdType c = begin; c < end; ++c)
        {
          bool out;
          this->Condition[c] = ConditionOf(arrays.Cells[c], arrays.Points.data(), this->GlobalFrame, out);
          excluded[c] = out;
        }
      });
      return 0;
    });
    this->WorstCondition = 0.0;
    for (vtkIdType c = 0; c < this->NumberOfCells; ++c)
    {
      this->WorstCondition = excluded[c] ? this->WorstCondition : std::max(this->WorstCondition, this->Condition[c]);
    }
  }
};

//------------------------------------------------------------------------------
vtkHexahedralMesh::vtkHexahedralMesh()
  : Internals(new vtkInternals)
{
}

//------------------------------------------------------------------------------
vtkHexahedralMesh::~vtkHexahedralMesh() = default;

//------------------------------------------------------------------------------
bool vtkHexahedralMesh::Update(
  vtkUnstructuredGrid* grid, vtkDataArray* scalars, int component, bool cellData)
{
  vtkInternals& in = *this->Internals;
  const bool unchanged = this->PackCount > 0 && grid == in.Grid && scalars == in.Scalars &&
    component == in.Component && cellData == in.CellData &&
    (!grid || grid->GetMTime() == in.GridTime) &&
    (!scalars || scalars->GetMTime() == in.ScalarsTime) && this->GetMTime() == in.SettingsTime;
  if (unchanged)
  {
    return false;
  }
  this->Pack(grid, scalars, component, cellData);
  in.Keep(this->UseDoublePrecision);
  in.Grid = grid;
  in.Scalars = scalars;
  in.Component = component;
  in.CellData = cellData;
  in.GridTime = grid ? grid->GetMTime() : 0;
  in.ScalarsTime = scalars ? scalars->GetMTime() : 0;
  in.SettingsTime = this->GetMTime();
  ++this->PackCount;
  return true;
}

//------------------------------------------------------------------------------
bool vtkHexahedralMesh::GetCellData() const
{
  return this->Internals->CellData;
}

//------------------------------------------------------------------------------
void vtkHexahedralMesh::ReportProgress(double progress)
{
  this->InvokeEvent(vtkCommand::ProgressEvent, &progress);
}

//------------------------------------------------------------------------------
//------------------------------------------------------------------------------
// What the packing's stages hand on to each other.
struct vtkHexahedralMesh::PackState
{
  vtkUnstructuredGrid* Grid = nullptr;
  vtkDataArray* Scalars = nullptr;
  int Component = 0;
  bool CellData = false;
  vtkIdType NumberOfPoints = 0, NumberOfInputCells = 0;
  Filled<dvec3> Points;   // shifted to the bounds' centre
  Filled<double> Values;  // per point, or per input cell with cell data
  dvec3 ShiftVector = dvec3(0.0);
  Filled<std::array<vtkIdType, 8>> CellPoints; // of the cells that pack, in hexahedron order
  vtkIdType NumberOfCells = 0;
  std::vector<int> PackedPoint; // input point id to packed index, -1 if unused
  double Range[2] = { 0.0, 0.0 };
  std::vector<int> Partner; // per face instance (6 a cell): the one sharing it, -1, or -2
};

//------------------------------------------------------------------------------
// The packing, as a list of stages (each documented where it is defined).
void vtkHexahedralMesh::Pack(
  vtkUnstructuredGrid* grid, vtkDataArray* scalars, int component, bool cellData)
{
  vtkInternals& in = *this->Internals;
  in.Clear();
  this->ScalarRange[0] = this->ScalarRange[1] = 0.0;
  this->NumberOfSkippedCells = this->NumberOfDegenerateCells = this->NumberOfInvertedCells = 0;
  this->NumberOfIsoparametricCells = 0;
  this->NumberOfUnderdeterminedCells = this->NumberOfBoundaryPoints = 0;
  this->NumberOfNonManifoldFaces = this->NumberOfPartiallyMatchedFaces = 0;
  this->NumberOfMergedPoints = 0;
  this->ReportProgress(0.0);

  if (!grid || grid->GetNumberOfCells() == 0 || !grid->GetPoints())
  {
    vtkErrorMacro(<< "No input grid, or it has no cells: nothing to render.");
    this->ReportProgress(1.0);
    return;
  }
  const vtkIdType nPoints = grid->GetNumberOfPoints();
  const vtkIdType nInputCells = grid->GetNumberOfCells();
  if (!scalars)
  {
    vtkErrorMacro(<< "No scalars selected. Select a point or cell array (SelectScalarArray, "
                     "SetScalarMode).");
    this->ReportProgress(1.0);
    return;
  }
  const vtkIdType nValues = cellData ? nInputCells : nPoints;
  if (scalars->GetNumberOfTuples() != nValues)
  {
    vtkErrorMacro(<< "The scalar array '" << (scalars->GetName() ? scalars->GetName() : "")
                  << "' has " << scalars->GetNumberOfTuples() << " tuples for " << nValues
                  << (cellData ? " cells: as cell data it needs one per cell."
                               : " points: as point data it needs one per point."));
    this->ReportProgress(1.0);
    return;
  }

  PackState s;
  s.Grid = grid;
  s.Scalars = scalars;
  s.Component = component;
  s.CellData = cellData;
  s.NumberOfPoints = nPoints;
  s.NumberOfInputCells = nInputCells;
  this->ReadPoints(s);
  if (!this->GatherCells(s))
  {
    return;
  }
  this->NumberPoints(s);
  this->FitCells(s);
  this->MatchFaces(s);
  this->BuildBoundary(s);
}

//------------------------------------------------------------------------------
// Packing: the points and scalars read once, shifted to the bounds' centre.
void vtkHexahedralMesh::ReadPoints(PackState& s)
{
  vtkUnstructuredGrid* grid = s.Grid;
  const bool cellData = s.CellData;
  const vtkIdType nPoints = s.NumberOfPoints;
  vtkDataArray* scalars = s.Scalars;
  const int component = s.Component;
  const vtkIdType nInputCells = s.NumberOfInputCells;
  const vtkIdType nValues = cellData ? nInputCells : nPoints;
  // Positions and scalars of all points (or of all cells, for cell data),
  // once, and the points' bounds (NaN coordinates left out, as
  // vtkPoints::GetBounds does), in one pass; then the positions shifted to
  // the bounds' centre.
  auto& points = s.Points;
  auto& values = s.Values;
  points.resize(nPoints);
  values.resize(nValues);
  vtkPoints* gridPoints = grid->GetPoints();
  double bounds[6] = { std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
    std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
    std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity() };
  std::mutex boundsMutex;
  vtkHexahedralThreads::For(0, nPoints, [&](vtkIdType begin, vtkIdType end) {
    double local[6];
    std::copy(bounds, bounds + 6, local);
    for (vtkIdType i = begin; i < end; ++i)
    {
      double p[3];
      gridPoints->GetPoint(i, p);
      points[i] = dvec3(p[0], p[1], p[2]);
      if (!cellData)
      {
        values[i] = ScalarOf(scalars, i, component);
      }
      for (int k = 0; k < 3; ++k)
      {
        local[2 * k] = p[k] < local[2 * k] ? p[k] : local[2 * k]; // NaN compares false
        local[2 * k + 1] = p[k] > local[2 * k + 1] ? p[k] : local[2 * k + 1];
      }
    }
    std::lock_guard<std::mutex> lock(boundsMutex);
    for (int k = 0; k < 3; ++k)
    {
      bounds[2 * k] = std::min(bounds[2 * k], local[2 * k]);
      bounds[2 * k + 1] = std::max(bounds[2 * k + 1], local[2 * k + 1]);
    }
  });
  if (cellData)
  {
    vtkHexahedralThreads::For(0, nInputCells, [&](vtkIdType begin, vtkIdType end) {
      for (vtkIdType i = begin; i < end; ++i)
      {
        values[i] = ScalarOf(scalars, i, component);
      }
    });
  }
  for (int i = 0; i < 3; ++i)
  {
    this->Shift[i] = std::isfinite(bounds[2 * i] + bounds[2 * i + 1])
      ? 0.5 * (bounds[2 * i] + bounds[2 * i + 1])
      : 0.0;
  }
  const dvec3 shift(this->Shift[0], this->Shift[1], this->Shift[2]);
  s.ShiftVector = shift;
  const double diagonal = std::sqrt((bounds[1] - bounds[0]) * (bounds[1] - bounds[0]) +
    (bounds[3] - bounds[2]) * (bounds[3] - bounds[2]) + (bounds[5] - bounds[4]) * (bounds[5] - bounds[4]));
  this->Length = std::isfinite(diagonal) && diagonal > 0.0 ? diagonal : 1.0;
  vtkHexahedralThreads::For(0, nPoints, [&](vtkIdType begin, vtkIdType end) {
    for (vtkIdType i = begin; i < end; ++i)
    {
      points[i] -= shift;
    }
  });
  this->ReportProgress(0.1);
}

//------------------------------------------------------------------------------
// GatherCells's parts.
namespace
{
// An input cell's verdict: whether it packs or why it is skipped, and its flags.
enum Verdict : unsigned char
{
  Packable = 0,
  OtherType,
  BadIds,
  BadPoints,
  BadScalars,
  VerdictBits = 7,
  CornersOnly = 8, // flags, on a packable cell
  Repeated = 16
};

// A cell's 8 point ids in hexahedron order (VoxelToHex, WedgeToHex, ...),
// how many it lists (0: a type not rendered) and how many are its corners.
vtkIdType HexahedronIds(vtkUnstructuredGrid* grid, vtkCellArray* connectivity, vtkIdType cellId,
  vtkIdList* scratch, std::array<vtkIdType, 8>& ids, vtkIdType& corners)
{
  vtkIdType npts = 0;
  const vtkIdType* pts = nullptr;
  connectivity->GetCellAtId(cellId, npts, pts, scratch);
  const int* toHex = nullptr;
  switch (grid->GetCellType(cellId))
  {
    case VTK_VOXEL:
      toHex = VoxelToHex;
      corners = 8;
      break;
    case VTK_HEXAHEDRON: // VTK lists a higher-order cell's corners first
    case VTK_QUADRATIC_HEXAHEDRON:
    case VTK_TRIQUADRATIC_HEXAHEDRON:
    case VTK_BIQUADRATIC_QUADRATIC_HEXAHEDRON:
      corners = 8;
      break;
    case VTK_WEDGE:
    case VTK_QUADRATIC_WEDGE:
    case VTK_QUADRATIC_LINEAR_WEDGE:
    case VTK_BIQUADRATIC_QUADRATIC_WEDGE:
      toHex = WedgeToHex;
      corners = 6;
      break;
    case VTK_PYRAMID:
    case VTK_QUADRATIC_PYRAMID:
    case VTK_TRIQUADRATIC_PYRAMID:
      toHex = PyramidToHex;
      corners = 5;
      break;
    case VTK_TETRA:
    case VTK_QUADRATIC_TETRA:
      toHex = TetraToHex;
      corners = 4;
      break;
    default:
      return 0;
  }
  if (npts < corners)
  {
    return 0;
  }
  for (int i = 0; i < 8; ++i)
  {
    ids[i] = pts[toHex ? toHex[i] : i];
  }
  return npts;
}

// Each input cell's verdict and point ids in hexahedron order (HexahedronIds),
// in parallel: `points` and `values` as ReadPoints reads them, `verdicts` and
// `inputIds` one per input cell.
void JudgeInputCells(vtkUnstructuredGrid* grid, const Filled<dvec3>& points,
  const Filled<double>& values, bool cellData, Filled<unsigned char>& verdicts,
  Filled<std::array<vtkIdType, 8>>& inputIds)
{
  const vtkIdType nPoints = static_cast<vtkIdType>(points.size());
  const vtkIdType nInputCells = static_cast<vtkIdType>(verdicts.size());
  vtkCellArray* connectivity = grid->GetCells();
  vtkHexahedralThreads::For(0, nInputCells, [&](vtkIdType begin, vtkIdType end) {
    vtkNew<vtkIdList> scratch;
    for (vtkIdType cellId = begin; cellId < end; ++cellId)
    {
      std::array<vtkIdType, 8>& ids = inputIds[cellId];
      vtkIdType corners = 0;
      const vtkIdType listed = HexahedronIds(grid, connectivity, cellId, scratch, ids, corners);
      unsigned char verdict = listed == 0 ? OtherType : Packable;
      for (int i = 0; i < 8 && verdict == Packable; ++i)
      {
        const vtkIdType id = ids[i];
        if (id < 0 || id >= nPoints)
        {
          verdict = BadIds;
        }
      }
      for (int i = 0; i < 8 && verdict == Packable; ++i)
      {
        const dvec3& p = points[ids[i]];
        verdict =
          std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) ? Packable : BadPoints;
      }
      for (int i = 0; i < (cellData ? 1 : 8) && verdict == Packable; ++i)
      {
        verdict = std::isfinite(values[cellData ? cellId : ids[i]]) ? Packable : BadScalars;
      }
      verdict |= verdict == Packable && FitTerms(ids) == 0 ? Repeated : 0;
      verdict |= listed > corners ? CornersOnly : 0;
      verdicts[cellId] = verdict;
    }
  });
}

// The input cells skipped, by verdict, and the packable ones flagged: the
// first of each kind and how many.
struct BadCells
{
  Offenders OtherTypes, OutOfRangeIds, NonFinitePoints, NonFiniteScalars; // skipped
  Offenders RepeatedIds, HigherOrder;                                     // packed

  vtkIdType Skipped() const
  {
    return this->OtherTypes.Count + this->OutOfRangeIds.Count + this->NonFinitePoints.Count +
      this->NonFiniteScalars.Count;
  }

  void Warn(vtkObject* self) const
  {
    this->OtherTypes.Warn(
      self, "are not hexahedra, voxels, wedges, pyramids or tetrahedra and are skipped");
    this->HigherOrder.Warn(self,
      "list more points than their corners (higher order); they are rendered as linear cells "
      "through their corners");
    this->OutOfRangeIds.Warn(self, "have point ids out of range and are skipped");
    this->NonFinitePoints.Warn(self, "have non-finite point coordinates and are skipped");
    this->NonFiniteScalars.Warn(self, "have NaN or infinite scalars and are skipped");
    this->RepeatedIds.Warn(self,
      "have repeated point ids that do not make a wedge, a pyramid or a tetrahedron; they are "
      "fitted by least squares and their faces with fewer than 3 points bound nothing");
  }
};

// The counts and the first offenders in input order, from the input cells'
// verdicts; the packable cells' input ids into `packable`.
BadCells CountBadCells(const Filled<unsigned char>& verdicts, std::vector<vtkIdType>& packable)
{
  BadCells bad;
  Offenders* offenders[] = { nullptr, &bad.OtherTypes, &bad.OutOfRangeIds, &bad.NonFinitePoints,
    &bad.NonFiniteScalars };
  packable.reserve(std::count_if(verdicts.begin(), verdicts.end(),
    [](unsigned char verdict) { return (verdict & VerdictBits) == Packable; }));
  const vtkIdType nInputCells = static_cast<vtkIdType>(verdicts.size());
  for (vtkIdType cellId = 0; cellId < nInputCells; ++cellId)
  {
    const unsigned char verdict = verdicts[cellId];
    if ((verdict & VerdictBits) != Packable)
    {
      offenders[verdict & VerdictBits]->Add(cellId);
    }
    if (verdict & CornersOnly)
    {
      bad.HigherOrder.Add(cellId);
    }
    if ((verdict & VerdictBits) == Packable)
    {
      if (verdict & Repeated)
      {
        bad.RepeatedIds.Add(cellId);
      }
      packable.push_back(cellId);
    }
  }
  return bad;
}

// The point ids of the packable cells (`packable`: their input ids) into
// `cellPoints`, from those of every input cell (`inputIds`, then freed): all
// of them, as they are, when every cell packs.
void TakePackableCellPoints(Filled<std::array<vtkIdType, 8>>& inputIds,
  const std::vector<vtkIdType>& packable, Filled<std::array<vtkIdType, 8>>& cellPoints)
{
  if (packable.size() == inputIds.size())
  {
    cellPoints.swap(inputIds); // every cell packs
  }
  else
  {
    cellPoints.resize(packable.size());
    const vtkIdType nCells = static_cast<vtkIdType>(cellPoints.size());
    vtkHexahedralThreads::For(0, nCells, [&](vtkIdType begin, vtkIdType end) {
      for (vtkIdType c = begin; c < end; ++c)
      {
        cellPoints[c] = inputIds[packable[c]];
      }
    });
  }
  inputIds = Filled<std::array<vtkIdType, 8>>();
}
}

//------------------------------------------------------------------------------
// Packing: the cells that pack, in hexahedron order, and the bad ones counted;
// false if none packs.
bool vtkHexahedralMesh::GatherCells(PackState& s)
{
  vtkInternals& in = *this->Internals;
  // Gather the cells we can pack, with their point ids in hexahedron order:
  // each input cell's verdict and ids in parallel, then the counts and the
  // first offenders in input order, then the packable cells' ids (kept as
  // they are when every cell packs).
  Filled<unsigned char> verdicts(s.NumberOfInputCells);
  Filled<std::array<vtkIdType, 8>> inputIds(s.NumberOfInputCells);
  JudgeInputCells(s.Grid, s.Points, s.Values, s.CellData, verdicts, inputIds);
  const BadCells bad = CountBadCells(verdicts, in.InputCellIds);
  TakePackableCellPoints(inputIds, in.InputCellIds, s.CellPoints);
  this->NumberOfSkippedCells = bad.Skipped();
  bad.Warn(this);
  const vtkIdType nCells = s.NumberOfCells = static_cast<vtkIdType>(s.CellPoints.size());
  if (nCells == 0)
  {
    vtkErrorMacro(<< "The grid has no cells that can be rendered ("
                  << s.Grid->GetNumberOfCells() << " cells, " << this->NumberOfSkippedCells
                  << " skipped).");
    in.Clear();
    this->ReportProgress(1.0);
    return false;
  }
  if (6 * nCells >= std::numeric_limits<int>::max() / 2)
  {
    vtkErrorMacro(<< "The grid has " << nCells << " hexahedra; at most "
                  << std::numeric_limits<int>::max() / 12 << " can be packed.");
    in.Clear();
    this->ReportProgress(1.0);
    return false;
  }
  this->ReportProgress(0.2);
  return true;
}

//------------------------------------------------------------------------------
// Packing: the points the cells use, numbered, and the scalars' range.
void vtkHexahedralMesh::NumberPoints(PackState& s)
{
  vtkInternals& in = *this->Internals;
  const bool cellData = s.CellData;
  const vtkIdType nPoints = s.NumberOfPoints;
  const vtkIdType nCells = s.NumberOfCells;
  const auto& points = s.Points;
  const auto& values = s.Values;
  const auto& cellPoints = s.CellPoints;
  // The points the cells use (marked in parallel), numbered in the order of
  // their input ids, so that an edge's canonical direction (from its lower
  // id) is the order of its packed indices too; their scalars' range in the
  // same pass.
  std::vector<std::atomic<unsigned char>> used(nPoints); // zeroed
  vtkHexahedralThreads::For(0, nCells, [&](vtkIdType begin, vtkIdType end) {
    for (vtkIdType c = begin; c < end; ++c)
    {
      for (vtkIdType id : cellPoints[c])
      {
        used[id].store(1, std::memory_order_relaxed);
      }
    }
  });
  auto& packedPoint = s.PackedPoint;
  packedPoint.assign(nPoints, -1);
  in.Double.Points.clear();
  in.Double.Points.reserve(3 * static_cast<size_t>(std::count_if(used.begin(), used.end(),
    [](const std::atomic<unsigned char>& u) { return u.load(std::memory_order_relaxed) != 0; })));
  double* range = s.Range;
  range[0] = std::numeric_limits<double>::max();
  range[1] = std::numeric_limits<double>::lowest();
  for (vtkIdType id = 0; id < nPoints; ++id)
  {
    if (used[id].load(std::memory_order_relaxed))
    {
      packedPoint[id] = static_cast<int>(in.Double.Points.size() / 3);
      in.Double.Points.insert(in.Double.Points.end(), { points[id].x, points[id].y, points[id].z });
      if (!cellData)
      {
        range[0] = std::min(range[0], values[id]);
        range[1] = std::max(range[1], values[id]);
      }
    }
  }
  for (vtkIdType c = 0; cellData && c < nCells; ++c)
  {
    range[0] = std::min(range[0], values[in.InputCellIds[c]]);
    range[1] = std::max(range[1], values[in.InputCellIds[c]]);
  }
}

//------------------------------------------------------------------------------
// FitCells's parts.
namespace
{
// What a cell's fit depends on besides its own points and values.
struct FitOptions
{
  bool GlobalFrame;     // fit in global x, y, z (GLOBAL_FRAME)
  bool SinglePrecision; // the frame of the points rounded to float
  bool CellData;        // one value, the cell's own
  dvec3 Shift;          // the packing's (the global frame's origin is -Shift)
};

// Sets a cell's packed point ids from its input ids `ids`, and the bits of
// the splits of its faces (clear before), which follow from those ids.
template <typename Real>
void SetCellPoints(vtkHexahedralMesh::CellOf<Real>& cell, const std::array<vtkIdType, 8>& ids,
  const std::vector<int>& packedPoint)
{
  for (int lf = 0; lf < 6; ++lf)
  {
    cell.Topology |= FaceTriangles(ids, HexFaces[lf]) == DiagonalSplit[1] ? 1 << lf : 0;
  }
  for (int i = 0; i < 8; ++i)
  {
    cell.PointIds[i] = packedPoint[ids[i]];
  }
}

// A cell's frame from its vertices p, in the frame and precision of
// `options`; returns its flag: 1 flat, 2 inverted, else 0.
unsigned char CellFrame(const dvec3 p[8], const FitOptions& options, dvec3& origin, dmat3& toLocal)
{
  // Flat or inverted by the double frame; the frame of the stored points
  // in their precision (what the GPU computes again), fitted to in double.
  double det = 0.0, singleDet = 0.0;
  const bool flat = !FrameOf<double>(p, origin, toLocal, det);
  if (options.GlobalFrame)
  {
    origin = -options.Shift;
    toLocal = dmat3(1.0);
  }
  else if (options.SinglePrecision)
  {
    FrameOf<float>(p, origin, toLocal, singleDet);
  }
  return flat ? 1 : (det < 0.0 ? 2 : 0);
}

// The coefficients c of the field through a cell's values f, from its
// vertices in its frame q, their trilinear rows m, the terms its point ids
// determine (`cellTerms`, FitTerms) and whether it is flat (CellFrame);
// false where its vertices do not determine a trilinear field.
bool FitCoefficients(const dvec3 q[8], const double m[8][8], const double f[8],
  unsigned cellTerms, bool flat, const FitOptions& options, double c[8])
{
  const bool globalFrame = options.GlobalFrame;
  // A wedge, a pyramid or a tetrahedron fits only the terms its corners
  // determine; its other coefficients stay 0.
  const unsigned terms = globalFrame ? 0xFF : cellTerms;
  // A hexahedron's system is its rows m, one a corner; another cell's is
  // FitSystem's.
  double fit[8][8], rhs[8];
  int corner[8] = { 0, 1, 2, 3, 4, 5, 6, 7 };
  if (terms != 0 && terms != 0xFF)
  {
    FitSystem(q, terms, fit, corner);
  }
  const double(*system)[8] = terms == 0xFF ? m : fit;
  for (int i = 0; i < 8; ++i)
  {
    rhs[i] = corner[i] >= 0 ? f[corner[i]] : 0.0;
  }
  bool determined = true;
  std::fill(c, c + 8, 0.0);
  if (options.CellData)
  {
    c[0] = f[0]; // the cell's own value, in every frame
  }
  else if (flat && !globalFrame)
  {
    // No volume, no interior: the ray only passes through. Keep the mean.
    c[0] = std::accumulate(f, f + 8, 0.0) / 8.0;
  }
  else if (terms != 0 && !globalFrame && SolveMatrix8(system, MatrixNorm1(system), rhs, c))
  {
    for (int k = 0; k < 8; ++k)
    {
      c[k] = (terms >> k) & 1 ? c[k] : 0.0;
    }
  }
  else
  {
    // Coincident vertices (or the global frame's often singular
    // system): the minimum-norm least-squares fit, as the original
    // method did.
    double inverse[8][8];
    if (!PseudoInvertMatrix8(m, inverse) && !globalFrame)
    {
      determined = false;
    }
    for (int i = 0; i < 8; ++i)
    {
      for (int j = 0; j < 8; ++j)
      {
        c[i] += inverse[i][j] * f[j];
      }
    }
  }
  return determined;
}

// Fits one cell of vertices p, values f and point ids `ids`: its frame,
// topology bits, packed point ids and coefficients, and the bounds on its
// field in `range`. Returns its flag: 1 zero volume, 2 negative Jacobian,
// 3 vertices that do not determine a trilinear field, else 0.
unsigned char FitCell(const dvec3 p[8], const double f[8], const std::array<vtkIdType, 8>& ids,
  const std::vector<int>& packedPoint, const FitOptions& options, vtkHexahedralMesh::Cell& cell,
  float range[2])
{
  std::fill(cell.Neighbors, cell.Neighbors + 6, -1); // MatchFaces sets them
  dvec3 origin(0.0);
  dmat3 toLocal(1.0);
  unsigned char flag = CellFrame(p, options, origin, toLocal);
  const bool flat = flag == 1;
  cell.Topology = flag == 2 ? 1 << vtkHexahedralMesh::InvertedBit : 0;
  const unsigned terms = FitTerms(ids);
  cell.Topology |= !options.CellData && !flat && NeedsIsoparametric(p, terms)
    ? 1 << vtkHexahedralMesh::IsoparametricBit
    : 0;
  SetCellPoints(cell, ids, packedPoint);
  for (int i = 0; i < 3; ++i)
  {
    cell.Origin[i] = origin[i];
    for (int j = 0; j < 3; ++j)
    {
      cell.ToLocal[i][j] = toLocal[j][i]; // GLM is column-major
    }
  }

  double m[8][8];
  dvec3 q[8]; // the vertices in the frame
  for (int i = 0; i < 8; ++i)
  {
    q[i] = toLocal * (p[i] - origin);
    TrilinearRow(q[i], m[i]);
  }
  if (!FitCoefficients(q, m, f, terms, flat, options, cell.Coefficients))
  {
    flag = 3;
  }
  BoundCellField(cell.Coefficients, q, range);
  return flag;
}
}

//------------------------------------------------------------------------------
// Packing: each cell's frame, topology bits and fitted coefficients.
void vtkHexahedralMesh::FitCells(PackState& s)
{
  vtkInternals& in = *this->Internals;
  const vtkIdType nCells = s.NumberOfCells;
  // Per cell: frame and coefficients, computed in double and stored in the
  // precision asked for.
  if (this->UseDoublePrecision)
  {
    in.Double.Cells.resize(nCells);
  }
  else
  {
    in.Single.Cells.resize(nCells);
  }
  in.CellRanges.resize(2 * static_cast<size_t>(nCells));
  // 1: zero volume, 2: negative Jacobian, 3: vertices that do not determine a trilinear field
  std::vector<unsigned char> cellFlags(nCells, 0);
  const bool globalFrame = this->CoefficientFrame == GLOBAL_FRAME;
  in.GlobalFrame = globalFrame;
  const bool singlePrecision = !this->UseDoublePrecision;
  const FitOptions options = { globalFrame, singlePrecision, s.CellData, s.ShiftVector };
  vtkHexahedralThreads::For(0, nCells, [&](vtkIdType begin, vtkIdType end) {
    for (vtkIdType c = begin; c < end; ++c)
    {
      const std::array<vtkIdType, 8>& ids = s.CellPoints[c];
      dvec3 p[8];
      double f[8];
      for (int i = 0; i < 8; ++i)
      {
        p[i] = s.Points[ids[i]];
        f[i] = s.Values[s.CellData ? in.InputCellIds[c] : ids[i]];
      }
      Cell cell;
      cellFlags[c] = FitCell(p, f, ids, s.PackedPoint, options, cell, &in.CellRanges[2 * c]);
      if (singlePrecision)
      {
        RoundCell(cell, in.Single.Cells[c]);
      }
      else
      {
        in.Double.Cells[c] = cell;
      }
    }
  });
  this->ScalarRange[0] = s.Range[0];
  this->ScalarRange[1] = s.Range[1];
  this->CountFlaggedCells(cellFlags.data(), nCells);
  this->ReportProgress(0.5);
}

//------------------------------------------------------------------------------
// FitCells: the flat, inverted and underdetermined cells (by `cellFlags`, one
// per packed cell) and the isoparametric ones counted, the first three reported.
void vtkHexahedralMesh::CountFlaggedCells(const unsigned char* cellFlags, vtkIdType nCells)
{
  vtkInternals& in = *this->Internals;
  Offenders flat, inverted, underdetermined;
  for (vtkIdType c = 0; c < nCells; ++c)
  {
    if (cellFlags[c] == 1)
    {
      flat.Add(in.InputCellIds[c]);
    }
    else if (cellFlags[c] == 2)
    {
      inverted.Add(in.InputCellIds[c]);
    }
    else if (cellFlags[c] == 3)
    {
      underdetermined.Add(in.InputCellIds[c]);
    }
  }
  this->NumberOfDegenerateCells = flat.Count;
  this->NumberOfInvertedCells = inverted.Count;
  this->NumberOfUnderdeterminedCells = underdetermined.Count;
  this->NumberOfIsoparametricCells = 0;
  this->VisitArrays([&](const auto& arrays) {
    for (vtkIdType c = 0; c < nCells; ++c)
    {
      this->NumberOfIsoparametricCells += (arrays.Cells[c].Topology >> IsoparametricBit) & 1;
    }
    return 0;
  });
  flat.Warn(this,
    "have (nearly) zero volume; rays pass through them with the mean of their vertex scalars");
  underdetermined.Warn(this,
    "have coincident vertices, which do not determine a trilinear field; they are fitted by "
    "least squares");
  inverted.Warn(this,
    "have a negative Jacobian (inverted vertex order); they are rendered as their geometry is");
}

//------------------------------------------------------------------------------
// MatchFaces's and BuildBoundary's parts.
namespace
{
// Each face instance's lowest point (its key's first), in parallel; returns
// how many instances have fewer than 3 points (no faces: a wedge's, a
// pyramid's or a tetrahedron's collapsed ones).
vtkIdType LowestPointsOfFaces(const FaceKeys& keys, Filled<int>& lowest)
{
  std::atomic<vtkIdType> collapsed(0);
  const vtkIdType nCells = static_cast<vtkIdType>(keys.CellPoints.size());
  vtkHexahedralThreads::For(0, nCells, [&](vtkIdType begin, vtkIdType end) {
    vtkIdType n = 0;
    for (vtkIdType c = begin; c < end; ++c)
    {
      for (int lf = 0; lf < 6; ++lf)
      {
        const FaceKey key = FaceKeyOf(keys.CellPoints[c], HexFaces[lf], keys.PackedPoint);
        lowest[6 * c + lf] = key[0];
        n += IsCollapsed(key) ? 1 : 0;
      }
    }
    collapsed += n;
  });
  return collapsed;
}

// The face instances bucketed by their lowest point (a counting sort):
// bucket p of the result runs from bucketStart[p] to bucketStart[p + 1]
// (one more than the packed points), its instances in increasing order. In
// parallel over contiguous chunks of the instances: each chunk counts its
// instances in each bucket, and they follow the earlier chunks' there, so
// the result is the serial sort's whatever the number of chunks.
Filled<int> BucketByLowestPoint(const Filled<int>& lowest, std::vector<int>& bucketStart)
{
  const vtkIdType nInstances = static_cast<vtkIdType>(lowest.size());
  const vtkIdType nPacked = static_cast<vtkIdType>(bucketStart.size()) - 1;
  const vtkIdType nChunks = std::min<vtkIdType>(std::max(1u, std::thread::hardware_concurrency()), 4);
  const vtkIdType chunkSize = (nInstances + nChunks - 1) / nChunks;
  // next[k * nPacked + p]: chunk k's count in bucket p, then its next slot
  // there (at most 4 chunks: about 2/3 of the instances' count).
  std::vector<int> next(nChunks * nPacked, 0);
  const auto forEachChunk = [&](auto&& perInstance) {
    vtkHexahedralThreads::For(0, nChunks, 1, [&](vtkIdType begin, vtkIdType end) {
      for (vtkIdType k = begin; k < end; ++k)
      {
        int* slots = next.data() + k * nPacked;
        for (vtkIdType i = k * chunkSize; i < std::min(nInstances, (k + 1) * chunkSize); ++i)
        {
          perInstance(slots[lowest[i]], static_cast<int>(i));
        }
      }
    });
  };
  forEachChunk([](int& count, int) { ++count; });
  int start = 0;
  for (vtkIdType p = 0; p < nPacked; ++p)
  {
    bucketStart[p] = start;
    for (vtkIdType k = 0; k < nChunks; ++k)
    {
      const int count = next[k * nPacked + p];
      next[k * nPacked + p] = start;
      start += count;
    }
  }
  bucketStart[nPacked] = start;
  Filled<int> bucketed(nInstances);
  forEachChunk([&bucketed](int& slot, int i) { bucketed[slot++] = i; });
  return bucketed;
}

// The face instances that share a face paired (PairFaceInstances) inside
// each bucket (BucketByLowestPoint), sorted there by key, in parallel.
void PairFacesInBuckets(const FaceKeys& keys, const std::vector<int>& bucketStart,
  Filled<int>& bucketed, std::vector<int>& partner)
{
  const vtkIdType nPacked = static_cast<vtkIdType>(bucketStart.size()) - 1;
  vtkHexahedralThreads::For(0, nPacked, [&](vtkIdType begin, vtkIdType end) {
    std::vector<std::pair<FaceKey, int>> bucket; // its keys and instances
    for (vtkIdType p = begin; p < end; ++p)
    {
      int* first = bucketed.data() + bucketStart[p];
      const int count = bucketStart[p + 1] - bucketStart[p];
      bucket.clear();
      for (int k = 0; k < count; ++k)
      {
        bucket.emplace_back(keys(first[k]), first[k]);
      }
      std::sort(bucket.begin(), bucket.end(),
        [](const std::pair<FaceKey, int>& a, const std::pair<FaceKey, int>& b) {
          return a.first < b.first;
        });
      for (int k = 0; k < count; ++k)
      {
        first[k] = bucket[k].second;
      }
      PairFaceInstances(
        first, count, [&](int k) -> const FaceKey& { return bucket[k].first; }, partner);
    }
  });
}

// The cells that use a merged point use the one it is taken as (`canonical`,
// MatchFacesAtCoincidentPoints), so that both cells of a face between blocks
// split and cross it alike: their ids in `cellPoints`, and in `cells` their
// packed point ids and split bits, where they changed.
template <class Cells>
void UseMergedPoints(Cells& cells, Filled<std::array<vtkIdType, 8>>& cellPoints,
  const std::vector<int>& packedPoint, const std::vector<int>& canonical, vtkIdType nPacked)
{
  const vtkIdType nPoints = static_cast<vtkIdType>(packedPoint.size());
  const vtkIdType nCells = static_cast<vtkIdType>(cellPoints.size());
  std::vector<vtkIdType> inputOf(nPacked);
  for (vtkIdType id = 0; id < nPoints; ++id)
  {
    if (packedPoint[id] >= 0)
    {
      inputOf[packedPoint[id]] = id;
    }
  }
  vtkHexahedralThreads::For(0, nCells, [&](vtkIdType begin, vtkIdType end) {
    for (vtkIdType c = begin; c < end; ++c)
    {
      std::array<vtkIdType, 8>& ids = cellPoints[c];
      bool changed = false;
      for (vtkIdType& id : ids)
      {
        const int taken = canonical[packedPoint[id]];
        changed |= taken != packedPoint[id];
        id = inputOf[taken];
      }
      if (changed)
      {
        auto& cell = cells[c];
        cell.Topology &=
          (1 << vtkHexahedralMesh::InvertedBit) | (1 << vtkHexahedralMesh::IsoparametricBit);
        SetCellPoints(cell, ids, packedPoint);
      }
    }
  });
}

// What the matching found, counted in parallel: the number of faces (the
// face instances, less the `nCollapsed` with fewer than 3 points, a face
// shared by two cells counted once), and the face instances shared by more
// than two cells.
struct FaceCounts
{
  vtkIdType Faces;
  vtkIdType NonManifold;
};
FaceCounts CountFaces(vtkIdType nCollapsed, const std::vector<int>& partner)
{
  std::atomic<vtkIdType> paired(0), nonManifold(0);
  const vtkIdType nInstances = static_cast<vtkIdType>(partner.size());
  vtkHexahedralThreads::For(0, nInstances, [&](vtkIdType begin, vtkIdType end) {
    vtkIdType p = 0, m = 0;
    for (vtkIdType i = begin; i < end; ++i)
    {
      p += partner[i] >= 0 ? 1 : 0;
      m += partner[i] == -2 ? 1 : 0;
    }
    paired += p;
    nonManifold += m;
  });
  return { nInstances - nCollapsed - paired / 2, nonManifold };
}

// The unpartnered face instances (`partner` < 0), in order.
std::vector<int> UnpartneredFaces(const std::vector<int>& partner)
{
  std::vector<int> faces;
  const vtkIdType nInstances = static_cast<vtkIdType>(partner.size());
  for (vtkIdType fi = 0; fi < nInstances; ++fi)
  {
    if (partner[fi] < 0)
    {
      faces.push_back(static_cast<int>(fi));
    }
  }
  return faces;
}

// The 4 triples of the points of a boundary face (its key, `quad`, less one
// point), each naming face instance `fi` if the face can match another by
// them (`matchable`), else -1.
void PointTriplesOf(const FaceKey& quad, int fi, bool matchable, PartialKey triples[4])
{
  for (int skip = 0; skip < 4; ++skip)
  {
    PartialKey& triple = triples[skip];
    for (int k = 0, n = 0; k < 4; ++k)
    {
      if (k != skip)
      {
        triple.Points[n++] = quad[k];
      }
    }
    // A triangle has one triple: its points (the key without its repeat).
    triple.Face = matchable && (!IsTriangle(quad) || skip == 3) ? fi : -1;
  }
}

// The 2 triangles of face `corners` of the cell `cell` with point ids `ids`,
// and whether each has an area.
void TrianglesOf(const Filled<dvec3>& points, const std::array<vtkIdType, 8>& ids,
  const int corners[4], const std::vector<int>& packedPoint, int cell,
  vtkHexahedralMesh::BoundaryTriangle triangles[2], unsigned char hasArea[2])
{
  const int(*tri)[3] = FaceTriangles(ids, corners);
  for (int t = 0; t < 2; ++t)
  {
    const dvec3& a = points[ids[corners[tri[t][0]]]];
    const dvec3 normal =
      glm::cross(points[ids[corners[tri[t][1]]]] - a, points[ids[corners[tri[t][2]]]] - a);
    hasArea[t] = normal.x != 0.0 || normal.y != 0.0 || normal.z != 0.0;
    vtkHexahedralMesh::BoundaryTriangle& triangle = triangles[t];
    for (int k = 0; k < 3; ++k)
    {
      triangle.PointIds[k] = packedPoint[ids[corners[tri[t][k]]]];
      const dvec3& p = points[ids[corners[tri[t][k]]]];
      triangle.Points[k][0] = p.x;
      triangle.Points[k][1] = p.y;
      triangle.Points[k][2] = p.z;
    }
    triangle.Cell = cell;
  }
}

// The triangles with an area appended to `boundary`, their points marked in
// `onBoundary`.
void KeepTrianglesWithArea(const std::vector<vtkHexahedralMesh::BoundaryTriangle>& triangles,
  const std::vector<unsigned char>& hasArea,
  std::vector<vtkHexahedralMesh::BoundaryTriangle>& boundary,
  std::vector<unsigned char>& onBoundary)
{
  for (size_t t = 0; t < triangles.size(); ++t)
  {
    if (hasArea[t]) // a triangle with no area bounds nothing
    {
      boundary.push_back(triangles[t]);
      for (int id : triangles[t].PointIds)
      {
        onBoundary[id] = 1;
      }
    }
  }
}

// The number of boundary faces that share three of their points with another
// face: the triples (PointTriplesOf) that name a face, sorted, and the faces
// of each run of equal triples marked (one mark per face instance).
vtkIdType CountPartiallyMatchedFaces(std::vector<PartialKey>& triples, vtkIdType nInstances)
{
  triples.erase(
    std::remove_if(triples.begin(), triples.end(), [](const PartialKey& k) { return k.Face < 0; }),
    triples.end());
  std::sort(triples.begin(), triples.end());
  std::vector<unsigned char> partial(nInstances, 0); // per face instance
  for (size_t run = 0; run < triples.size();)
  {
    size_t runEnd = run + 1;
    while (runEnd < triples.size() && triples[runEnd].Points == triples[run].Points)
    {
      ++runEnd;
    }
    for (size_t i = run; runEnd - run > 1 && i < runEnd; ++i)
    {
      partial[triples[i].Face] = 1; // a face's own 4 triples differ: these are 2 or more faces
    }
    run = runEnd;
  }
  return std::count(partial.begin(), partial.end(), 1);
}
}

//------------------------------------------------------------------------------
// Packing: the faces matched between cells (at coincident points too), the
// neighbours set.
void vtkHexahedralMesh::MatchFaces(PackState& s)
{
  vtkInternals& in = *this->Internals;
  const vtkIdType nCells = s.NumberOfCells;
  const bool singlePrecision = !this->UseDoublePrecision;
  // Faces: bucket the 6n face instances by their lowest point (a counting
  // sort, O(n)), then match equal sorted keys inside each small bucket, the
  // keys made there (FaceKeys). The keys hold packed point indices, which
  // keep the input ids' order in half the memory (6n < 2^31: checked above).
  const vtkIdType nInstances = 6 * nCells;
  const vtkIdType nPacked = static_cast<vtkIdType>(in.Double.Points.size() / 3);
  const FaceKeys keys{ s.CellPoints, s.PackedPoint };
  std::vector<int> bucketStart(nPacked + 1);
  Filled<int> bucketed;
  vtkIdType nCollapsed;
  {
    Filled<int> lowest(nInstances);
    nCollapsed = LowestPointsOfFaces(keys, lowest);
    bucketed = BucketByLowestPoint(lowest, bucketStart);
  }
  // partner[i]: the instance sharing face i, -1 if none; -2 if more than two share it.
  auto& partner = s.Partner;
  partner.assign(nInstances, -1);
  PairFacesInBuckets(keys, bucketStart, bucketed, partner);
  bucketed = Filled<int>();
  std::vector<int> canonical;
  this->NumberOfMergedPoints =
    MatchFacesAtCoincidentPoints(in.Double.Points, keys, partner, canonical);
  const FaceCounts counts = CountFaces(nCollapsed, partner); // of the faces as the input has them
  if (this->NumberOfMergedPoints)
  {
    if (singlePrecision)
    {
      UseMergedPoints(in.Single.Cells, s.CellPoints, s.PackedPoint, canonical, nPacked);
    }
    else
    {
      UseMergedPoints(in.Double.Cells, s.CellPoints, s.PackedPoint, canonical, nPacked);
    }
    vtkWarningMacro(<< this->NumberOfMergedPoints << " points of boundary faces sit at the "
                    << "position of another (blocks appended without merging their points); "
                    << "the faces between them are matched as if they were merged.");
  }

  // Each face instance's neighbour; a face shared by two cells counts once.
  vtkHexahedralThreads::For(0, nCells, [&](vtkIdType begin, vtkIdType end) {
    for (vtkIdType c = begin; c < end; ++c)
    {
      for (int lf = 0; lf < 6; ++lf)
      {
        const int other = partner[6 * c + lf];
        (singlePrecision ? in.Single.Cells[c].Neighbors : in.Double.Cells[c].Neighbors)[lf] =
          other >= 0 ? other / 6 : -1;
      }
    }
  });
  this->NumberOfNonManifoldFaces = counts.NonManifold;
  in.NumberOfFaces = counts.Faces;
  if (this->NumberOfNonManifoldFaces)
  {
    vtkWarningMacro(<< this->NumberOfNonManifoldFaces << " faces are shared by more than two "
                    << "cells and are treated as boundary.");
  }
  this->ReportProgress(0.8);
}

//------------------------------------------------------------------------------
// Packing: the boundary triangles rays enter by, and the faces that share
// three points with another.
void vtkHexahedralMesh::BuildBoundary(PackState& s)
{
  vtkInternals& in = *this->Internals;
  const auto& partner = s.Partner;
  const vtkIdType nInstances = 6 * s.NumberOfCells;
  const vtkIdType nPacked = static_cast<vtkIdType>(in.Double.Points.size() / 3);
  // Boundary triangles, and boundary faces that share three points with
  // another: the unpartnered face instances in order, their triangles in
  // parallel, then the triples of their points sorted to find the faces
  // that share one.
  const std::vector<int> boundaryFaces = UnpartneredFaces(partner);
  const vtkIdType nBoundaryFaces = static_cast<vtkIdType>(boundaryFaces.size());
  std::vector<BoundaryTriangle> triangles(2 * nBoundaryFaces);
  std::vector<unsigned char> hasArea(2 * nBoundaryFaces, 0);
  std::vector<PartialKey> triples(4 * nBoundaryFaces);
  vtkHexahedralThreads::For(0, nBoundaryFaces, [&](vtkIdType begin, vtkIdType end) {
    for (vtkIdType b = begin; b < end; ++b)
    {
      const int fi = boundaryFaces[b];
      const int cell = fi / 6;
      const std::array<vtkIdType, 8>& ids = s.CellPoints[cell];
      const int* corners = HexFaces[fi % 6];
      const FaceKey quad = FaceKeyOf(ids, corners, s.PackedPoint);
      const bool matchable = !IsCollapsed(quad) && partner[fi] != -2;
      PointTriplesOf(quad, fi, matchable, &triples[4 * b]);
      TrianglesOf(s.Points, ids, corners, s.PackedPoint, cell, &triangles[2 * b], &hasArea[2 * b]);
    }
  });
  std::vector<unsigned char> onBoundary(nPacked, 0);
  KeepTrianglesWithArea(triangles, hasArea, in.Double.Boundary, onBoundary);
  triangles = std::vector<BoundaryTriangle>(); // freed before the triples are sorted
  this->NumberOfPartiallyMatchedFaces = CountPartiallyMatchedFaces(triples, nInstances);
  this->NumberOfBoundaryPoints = std::count(onBoundary.begin(), onBoundary.end(), 1);
  if (this->NumberOfPartiallyMatchedFaces)
  {
    vtkWarningMacro(<< this->NumberOfPartiallyMatchedFaces << " boundary faces share three "
                    << "of their four points with another face (non-conforming mesh); they "
                    << "are treated as boundary.");
  }
  this->ReportProgress(1.0);
}


//------------------------------------------------------------------------------
bool vtkHexahedralMesh::ComputeCellFrame(
  const float vertices[8][3], float origin[3], float toLocal[3][3])
{
  return CellFrameOf(vertices, origin, toLocal);
}

//------------------------------------------------------------------------------
bool vtkHexahedralMesh::ComputeCellFrame(
  const double vertices[8][3], double origin[3], double toLocal[3][3])
{
  return CellFrameOf(vertices, origin, toLocal);
}

//------------------------------------------------------------------------------
const int* vtkHexahedralMesh::GetFaceVertices(int f)
{
  return HexFaces[f];
}

//------------------------------------------------------------------------------
const int* vtkHexahedralMesh::GetFaceTriangle(int split, int t)
{
  return DiagonalSplit[split][t];
}

//------------------------------------------------------------------------------
vtkIdType vtkHexahedralMesh::GetNumberOfPoints() const
{
  return this->Internals->NumberOfPoints;
}

//------------------------------------------------------------------------------
const float* vtkHexahedralMesh::GetCellScalarRanges() const
{
  return this->Internals->CellRanges.data();
}

//------------------------------------------------------------------------------
vtkIdType vtkHexahedralMesh::GetNumberOfCells() const
{
  return this->Internals->NumberOfCells;
}

//------------------------------------------------------------------------------
vtkIdType vtkHexahedralMesh::GetNumberOfFaces() const
{
  return this->Internals->NumberOfFaces;
}

//------------------------------------------------------------------------------
vtkIdType vtkHexahedralMesh::GetNumberOfBoundaryTriangles() const
{
  return this->Internals->NumberOfBoundaryTriangles;
}
//------------------------------------------------------------------------------
size_t vtkHexahedralMesh::GetArrayBytes() const
{
  const vtkInternals& in = *this->Internals;
  return in.Double.Bytes() + in.Single.Bytes() + in.InputCellIds.size() * sizeof(vtkIdType) +
    in.Condition.size() * sizeof(double) + in.PointGradients.size() * sizeof(float) +
    in.CellRanges.size() * sizeof(float);
}

//------------------------------------------------------------------------------
vtkIdType vtkHexahedralMesh::GetInputCellId(vtkIdType cell) const
{
  return (cell >= 0 && cell < this->GetNumberOfCells()) ? this->Internals->InputCellIds[cell] : -1;
}

//------------------------------------------------------------------------------
void vtkHexahedralMesh::GetCellCoefficients(vtkIdType cell, double coefficients[8]) const
{
  const bool valid = cell >= 0 && cell < this->GetNumberOfCells();
  this->Internals->Visit([&](const auto& arrays) {
    for (int i = 0; i < 8; ++i)
    {
      coefficients[i] = valid ? arrays.Cells[cell].Coefficients[i] : 0.0;
    }
    return 0;
  });
}

//------------------------------------------------------------------------------
vtkIdType vtkHexahedralMesh::GetCellNeighbor(vtkIdType cell, int face) const
{
  if (cell < 0 || cell >= this->GetNumberOfCells() || face < 0 || face > 5)
  {
    return -1;
  }
  return this->Internals->Visit(
    [&](const auto& arrays) -> vtkIdType { return arrays.Cells[cell].Neighbors[face]; });
}

//------------------------------------------------------------------------------
double vtkHexahedralMesh::GetCellConditionNumber(vtkIdType cell) const
{
  if (cell < 0 || cell >= this->GetNumberOfCells())
  {
    return 0.0;
  }
  this->Internals->ComputeConditionNumbers();
  return this->Internals->Condition[cell];
}

//------------------------------------------------------------------------------
const float* vtkHexahedralMesh::GetPointGradients() const
{
  this->Internals->ComputePointGradients();
  return this->Internals->PointGradients.empty() ? nullptr : this->Internals->PointGradients.data();
}

//------------------------------------------------------------------------------
vtkIdType vtkHexahedralMesh::GetNumberOfCellsWhereModelsDiffer(double difference) const
{
  const float* differences = this->GetCellModelDifferences();
  return differences ? std::count_if(differences, differences + this->GetNumberOfCells(),
                         [difference](float d) { return d > difference; })
                     : 0;
}

//------------------------------------------------------------------------------
const float* vtkHexahedralMesh::GetCellModelDifferences() const
{
  this->Internals->ComputeModelDifferences();
  return this->Internals->ModelDifferences.empty() ? nullptr
                                                   : this->Internals->ModelDifferences.data();
}

//------------------------------------------------------------------------------
void vtkHexahedralMesh::GetPointGradient(vtkIdType point, double gradient[3]) const
{
  const float* g = point >= 0 && point < this->GetNumberOfPoints() ? this->GetPointGradients() : nullptr;
  for (int j = 0; j < 3; ++j)
  {
    gradient[j] = g ? g[3 * point + j] : 0.0;
  }
}

//------------------------------------------------------------------------------
double vtkHexahedralMesh::GetWorstConditionNumber() const
{
  this->Internals->ComputeConditionNumbers();
  return this->Internals->WorstCondition;
}

//------------------------------------------------------------------------------
double vtkHexahedralMesh::EvaluateField(vtkIdType cell, const double worldPoint[3]) const
{
  if (cell < 0 || cell >= this->GetNumberOfCells())
  {
    return 0.0;
  }
  return this->Internals->Visit([&](const auto& arrays) {
    const auto& c = arrays.Cells[cell];
    double local[3];
    for (int i = 0; i < 3; ++i)
    {
      local[i] = 0.0;
      for (int j = 0; j < 3; ++j)
      {
        local[i] += c.ToLocal[i][j] * (worldPoint[j] - this->Shift[j] - c.Origin[j]);
      }
    }
    const auto* k = c.Coefficients;
    return k[0] + k[1] * local[0] + k[2] * local[1] + k[3] * local[2] +
      k[4] * local[0] * local[1] + k[5] * local[1] * local[2] + k[6] * local[0] * local[2] +
      k[7] * local[0] * local[1] * local[2];
  });
}

//------------------------------------------------------------------------------
void vtkHexahedralMesh::GetCellFacePlane(
  vtkIdType cellId, int local, int triangle, double plane[4]) const
{
  if (cellId < 0 || cellId >= this->GetNumberOfCells() || local < 0 || local > 5 ||
    triangle < 0 || triangle > 1)
  {
    plane[0] = plane[1] = plane[2] = plane[3] = 0.0;
    return;
  }
  this->Internals->Visit([&](const auto& arrays) {
    // From the stored points of the cell, split as the walk splits the
    // face, the normal turned away from the cell's centre.
    const auto& cell = arrays.Cells[cellId];
    const auto point = [&](int v) {
      const auto* q = arrays.Points.data() + 3 * cell.PointIds[v];
      return dvec3(q[0], q[1], q[2]) + dvec3(this->Shift[0], this->Shift[1], this->Shift[2]);
    };
    dvec3 cellCentre(0.0), faceCentre(0.0), q[4];
    for (int v = 0; v < 8; ++v)
    {
      cellCentre += point(v) / 8.0;
    }
    for (int k = 0; k < 4; ++k)
    {
      q[k] = point(HexFaces[local][k]);
      faceCentre += q[k] / 4.0;
    }
    const int(*tri)[3] = DiagonalSplit[(cell.Topology >> local) & 1];
    dvec3 normal[2];
    for (int t = 0; t < 2; ++t)
    {
      normal[t] = glm::cross(q[tri[t][1]] - q[tri[t][0]], q[tri[t][2]] - q[tri[t][0]]);
    }
    const double outward = glm::dot(normal[0] + normal[1], faceCentre - cellCentre) < 0.0 ? -1.0 : 1.0;
    const double length = glm::length(normal[triangle]);
    const dvec3 n = length > 0.0 ? outward * normal[triangle] / length : dvec3(0.0);
    plane[0] = n.x;
    plane[1] = n.y;
    plane[2] = n.z;
    plane[3] = glm::dot(n, q[tri[triangle][0]]);
    return 0;
  });
}

//------------------------------------------------------------------------------
bool vtkHexahedralMesh::GetArrays(ArraysOf<double>& arrays) const
{
  arrays = ArraysOf<double>();
  if (!this->Internals->Single.Cells.empty())
  {
    return false;
  }
  this->Internals->Double.View(arrays);
  return true;
}

//------------------------------------------------------------------------------
bool vtkHexahedralMesh::GetArrays(ArraysOf<float>& arrays) const
{
  arrays = ArraysOf<float>();
  if (this->Internals->Single.Cells.empty())
  {
    return false;
  }
  this->Internals->Single.View(arrays);
  return true;
}

//------------------------------------------------------------------------------
void vtkHexahedralMesh::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "CoefficientFrame: "
     << (this->CoefficientFrame == LOCAL_FRAME ? "LOCAL_FRAME" : "GLOBAL_FRAME") << "\n";
  os << indent << "UseDoublePrecision: " << this->UseDoublePrecision << "\n";
  os << indent << "PackCount: " << this->PackCount << "\n";
  os << indent << "NumberOfCells: " << this->GetNumberOfCells() << "\n";
  os << indent << "NumberOfFaces: " << this->GetNumberOfFaces() << "\n";
  os << indent << "NumberOfBoundaryTriangles: " << this->GetNumberOfBoundaryTriangles() << "\n";
  os << indent << "ScalarRange: " << this->ScalarRange[0] << " " << this->ScalarRange[1] << "\n";
  os << indent << "Length: " << this->Length << "\n";
  os << indent << "Shift: " << this->Shift[0] << " " << this->Shift[1] << " " << this->Shift[2]
     << "\n";
  os << indent << "NumberOfSkippedCells: " << this->NumberOfSkippedCells << "\n";
  os << indent << "NumberOfDegenerateCells: " << this->NumberOfDegenerateCells << "\n";
  os << indent << "NumberOfInvertedCells: " << this->NumberOfInvertedCells << "\n";
  os << indent << "NumberOfIsoparametricCells: " << this->NumberOfIsoparametricCells << "\n";
  os << indent << "NumberOfUnderdeterminedCells: " << this->NumberOfUnderdeterminedCells << "\n";
  os << indent << "NumberOfBoundaryPoints: " << this->NumberOfBoundaryPoints << "\n";
  os << indent << "NumberOfNonManifoldFaces: " << this->NumberOfNonManifoldFaces << "\n";
  os << indent << "NumberOfPartiallyMatchedFaces: " << this->NumberOfPartiallyMatchedFaces << "\n";
  os << indent << "NumberOfMergedPoints: " << this->NumberOfMergedPoints << "\n";
}
