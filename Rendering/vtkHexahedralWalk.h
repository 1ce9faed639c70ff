// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file   vtkHexahedralWalk.h
 * @brief  The walk's exit test, watertight by construction: C++ twin of
 *         shaders/vtkHexahedralWalk.glsl.
 *
 * A ray leaves a cell through the triangle of the cell's surface that its
 * line crosses outwards. Which triangle that is follows from the signs of
 * the line's side products with the triangles' edges (the permuted inner
 * products of Plücker coordinates: Platis and Theoharis, "Fast
 * ray-tetrahedron intersection using Plücker coordinates", 2003; Marmitt
 * and Slusallek, "Fast ray traversal of tetrahedral and hexahedral meshes
 * for direct volume rendering", 2006):
 *
 * - **Sides.** The side of the edge (a, b) for the line x = o + t d is the
 *   signed volume d . ((a - o) x (b - o)). Each point is first placed in the
 *   plane across the ray, once per point and ray (as in Woop, Benthin and
 *   Wald, "Watertight ray/triangle intersection", 2013): u = p - o, sheared
 *   along d onto the axes across its largest component. The side is then the
 *   2D cross product x_a y_b - y_a x_b of those positions (the signed
 *   volume over |d_z|). Every cell that has the edge places its ends at the
 *   same positions, bit for bit, in either precision: only data the cells
 *   share decide.
 * - **Exact signs.** In single precision the two products are exact in
 *   double and only their difference rounds, so the sign is exact for the
 *   points' planar positions; in double precision a result within the
 *   rounding of its products is redone with fused multiply-adds (Kahan), so
 *   it is exact there too. Exact signs of one fixed set of positions always
 *   describe one position of the line: around a vertex the triangles cannot
 *   disagree, and a line through a vertex is claimed by one triangle there.
 *   An exact sign is reversed exactly with the edge, so each cell may take
 *   an edge in its own direction.
 * - **Ties.** A side of exactly 0 (the line meets the edge's line) takes the
 *   sign it has once the line is moved by (e, e^2) across the ray for a
 *   vanishing e: the sign of y_a - y_b, else of x_b - x_a. An edge along the
 *   ray (both 0) has no sign, and the triangles that hold it are parallel to
 *   the ray and never crossed.
 * - **Triangles.** A triangle is crossed outwards where the sides of its
 *   three edges, taken around it as its cell's faces turn (outwards, as
 *   VTK_HEXAHEDRON's faces do, unless the cell's vertex order is inverted),
 *   are all positive, and inwards where they are all negative. The two cells
 *   of a face therefore agree on which of its triangles the line crosses,
 *   and a line through an edge or a vertex is claimed by one triangle there,
 *   not two and not none. A collapsed edge (both ends the same point) has no
 *   sign, and its triangles have no area and are never crossed.
 * - **Where.** The point crossed has the sides of the edges opposite the
 *   triangle's vertices as its barycentric weights; its t follows.
 * - **Which.** A convex cell has one triangle crossed outwards. A folded cell
 *   can have several; the walk takes the nearest at or after its entry (or,
 *   if all lie before it by rounding, the latest).
 *
 * A cell computes its 12 edges and 6 face diagonals once: 8 point offsets
 * and 18 side products, in the precision of the stored points, as the GLSL
 * does in its own, so that the two walks decide alike (ComputeEdgeSides; in
 * single precision, where the processor has AVX2, ComputeEdgeSidesVector
 * gives the same bits 8 edges at a time). The line's anchor is
 * its point nearest the mesh's centre, where the stored (shifted) points
 * are small; t along the line is measured from there. Where the line leaves
 * a cell through none of its triangles (only where it does not pass through
 * the cell at all: the GPU starts each ray in the cell whose boundary
 * triangle the rasteriser chose, on a sub-pixel grid), the walk takes the
 * triangle it misses by the least.
 *
 * This header is internal to the module (not wrapped, not installed).
 */

#ifndef vtkHexahedralWalk_h
#define vtkHexahedralWalk_h

#include "vtkHexahedralMesh.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>

// The exit test's loops over points, edges and triangles, unrolled: they are
// then a fixed pattern of constant indices (about 4 % of a cell step).
#if defined(__GNUC__) && !defined(__clang__)
#define HRC_WALK_STRINGIFY(x) #x
#define HRC_WALK_UNROLL(n) _Pragma(HRC_WALK_STRINGIFY(GCC unroll n))
#else
#define HRC_WALK_UNROLL(n)
#endif

namespace vtkHexahedralWalk
{
/// The six faces of a VTK hexahedron by local vertex, each turning outwards.
constexpr int HexFaces[6][4] = { { 0, 4, 7, 3 }, { 1, 2, 6, 5 }, { 0, 1, 5, 4 }, { 3, 7, 6, 2 },
  { 0, 3, 2, 1 }, { 4, 5, 6, 7 } };

/// A quad's two triangles, by position in its face, for its split along the
/// diagonal (0, 2) (split 0) or (1, 3) (split 1).
constexpr int DiagonalSplit[2][2][3] = { { { 0, 1, 2 }, { 0, 2, 3 } }, { { 0, 1, 3 }, { 1, 2, 3 } } };

/// The 12 edges of a hexahedron by local vertex; edge 12 + f is face f's
/// diagonal, from its position 0 (split 0) or 1 (split 1).
constexpr int HexEdges[12][2] = { { 0, 1 }, { 1, 2 }, { 3, 2 }, { 0, 3 }, { 4, 5 }, { 5, 6 },
  { 7, 6 }, { 4, 7 }, { 0, 4 }, { 1, 5 }, { 2, 6 }, { 3, 7 } };
constexpr int NumberOfEdges = 18;

/// The ends (local vertices) of edge e where its face is split along
/// diagonal s: the same for both splits below 12, HexFaces[f][s] to
/// HexFaces[f][s + 2] for edge 12 + f.
constexpr int EdgeEnd(int e, int s, int end)
{
  return e < 12 ? HexEdges[e][end] : HexFaces[e - 12][s + 2 * end];
}

/// The repeated points by which a hexahedron's layout holds the other
/// linear cells (vtkHexahedralMesh's WedgeToHex, PyramidToHex, TetraToHex):
/// the top face collapsed to one point (a pyramid's apex, a tetrahedron's
/// fourth point), and the edges (2, 3) and (6, 7) collapsed (a wedge's, or a
/// tetrahedron's bottom edge).
template <class Ids>
bool CollapsesTop(const Ids& ids)
{
  return ids[4] == ids[5] && ids[5] == ids[6] && ids[6] == ids[7];
}
template <class Ids>
bool CollapsesEdges(const Ids& ids)
{
  return ids[2] == ids[3] && ids[6] == ids[7];
}

/// The cell a hexahedron's point ids make (Other: repeats in no pattern).
enum class CellShape
{
  Hexahedron,
  Wedge,
  Pyramid,
  Tetrahedron,
  Other
};

template <class Ids>
CellShape ShapeOf(const Ids& ids)
{
  const auto distinct = [&ids](std::initializer_list<int> corners) {
    for (auto a = corners.begin(); a != corners.end(); ++a)
    {
      for (auto b = a + 1; b != corners.end(); ++b)
      {
        if (ids[*a] == ids[*b])
        {
          return false;
        }
      }
    }
    return true;
  };
  if (distinct({ 0, 1, 2, 3, 4, 5, 6, 7 }))
  {
    return CellShape::Hexahedron;
  }
  if (CollapsesEdges(ids) && distinct({ 0, 1, 2, 4, 5, 6 }))
  {
    return CellShape::Wedge;
  }
  if (CollapsesTop(ids) && distinct({ 0, 1, 2, 3, 4 }))
  {
    return CellShape::Pyramid;
  }
  if (CollapsesTop(ids) && ids[2] == ids[3] && distinct({ 0, 1, 2, 4 }))
  {
    return CellShape::Tetrahedron;
  }
  return CellShape::Other;
}

/// Calls visit(f, s, k, j) for side j (from its vertex j to vertex j + 1)
/// of triangle k of face f split along diagonal s: what the tables below
/// are built over.
template <class Visit>
constexpr void ForEachTriangleSide(Visit&& visit)
{
  for (int f = 0; f < 6; ++f)
  {
    for (int s = 0; s < 2; ++s)
    {
      for (int k = 0; k < 2; ++k)
      {
        for (int j = 0; j < 3; ++j)
        {
          visit(f, s, k, j);
        }
      }
    }
  }
}

/// For face f, split s and triangle k: its three edges (edge index and +1 or
/// -1 for the direction the triangle goes along it) and its three local
/// vertices, in the face's order.
struct TriangleTables
{
  int Edge[6][2][2][3];
  int Sense[6][2][2][3];
  int Vertex[6][2][2][3];
};

constexpr TriangleTables MakeTriangleTables()
{
  TriangleTables tables{};
  ForEachTriangleSide([&tables](int f, int s, int k, int j) {
    const int from = DiagonalSplit[s][k][j], to = DiagonalSplit[s][k][(j + 1) % 3];
    const int a = HexFaces[f][from], b = HexFaces[f][to];
    tables.Vertex[f][s][k][j] = a;
    if ((from - to) % 2 == 0) // the diagonal
    {
      tables.Edge[f][s][k][j] = 12 + f;
      tables.Sense[f][s][k][j] = from == s ? 1 : -1;
      return;
    }
    for (int e = 0; e < 12; ++e)
    {
      if (HexEdges[e][0] == a && HexEdges[e][1] == b)
      {
        tables.Edge[f][s][k][j] = e;
        tables.Sense[f][s][k][j] = 1;
      }
      else if (HexEdges[e][0] == b && HexEdges[e][1] == a)
      {
        tables.Edge[f][s][k][j] = e;
        tables.Sense[f][s][k][j] = -1;
      }
    }
  });
  return tables;
}
inline constexpr TriangleTables Triangles = MakeTriangleTables();

/// For face f, split s and triangle k, as bits (bit e for edge e): the edges
/// the triangle goes along in their own direction (Forward) and against it
/// (Backward). The line crosses the triangle the way w (+1: along the normal
/// its vertex order gives) where all its forward edges' signs are w and all
/// its backward edges' signs are -w.
struct TriangleMasks
{
  unsigned Forward[6][2][2];
  unsigned Backward[6][2][2];
};

constexpr TriangleMasks MakeTriangleMasks()
{
  TriangleMasks masks{};
  ForEachTriangleSide([&masks](int f, int s, int k, int j) {
    const unsigned bit = 1u << Triangles.Edge[f][s][k][j];
    (Triangles.Sense[f][s][k][j] > 0 ? masks.Forward : masks.Backward)[f][s][k] |= bit;
  });
  return masks;
}
inline constexpr TriangleMasks Masks = MakeTriangleMasks();

/// Masks for each of the 64 splits of a cell's faces (its topology's low 6
/// bits), triangle 2 f + k, as one word: Forward in bits 0 to 17, Backward
/// in bits 32 to 49 (CrossedTriangles' test, with no lookup by split).
struct TriangleWords
{
  std::uint64_t Word[64][12];
};

constexpr TriangleWords MakeTriangleWords()
{
  TriangleWords words{};
  for (int splits = 0; splits < 64; ++splits)
  {
    for (int f = 0; f < 6; ++f)
    {
      const int s = (splits >> f) & 1;
      for (int k = 0; k < 2; ++k)
      {
        words.Word[splits][2 * f + k] = Masks.Forward[f][s][k] |
          (static_cast<std::uint64_t>(Masks.Backward[f][s][k]) << 32);
      }
    }
  }
  return words;
}
inline constexpr TriangleWords Words = MakeTriangleWords();

/**
 * The triangles (bit 2 f + k) whose forward edges all have their sign in
 * `withWanted` and backward edges in `withOther`: those the line crosses
 * the way wanted. Without a branch per triangle: which one is crossed
 * changes from cell to cell, and such branches are mispredicted.
 */
inline unsigned CrossedTriangles(int topology, unsigned withWanted, unsigned withOther)
{
  const std::uint64_t lacking = ~(withWanted | (static_cast<std::uint64_t>(withOther) << 32));
  const std::uint64_t* word = Words.Word[topology & 63];
  unsigned crossed = 0;
  HRC_WALK_UNROLL(12)
  for (int t = 0; t < 12; ++t)
  {
    crossed |= static_cast<unsigned>((word[t] & lacking) == 0) << t;
  }
  return crossed;
}

/// Whether the tables are the faces' triangles: each triangle's vertices are
/// its face's in DiagonalSplit's order, each side runs along its edge
/// (HexEdges, or 12 + f, face f's diagonal from position s) from vertex j to
/// vertex j + 1 where its sense is +1 and back where it is -1, and each
/// triangle's masks hold its three edges once. Those determine the tables.
constexpr bool TrianglesMatchFaces()
{
  bool match = true;
  ForEachTriangleSide([&match](int f, int s, int k, int j) {
    const int e = Triangles.Edge[f][s][k][j], sense = Triangles.Sense[f][s][k][j];
    const int a = Triangles.Vertex[f][s][k][j], b = Triangles.Vertex[f][s][k][(j + 1) % 3];
    const int start = EdgeEnd(e, s, 0), end = EdgeEnd(e, s, 1);
    const unsigned forward = Masks.Forward[f][s][k], backward = Masks.Backward[f][s][k];
    int edges = 0;
    for (int bit = 0; bit < NumberOfEdges; ++bit)
    {
      edges += ((forward | backward) >> bit) & 1;
    }
    match = match && a == HexFaces[f][DiagonalSplit[s][k][j]] &&
      (e < 12 || e == 12 + f) &&
      (sense == 1 ? a == start && b == end : sense == -1 && a == end && b == start) &&
      (((sense == 1 ? forward : backward) >> e) & 1) == 1 && (forward & backward) == 0 &&
      edges == 3;
  });
  return match;
}
static_assert(TrianglesMatchFaces(), "the walk's triangle tables do not match the faces");

/// The index of the lowest set bit of `bits` (not 0).
inline int LowestBit(unsigned bits)
{
#if defined(__GNUC__) || defined(__clang__)
  return __builtin_ctz(bits);
#else
  int i = 0;
  while (!((bits >> i) & 1u))
  {
    ++i;
  }
  return i;
#endif
}

/// The ray's line for the side tests, in the precision of the stored points.
template <typename Real>
struct Line
{
  Real Anchor[3];    ///< shifted data coordinates, near the mesh's centre
  Real Direction[3]; ///< the ray's direction (t is the ray's parameter)
  /// The axes (x, y, z) of the ray's frame: z the direction's largest
  /// component, x and y the others in an order that keeps orientation.
  int Axes[3];
  /// The shear that takes the direction to the z axis: x - Shear[0] z, y - Shear[1] z.
  Real Shear[2];
};

/// The line through `anchor` along `direction`, with its frame.
template <typename Real>
Line<Real> LineThrough(const Real anchor[3], const Real direction[3])
{
  Line<Real> line;
  for (int i = 0; i < 3; ++i)
  {
    line.Anchor[i] = anchor[i];
    line.Direction[i] = direction[i];
  }
  const Real* d = line.Direction;
  int z = std::abs(d[0]) >= std::abs(d[1]) ? 0 : 1;
  z = std::abs(d[2]) > std::abs(d[z]) ? 2 : z;
  int x = (z + 1) % 3, y = (z + 2) % 3;
  if (d[z] < 0)
  {
    std::swap(x, y);
  }
  line.Axes[0] = x;
  line.Axes[1] = y;
  line.Axes[2] = z;
  line.Shear[0] = d[z] != 0 ? d[x] / d[z] : Real(0);
  line.Shear[1] = d[z] != 0 ? d[y] / d[z] : Real(0);
  return line;
}

/// The line of the ray o + t d, and the ray's t at the line's anchor.
template <typename Real>
Line<Real> MakeLine(const double origin[3], const double direction[3], double& anchorT)
{
  const double dd = direction[0] * direction[0] + direction[1] * direction[1] +
    direction[2] * direction[2];
  const double od = origin[0] * direction[0] + origin[1] * direction[1] + origin[2] * direction[2];
  anchorT = dd > 0.0 ? -od / dd : 0.0;
  Real anchor[3], d[3];
  for (int i = 0; i < 3; ++i)
  {
    anchor[i] = static_cast<Real>(origin[i] + anchorT * direction[i]);
    d[i] = static_cast<Real>(direction[i]);
  }
  return LineThrough(anchor, d);
}

/// A point as the side products see it: u = p - anchor, and (x, y) its
/// position in the plane across the ray (u sheared along the direction).
template <typename Real>
struct PointOffset
{
  Real U[3];
  double X, Y; ///< computed in Real, kept in double for the exact products
};

template <typename Real>
inline void OffsetPoint(const Real* p, const Line<Real>& line, PointOffset<Real>& o)
{
  o.U[0] = p[0] - line.Anchor[0];
  o.U[1] = p[1] - line.Anchor[1];
  o.U[2] = p[2] - line.Anchor[2];
  // The same differences again, read by axis from p: reading o.U by a
  // variable index right after storing it stalls the load (the store cannot
  // be forwarded), which cost about a tenth of a cell step.
  const int ax = line.Axes[0], ay = line.Axes[1], az = line.Axes[2];
  const Real z = p[az] - line.Anchor[az];
  const Real x = (p[ax] - line.Anchor[ax]) - line.Shear[0] * z;
  const Real y = (p[ay] - line.Anchor[ay]) - line.Shear[1] * z;
  o.X = x;
  o.Y = y;
}

/**
 * a b - c d, with its sign exact for the planar positions of single or
 * double precision points (PointOffset keeps them in double). From floats
 * the products are exact in double and only the difference rounds. From
 * doubles, a result within the rounding of the plain products is redone
 * with fused multiply-adds (Kahan's method), whose result is 0 only where
 * a b = c d.
 */
template <typename Real>
inline double ExactSignCross(double a, double b, double c, double d)
{
  const double ab = a * b, cd = c * d;
  const double plain = ab - cd;
  if (std::is_same<Real, float>::value ||
    std::abs(plain) > 4.0 * std::numeric_limits<double>::epsilon() * (std::abs(ab) + std::abs(cd)))
  {
    return plain;
  }
  const double e = std::fma(-c, d, cd);
  const double f = std::fma(a, b, -cd);
  return f + e;
}

/**
 * The side of the edge from a to b (point indices ia, ib) in that
 * direction, and its sign after ties (0 if collapsed or along the ray). Its
 * sign is exact for the points' planar positions, and so exactly reversed
 * with the edge: each cell may take an edge in its own direction.
 */
template <typename Real, typename Id>
inline Real EdgeSide(Id ia, Id ib, const PointOffset<Real>& a, const PointOffset<Real>& b, int& sign)
{
  if (ia == ib)
  {
    sign = 0;
    return 0;
  }
  const double side = ExactSignCross<Real>(a.X, b.Y, a.Y, b.X);
  if (side != 0.0)
  {
    sign = side > 0.0 ? 1 : -1;
  }
  else if (a.Y != b.Y)
  {
    sign = a.Y > b.Y ? 1 : -1; // the line moved by (e, e^2) across it
  }
  else
  {
    sign = b.X > a.X ? 1 : (b.X < a.X ? -1 : 0);
  }
  return static_cast<Real>(side);
}

/// t along the line (from its anchor) where it meets the plane of the
/// triangle with vertex offsets a, b, c and edge sides ab, bc, ca.
template <typename Real>
inline Real CrossingT(const PointOffset<Real>& a, const PointOffset<Real>& b,
  const PointOffset<Real>& c, Real ab, Real bc, Real ca, const Line<Real>& line)
{
  const Real* d = line.Direction;
  const Real weight = (ab + bc) + ca;
  Real along = 0;
  for (int i = 0; i < 3; ++i)
  {
    along += ((bc * a.U[i] + ca * b.U[i]) + ab * c.U[i]) * d[i];
  }
  const Real dd = (d[0] * d[0] + d[1] * d[1]) + d[2] * d[2];
  return along / (weight * dd);
}

/// Where the line crosses a cell's surface: local face, triangle, t.
template <typename Real>
struct Crossing
{
  int Face = -1;    ///< local face (vtkHexahedralMesh::GetFaceVertices), -1 if none
  int Triangle = 0; ///< 0 or 1, as vtkHexahedralMesh::GetFaceTriangle numbers them
  Real T = 0;       ///< along the line, from its anchor
  /// Diagnostics (the GLSL twin has none): how many triangles the line
  /// crosses the way asked (0: the near miss was taken), and the least
  /// difference of their t (infinite for fewer than two).
  int Candidates = 0;
  Real Spread = std::numeric_limits<Real>::infinity();
};

/**
 * Where the walk crosses a cell's near miss: where the line meets that
 * triangle's plane (t), kept within the cell's extent (the sum of its
 * extents along the axes) after tFrom when leaving, before it when entering;
 * at tFrom if t is not a number.
 */
template <typename Real>
inline Real NearMissT(const PointOffset<Real> offsets[8], Real t, Real tFrom, bool leaving)
{
  Real extent = 0;
  for (int a = 0; a < 3; ++a)
  {
    Real low = offsets[0].U[a], high = offsets[0].U[a];
    for (int v = 1; v < 8; ++v)
    {
      low = offsets[v].U[a] < low ? offsets[v].U[a] : low;
      high = offsets[v].U[a] > high ? offsets[v].U[a] : high;
    }
    extent += high - low;
  }
  if (!leaving)
  {
    return !(t < tFrom) ? tFrom : (t > tFrom - extent ? t : tFrom - extent);
  }
  return !(t > tFrom) ? tFrom : (t < tFrom + extent ? t : tFrom + extent);
}

/// The side products of a cell's 12 edges and 6 face diagonals (the
/// diagonals its topology's splits choose), and their signs as bits.
template <typename Real>
struct EdgeSides
{
  /// Edge e's side, e < NumberOfEdges; padded to 24 for the vector version's stores.
  Real Side[24];
  unsigned Positive; ///< bit e: edge e's sign is +1
  unsigned Negative; ///< bit e: edge e's sign is -1 (neither: collapsed, or along the ray)
  /// The points' offsets from the line's anchor (PointOffset::U), by axis
  /// and vertex, for the crossings' t.
  Real U[3][8];
};

/// Vertex v's offset as CrossingT reads it (U only), from the sides' record.
template <typename Real>
inline PointOffset<Real> OffsetOf(const EdgeSides<Real>& sides, int v)
{
  PointOffset<Real> o;
  o.U[0] = sides.U[0][v];
  o.U[1] = sides.U[1][v];
  o.U[2] = sides.U[2][v];
  o.X = o.Y = 0.0;
  return o;
}

/// The cell's edge sides (EdgeSide of each), in the precision of its
/// points: the twin of the GLSL's HRC_CELL_SIDES.
template <typename Real>
void ComputeEdgeSides(
  const Real* points, const int ids[8], int topology, const Line<Real>& line, EdgeSides<Real>& sides)
{
  PointOffset<Real> offsets[8];
  HRC_WALK_UNROLL(8)
  for (int v = 0; v < 8; ++v)
  {
    OffsetPoint(points + 3 * ids[v], line, offsets[v]);
    for (int i = 0; i < 3; ++i)
    {
      sides.U[i][v] = offsets[v].U[i];
    }
  }
  unsigned positive = 0, negative = 0;
  const auto edgeSide = [&](int e, int a, int b) {
    int sign;
    sides.Side[e] = EdgeSide(ids[a], ids[b], offsets[a], offsets[b], sign);
    positive |= static_cast<unsigned>(sign > 0) << e;
    negative |= static_cast<unsigned>(sign < 0) << e;
  };
  HRC_WALK_UNROLL(12)
  for (int e = 0; e < 12; ++e)
  {
    edgeSide(e, HexEdges[e][0], HexEdges[e][1]);
  }
  HRC_WALK_UNROLL(6)
  for (int f = 0; f < 6; ++f)
  {
    const int s = (topology >> f) & 1;
    edgeSide(12 + f, EdgeEnd(12 + f, s, 0), EdgeEnd(12 + f, s, 1));
  }
  sides.Positive = positive;
  sides.Negative = negative;
}

/**
 * ComputeEdgeSides for single-precision points with the processor's vector
 * instructions (AVX2: the 8 points' planar positions at once, then 8 edges'
 * products at a time in double), bit for bit the same result: the same
 * float operations in the same order, exact products, and ties resolved by
 * EdgeSide itself. Called only where HasVectorEdgeSides says it runs.
 */
VTKRENDERINGHEXRAYCAST_EXPORT void ComputeEdgeSidesVector(const float* points, const int ids[8],
  int topology, const Line<float>& line, EdgeSides<float>& sides);

/// Whether this build and this processor run ComputeEdgeSidesVector.
VTKRENDERINGHEXRAYCAST_EXPORT bool HasVectorEdgeSides();

/// The cell's edge sides, by the vector version where it runs (single
/// precision), else by ComputeEdgeSides.
template <typename Real>
inline void CellEdgeSides(
  const Real* points, const int ids[8], int topology, const Line<Real>& line, EdgeSides<Real>& sides)
{
  if constexpr (std::is_same<Real, float>::value)
  {
    static const bool vector = HasVectorEdgeSides();
    if (vector)
    {
      ComputeEdgeSidesVector(points, ids, topology, line, sides);
      return;
    }
  }
  ComputeEdgeSides(points, ids, topology, line, sides);
}

/// t where the line meets the plane of triangle k of local face f of a cell
/// whose edge sides are `sides` (CellEdgeSides).
template <typename Real>
inline Real CellTriangleT(
  const EdgeSides<Real>& sides, int topology, int f, int k, const Line<Real>& line)
{
  const Real* side = sides.Side;
  const int s = (topology >> f) & 1;
  const int* edge = Triangles.Edge[f][s][k];
  const int* sense = Triangles.Sense[f][s][k];
  const int* vertex = Triangles.Vertex[f][s][k];
  return CrossingT(OffsetOf(sides, vertex[0]), OffsetOf(sides, vertex[1]),
    OffsetOf(sides, vertex[2]), sense[0] * side[edge[0]], sense[1] * side[edge[1]],
    sense[2] * side[edge[2]], line);
}

/**
 * CellCrossing's answer where the line crosses none of the cell's triangles
 * the way asked (`wanted`: the sign its forward edges' sides would have):
 * it passes by the cell within rounding (or rasterisation started it in the
 * cell next to its own). The triangle it misses by the least, the least of
 * its edges' sides the wrong way, over triangles with no collapsed edge, in
 * `nearMiss` (Face, Triangle, and T at NearMissT).
 */
template <typename Real>
void NearMissCrossing(const EdgeSides<Real>& sides, int topology, int wanted,
  const Line<Real>& line, Real tFrom, bool leaving, Crossing<Real>& nearMiss)
{
  const Real* side = sides.Side;
  Real nearMissGap = 0;
  for (int f = 0; f < 6; ++f)
  {
    const int s = (topology >> f) & 1;
    for (int k = 0; k < 2; ++k)
    {
      const int* edge = Triangles.Edge[f][s][k];
      const int* sense = Triangles.Sense[f][s][k];
      const unsigned edges = Masks.Forward[f][s][k] | Masks.Backward[f][s][k];
      if (((sides.Positive | sides.Negative) & edges) != edges)
      {
        continue; // a collapsed edge, or one along the ray
      }
      const Real gap = -std::min(std::min(wanted * sense[0] * side[edge[0]],
                                   wanted * sense[1] * side[edge[1]]),
        wanted * sense[2] * side[edge[2]]);
      if (nearMiss.Face < 0 || gap < nearMissGap)
      {
        nearMiss.Face = f;
        nearMiss.Triangle = k;
        nearMissGap = gap;
      }
    }
  }
  PointOffset<Real> offsets[8];
  for (int v = 0; v < 8; ++v)
  {
    offsets[v] = OffsetOf(sides, v);
  }
  const Real t = CellTriangleT(sides, topology, nearMiss.Face, nearMiss.Triangle, line);
  nearMiss.T = NearMissT(offsets, t, tFrom, leaving);
}

/**
 * The triangle of a cell (its packed point indices `ids` into `points`, and
 * its vtkHexahedralMesh::CellOf::Topology) that the line crosses outwards
 * (`leaving`) or inwards. Leaving: the nearest at or after tFrom (after it,
 * with `ahead`), else the latest before it. Entering: the latest at or
 * before tFrom, else the nearest after it. If the line crosses none the way
 * asked (it passes by within rounding), the triangle it misses by the
 * least, at NearMissT (not with `ahead`); Face -1 if none qualifies.
 */
template <typename Real>
Crossing<Real> CellCrossing(const Real* points, const int ids[8], int topology,
  const Line<Real>& line, bool leaving, Real tFrom, bool ahead)
{
  // The edges' sides, and their signs as bits: positive, negative (neither:
  // collapsed, or along the ray).
  EdgeSides<Real> sides;
  CellEdgeSides(points, ids, topology, line, sides);
  const unsigned positive = sides.Positive, negative = sides.Negative;
  const bool inverted = ((topology >> vtkHexahedralMesh::InvertedBit) & 1) != 0;
  const int wanted = (inverted ? -1 : 1) * (leaving ? 1 : -1);
  // The triangles crossed the way asked, by their edges' signs alone: those
  // whose forward edges have the sign wanted and backward edges the other.
  const unsigned withWanted = wanted > 0 ? positive : negative;
  const unsigned withOther = wanted > 0 ? negative : positive;
  int crossed[12];
  int nCrossed = 0;
  for (unsigned bits = CrossedTriangles(topology, withWanted, withOther); bits != 0; bits &= bits - 1)
  {
    crossed[nCrossed++] = LowestBit(bits);
  }
  // The nearest crossing the way asked and the nearest the other way round
  // (as indices into crossed and t; -1: none).
  int best = -1, other = -1;
  Real t[12];
  for (int i = 0; i < nCrossed; ++i)
  {
    t[i] = CellTriangleT(sides, topology, crossed[i] / 2, crossed[i] % 2, line);
    const bool inOrder = leaving ? (ahead ? t[i] > tFrom : t[i] >= tFrom) : t[i] <= tFrom;
    const int kept = inOrder ? best : other;
    if (kept < 0 || (leaving == inOrder ? t[i] < t[kept] : t[i] > t[kept]))
    {
      (inOrder ? best : other) = i;
    }
  }
  Real spread = std::numeric_limits<Real>::infinity();
  for (int i = 0; i < nCrossed; ++i)
  {
    for (int j = i + 1; j < nCrossed; ++j)
    {
      spread = std::min(spread, std::abs(t[i] - t[j]));
    }
  }
  // One object returned on every path, built in place: a copy assembled
  // from its fields' stores and read back whole stalls the load.
  Crossing<Real> result;
  result.Candidates = nCrossed;
  result.Spread = spread;
  const int kept = best >= 0 || (leaving && ahead) ? best : other;
  if (kept >= 0)
  {
    result.Face = crossed[kept] / 2;
    result.Triangle = crossed[kept] % 2;
    result.T = t[kept];
  }
  if (result.Face >= 0 || (leaving && ahead))
  {
    return result;
  }
  // The line crosses none of the cell's triangles the way asked.
  NearMissCrossing(sides, topology, wanted, line, tFrom, leaving, result);
  return result;
}

/// Zero-length steps in a row (a line along a face, or through an edge or a
/// vertex, can visit several cells at one t) before the walk insists on
/// moving forward: then only exits after the entry count. Where tetrahedra,
/// pyramids and wedges meet at a vertex, a line within rounding of it (a
/// float line through a lattice vertex) crosses more than 4 cells at one t;
/// 16 lets it through them all (TestHexahedralWalk's mixed cells).
constexpr int StallLimit = 16;

/**
 * The exit of a cell entered at tEnter after `stalled` zero-length steps:
 * CellCrossing leaving, with T no earlier than tEnter, and `stalled` updated.
 */
template <typename Real>
Crossing<Real> ExitCrossing(const Real* points, const int ids[8], int topology,
  const Line<Real>& line, Real tEnter, int& stalled)
{
  Crossing<Real> exit =
    CellCrossing(points, ids, topology, line, true, tEnter, stalled >= StallLimit);
  if (exit.Face >= 0)
  {
    exit.T = exit.T > tEnter ? exit.T : tEnter;
    stalled = exit.T > tEnter ? 0 : stalled + 1;
  }
  return exit;
}

/**
 * Whether the line crosses the triangle (points p0, p1, p2 with point ids in
 * the packed order): +1 along the normal its vertex order gives, -1 against
 * it, 0 not at all. `t` receives where the line meets the triangle's plane
 * and `way` the sign it crosses the plane with (0 if parallel), even where
 * it misses the triangle.
 */
template <typename Real, typename Id>
int TriangleCrossing(const Real* p0, const Real* p1, const Real* p2, const Id ids[3],
  const Line<Real>& line, Real& t, int& way)
{
  const Real* p[3] = { p0, p1, p2 };
  PointOffset<Real> offsets[3];
  for (int v = 0; v < 3; ++v)
  {
    OffsetPoint(p[v], line, offsets[v]);
  }
  Real side[3];
  int sign[3];
  for (int j = 0; j < 3; ++j)
  {
    const int k = (j + 1) % 3;
    side[j] = EdgeSide(ids[j], ids[k], offsets[j], offsets[k], sign[j]);
  }
  const Real weight = (side[0] + side[1]) + side[2];
  way = weight > 0 ? 1 : (weight < 0 ? -1 : 0);
  t = way != 0 ? CrossingT(offsets[0], offsets[1], offsets[2], side[0], side[1], side[2], line)
               : Real(0);
  if (sign[0] == 0 || sign[0] != sign[1] || sign[1] != sign[2])
  {
    return 0;
  }
  return sign[0];
}

/**
 * TriangleCrossing where only a crossing matters (the boundary hierarchy's
 * leaves): the same result and t where the line crosses, but it stops at
 * the first side whose sign differs, and leaves t alone on a miss.
 */
template <typename Real, typename Id>
inline int TriangleHit(const Real* p0, const Real* p1, const Real* p2, const Id ids[3],
  const Line<Real>& line, Real& t)
{
  PointOffset<Real> a, b, c;
  OffsetPoint(p0, line, a);
  OffsetPoint(p1, line, b);
  OffsetPoint(p2, line, c);
  int sign[3];
  const Real ab = EdgeSide(ids[0], ids[1], a, b, sign[0]);
  if (sign[0] == 0)
  {
    return 0;
  }
  const Real bc = EdgeSide(ids[1], ids[2], b, c, sign[1]);
  if (sign[1] != sign[0])
  {
    return 0;
  }
  const Real ca = EdgeSide(ids[2], ids[0], c, a, sign[2]);
  if (sign[2] != sign[0])
  {
    return 0;
  }
  t = (ab + bc) + ca != 0 ? CrossingT(a, b, c, ab, bc, ca, line) : Real(0);
  return sign[0];
}

/// The constants above, and CellCrossing's edges and triangles written out
/// from the tables with constant indices, as GLSL for shaders/vtkHexahedralWalk.glsl.
std::string TablesGLSL();
} // namespace vtkHexahedralWalk

#endif
