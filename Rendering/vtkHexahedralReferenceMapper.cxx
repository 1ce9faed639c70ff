// SPDX-License-Identifier: BSD-3-Clause
#include "vtkHexahedralReferenceMapper.h"

#include "vtkCamera.h"
#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkFloatArray.h"
#include "vtkHexahedralImageComposite.h"
#include "vtkHexahedralIsoparametric.h"
#include "vtkHexahedralMesh.h"
#include "vtkHexahedralRayIntegration.h"
#include "vtkHexahedralThreads.h"
#include "vtkHexahedralWalk.h"
#include "vtkIdList.h"
#include "vtkImageData.h"
#include "vtkIntArray.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkOpenGLQuadHelper.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSmartPointer.h"
#include "vtkTextureObject.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <cmath>
#include <cstdlib>
#include <mutex>
#include <string>
#include <tuple>
#include <type_traits>

vtkStandardNewMacro(vtkHexahedralReferenceMapper);

namespace
{
using namespace vtkHexahedralRayIntegration;
using Mesh = vtkHexahedralMesh;

struct Ray
{
  dvec3 Origin;    // shifted data coordinates
  dvec3 Direction; // data units per world unit
};

// The ray's line for the walk's side tests, in the precision of the stored
// points, and the ray's t at the line's anchor (t along the line counts from there).
template <typename Real>
struct WalkLine
{
  vtkHexahedralWalk::Line<Real> Line;
  double AnchorT = 0.0;

  explicit WalkLine(const Ray& ray)
  {
    const double o[3] = { ray.Origin.x, ray.Origin.y, ray.Origin.z };
    const double d[3] = { ray.Direction.x, ray.Direction.y, ray.Direction.z };
    this->Line = vtkHexahedralWalk::MakeLine<Real>(o, d, this->AnchorT);
  }
  double RayT(Real t) const { return this->AnchorT + static_cast<double>(t); }
  Real LineT(double t) const { return static_cast<Real>(t - this->AnchorT); }
};

// Bounding volume hierarchy over the boundary triangles, for ray entry.
template <typename Real>
class BoundaryHierarchy
{
public:
  struct Hit
  {
    int Triangle = -1;
    double T = 0.0;   // on the ray
    Real LineT = 0;   // on the line (WalkLine)
    bool Entering = false;
  };

  void Build(
    const Mesh::BoundaryTriangleOf<Real>* triangles, int count, const Mesh::CellOf<Real>* cells)
  {
    this->Triangles = triangles;
    this->Cells = cells;
    this->Nodes.clear();
    this->Order.resize(count);
    std::vector<dvec3> centres(count);
    double size = 0.0; // the largest coordinate (the points are shifted to the mesh's centre)
    for (int i = 0; i < count; ++i)
    {
      this->Order[i] = i;
      centres[i] = (this->Point(i, 0) + this->Point(i, 1) + this->Point(i, 2)) / 3.0;
      for (int k = 0; k < 3; ++k)
      {
        const dvec3 p = glm::abs(this->Point(i, k));
        size = std::max(size, std::max(p.x, std::max(p.y, p.z)));
      }
    }
    // The triangle test places the points across the line in the stored
    // precision (p - anchor, then sheared): its line is off the exact one by
    // a few roundings of offsets up to twice the size, so that it can claim
    // a triangle whose box the exact line misses by as much (a line through
    // an edge of an axis-aligned face, whose box is flat, in single
    // precision). The boxes are padded by more than that.
    this->RoundingPad = 32.0 * std::numeric_limits<Real>::epsilon() * size;
    if (count > 0)
    {
      this->Nodes.reserve(2 * count / LeafSize + 2);
      this->BuildNode(0, count, centres, 0);
    }
  }

  /// The nearest triangle with tLow <= t <= tHigh that `accept(triangle, t,
  /// entering)` takes; of two at the same t, the lower index, so that the
  /// order of the search does not matter.
  template <class Accept>
  Hit FirstHit(const WalkLine<Real>& line, double tLow, double tHigh, Accept&& accept) const
  {
    Hit best;
    if (this->Nodes.empty())
    {
      return best;
    }
    dvec3 origin, inverse;
    SlabLine(line, origin, inverse);
    const double lineLow = tLow - line.AnchorT;
    double bestT = tHigh; // the best hit's t, once there is one
    double lineHigh = bestT - line.AnchorT;
    const auto enters = [&](int node, double& tNear) {
      return HitsBox(this->Nodes[node], origin, inverse, lineLow, lineHigh, tNear);
    };
    // Depth first, the nearer child first; the farther one waits with the
    // t where the line enters its box, which the best hit may pass by then.
    struct Pending
    {
      int Node;
      double T;
    };
    Pending pending[64]; // more than the tree's depth (AreaSplitDepth + log2 of < 2^31 triangles)
    int top = 0;
    double tNear;
    int node = enters(0, tNear) ? 0 : -1;
    while (node >= 0)
    {
      const Node& n = this->Nodes[node];
      node = -1;
      if (n.Count > 0)
      {
        for (int k = n.First; k < n.First + n.Count; ++k)
        {
          this->TestTriangle(this->Order[k], line, tLow, accept, best, bestT);
        }
        lineHigh = bestT - line.AnchorT;
      }
      else
      {
        double tLeft, tRight;
        const bool left = enters(n.First, tLeft), right = enters(n.Right, tRight);
        if (left && right)
        {
          const bool leftFirst = tLeft <= tRight;
          pending[top++] = { leftFirst ? n.Right : n.First, leftFirst ? tRight : tLeft };
          node = leftFirst ? n.First : n.Right;
        }
        else if (left || right)
        {
          node = left ? n.First : n.Right;
        }
      }
      while (node < 0 && top > 0)
      {
        --top;
        node = pending[top].T <= lineHigh ? pending[top].Node : -1;
      }
    }
    return best;
  }

  /// The hits ahead of a ray (AllHits), read in order by the walk's
  /// searches for its next entry.
  struct HitsAhead
  {
    std::vector<Hit> Hits;
    double From = 0.0; // AllHits's tLow
    size_t Next = 0;   // the hits before it are behind the ray
    bool Valid = false;

    void Collect(const BoundaryHierarchy& boundary, const WalkLine<Real>& line, double tLow, double tHigh)
    {
      boundary.AllHits(line, tLow, tHigh, this->Hits);
      this->From = tLow;
      this->Next = 0;
      this->Valid = true;
    }

    /// FirstHit's answer from tFrom (no earlier than From) with the walk's
    /// accept: the nearest hit that enters the mesh, after tFrom or at it
    /// into another cell than lastCell.
    Hit NextEntry(const Mesh::BoundaryTriangleOf<Real>* triangles, double tFrom, int lastCell)
    {
      while (this->Next < this->Hits.size() && this->Hits[this->Next].T < tFrom)
      {
        ++this->Next;
      }
      for (size_t k = this->Next; k < this->Hits.size(); ++k)
      {
        const Hit& h = this->Hits[k];
        if (h.Entering && (h.T > tFrom || triangles[h.Triangle].Cell != lastCell))
        {
          return h;
        }
      }
      return Hit();
    }
  };

  /// Every triangle the line crosses, entering or leaving, with tLow <= t
  /// <= tHigh, in `hits`, in order of t and of equal t by index: FirstHit's
  /// answer to any accept and any later tLow is the first of them it takes.
  void AllHits(const WalkLine<Real>& line, double tLow, double tHigh, std::vector<Hit>& hits) const
  {
    hits.clear();
    if (this->Nodes.empty())
    {
      return;
    }
    dvec3 origin, inverse;
    SlabLine(line, origin, inverse);
    const double lineLow = tLow - line.AnchorT, lineHigh = tHigh - line.AnchorT;
    int pending[64]; // as FirstHit's
    int top = 0;
    double tNear;
    if (HitsBox(this->Nodes[0], origin, inverse, lineLow, lineHigh, tNear))
    {
      pending[top++] = 0;
    }
    while (top > 0)
    {
      const Node& n = this->Nodes[pending[--top]];
      if (n.Count == 0)
      {
        for (const int child : { n.First, n.Right })
        {
          if (HitsBox(this->Nodes[child], origin, inverse, lineLow, lineHigh, tNear))
          {
            pending[top++] = child;
          }
        }
        continue;
      }
      for (int k = n.First; k < n.First + n.Count; ++k)
      {
        Hit hit;
        if (this->HitOf(this->Order[k], line, hit) && hit.T >= tLow && hit.T <= tHigh)
        {
          hits.push_back(hit);
        }
      }
    }
    std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) {
      return a.T < b.T || (a.T == b.T && a.Triangle < b.Triangle);
    });
  }

  size_t Bytes() const { return this->Nodes.size() * sizeof(Node) + this->Order.size() * sizeof(int); }

  /// f(low, high) for the boxes of the nodes at `depth` (and of the leaves
  /// above it), which hold every boundary triangle between them (shifted
  /// data coordinates, padded as the search's boxes).
  template <class F>
  void ForEachBox(int depth, F&& f) const
  {
    if (!this->Nodes.empty())
    {
      this->VisitBoxes(0, depth, f);
    }
  }

private:
  static constexpr int LeafSize = 2;
  // Splits by area above this depth, in halves below it: the tree is at
  // most AreaSplitDepth + log2(count) deep, less than FirstHit's stack.
  static constexpr int AreaSplitDepth = 32;
  static constexpr int AreaBins = 12;
  struct Node
  {
    dvec3 Low, High;
    int First; // left child (inner node) or first triangle in Order (leaf)
    int Right; // right child of an inner node
    int Count; // triangles in a leaf, 0 for an inner node
  };

  template <class F>
  void VisitBoxes(int node, int depth, F& f) const
  {
    const Node& n = this->Nodes[node];
    if (depth == 0 || n.Count > 0)
    {
      f(n.Low, n.High);
      return;
    }
    this->VisitBoxes(n.First, depth - 1, f);
    this->VisitBoxes(n.Right, depth - 1, f);
  }

  dvec3 Point(int tri, int k) const
  {
    const Real* p = this->Triangles[tri].Points[k];
    return dvec3(p[0], p[1], p[2]);
  }

  int BuildNode(int begin, int end, const std::vector<dvec3>& centres, int depth)
  {
    const int index = static_cast<int>(this->Nodes.size());
    this->Nodes.push_back(Node());
    dvec3 low(std::numeric_limits<double>::max()), high(std::numeric_limits<double>::lowest());
    for (int k = begin; k < end; ++k)
    {
      for (int v = 0; v < 3; ++v)
      {
        low = glm::min(low, this->Point(this->Order[k], v));
        high = glm::max(high, this->Point(this->Order[k], v));
      }
    }
    // Padded by 1e-9 of its largest extent (not of each: a box of one flat
    // face would have none across it), for the rounding of the slab tests,
    // and by RoundingPad, for the triangle test's.
    const dvec3 extents = high - low;
    const dvec3 pad(
      1e-9 * std::max(extents.x, std::max(extents.y, extents.z)) + this->RoundingPad + 1e-300);
    this->Nodes[index].Low = low - pad;
    this->Nodes[index].High = high + pad;
    if (end - begin <= LeafSize)
    {
      this->Nodes[index].First = begin;
      this->Nodes[index].Count = end - begin;
      return index;
    }
    const int middle = depth < AreaSplitDepth ? this->SplitByArea(begin, end, centres) : -1;
    const int split =
      middle > begin && middle < end ? middle : this->SplitInHalves(begin, end, centres, extents);
    const int left = this->BuildNode(begin, split, centres, depth + 1);
    const int right = this->BuildNode(split, end, centres, depth + 1);
    this->Nodes[index].First = left;
    this->Nodes[index].Right = right;
    this->Nodes[index].Count = 0;
    return index;
  }

  // Halves by the centres along the box's longest axis.
  int SplitInHalves(int begin, int end, const std::vector<dvec3>& centres, const dvec3& extents)
  {
    const int axis = extents.x > extents.y ? (extents.x > extents.z ? 0 : 2)
                                           : (extents.y > extents.z ? 1 : 2);
    const int middle = (begin + end) / 2;
    std::nth_element(this->Order.begin() + begin, this->Order.begin() + middle,
      this->Order.begin() + end,
      [&](int a, int b) { return centres[a][axis] < centres[b][axis]; });
    return middle;
  }

  // The split of the surface area heuristic (the expected cost of a line
  // through the box: each side's triangles times its box's area), over
  // AreaBins bins of the centres along each axis; the triangles reordered
  // so that the first side comes first. Returns where the second side
  // starts, or -1 if no bin boundary separates the centres.
  int SplitByArea(int begin, int end, const std::vector<dvec3>& centres)
  {
    dvec3 low(std::numeric_limits<double>::max()), high(std::numeric_limits<double>::lowest());
    for (int k = begin; k < end; ++k)
    {
      low = glm::min(low, centres[this->Order[k]]);
      high = glm::max(high, centres[this->Order[k]]);
    }
    struct Bin
    {
      int Count = 0;
      dvec3 Low = dvec3(std::numeric_limits<double>::max());
      dvec3 High = dvec3(std::numeric_limits<double>::lowest());
      void Add(const Bin& b)
      {
        this->Count += b.Count;
        this->Low = glm::min(this->Low, b.Low);
        this->High = glm::max(this->High, b.High);
      }
      double Cost() const
      {
        const dvec3 e = this->High - this->Low;
        return this->Count == 0 ? 0.0 : this->Count * (e.x * e.y + e.y * e.z + e.z * e.x);
      }
    };
    double bestCost = std::numeric_limits<double>::infinity();
    int bestAxis = -1, bestBin = 0;
    const auto binOf = [&](int tri, int axis) {
      const double scale = AreaBins / (high[axis] - low[axis]);
      return std::min(AreaBins - 1, static_cast<int>((centres[tri][axis] - low[axis]) * scale));
    };
    for (int axis = 0; axis < 3; ++axis)
    {
      if (!(high[axis] > low[axis]))
      {
        continue;
      }
      Bin bins[AreaBins];
      for (int k = begin; k < end; ++k)
      {
        const int tri = this->Order[k];
        Bin& b = bins[binOf(tri, axis)];
        ++b.Count;
        for (int v = 0; v < 3; ++v)
        {
          b.Low = glm::min(b.Low, this->Point(tri, v));
          b.High = glm::max(b.High, this->Point(tri, v));
        }
      }
      // The cost of the second side from each bin on, then of the first side up to it.
      double after[AreaBins];
      Bin second;
      for (int i = AreaBins - 1; i > 0; --i)
      {
        second.Add(bins[i]);
        after[i] = second.Cost();
      }
      Bin first;
      for (int i = 1; i < AreaBins; ++i)
      {
        first.Add(bins[i - 1]);
        const double cost = first.Cost() + after[i];
        if (first.Count > 0 && first.Count < end - begin && cost < bestCost)
        {
          bestCost = cost;
          bestAxis = axis;
          bestBin = i;
        }
      }
    }
    if (bestAxis < 0)
    {
      return -1;
    }
    const auto second = std::partition(this->Order.begin() + begin, this->Order.begin() + end,
      [&](int tri) { return binOf(tri, bestAxis) < bestBin; });
    return static_cast<int>(second - this->Order.begin());
  }

  // Whether the line origin + t / inverse meets the box for some t in [tLow,
  // tHigh], by slabs, and the least such t: an axis the line runs along
  // (inverse infinite) gives infinite t outside the slab, and NaN on its
  // planes, which the comparisons ignore.
  static bool HitsBox(const Node& node, const dvec3& origin, const dvec3& inverse, double tLow,
    double tHigh, double& tNear)
  {
    for (int a = 0; a < 3; ++a)
    {
      const double t0 = (node.Low[a] - origin[a]) * inverse[a];
      const double t1 = (node.High[a] - origin[a]) * inverse[a];
      tLow = std::max(tLow, std::min(t0, t1));
      tHigh = std::min(tHigh, std::max(t0, t1));
    }
    tNear = tLow;
    return tLow <= tHigh;
  }

  // Triangle `tri` against the best hit so far (at bestT, or none).
  template <class Accept>
  void TestTriangle(int tri, const WalkLine<Real>& line, double tLow, Accept& accept, Hit& best,
    double& bestT) const
  {
    Hit hit;
    if (!this->HitOf(tri, line, hit))
    {
      return;
    }
    const bool nearer =
      hit.T < bestT || (hit.T == bestT && (best.Triangle < 0 || tri < best.Triangle));
    if (hit.T >= tLow && nearer && accept(tri, hit.T, hit.Entering))
    {
      best = hit;
      bestT = hit.T;
    }
  }

  // Where the line crosses triangle `tri`, if it does.
  bool HitOf(int tri, const WalkLine<Real>& line, Hit& hit) const
  {
    hit.Triangle = tri;
    if (!this->Intersect(tri, line.Line, hit.LineT, hit.Entering))
    {
      return false;
    }
    hit.T = line.RayT(hit.LineT);
    return true;
  }

  // The line as the slab tests read it. The boxes are tested against the
  // line the triangles are (in the stored precision, t from its anchor),
  // not the ray: in single precision the two differ by more than the
  // boxes' padding, and a box the ray missed could hold the triangle the
  // line crosses.
  static void SlabLine(const WalkLine<Real>& line, dvec3& origin, dvec3& inverse)
  {
    origin = dvec3(line.Line.Anchor[0], line.Line.Anchor[1], line.Line.Anchor[2]);
    inverse = 1.0 / dvec3(line.Line.Direction[0], line.Line.Direction[1], line.Line.Direction[2]);
  }

  // The watertight test of vtkHexahedralWalk, with the same side products
  // as the cells' (the triangle's vertices in the face's order, which turns
  // out of its cell unless the cell is inverted).
  bool Intersect(int tri, const vtkHexahedralWalk::Line<Real>& line, Real& t, bool& entering) const
  {
    const Mesh::BoundaryTriangleOf<Real>& b = this->Triangles[tri];
    const int crossing =
      vtkHexahedralWalk::TriangleHit(b.Points[0], b.Points[1], b.Points[2], b.PointIds, line, t);
    const int cell = b.Cell;
    const int outward =
      ((this->Cells[cell].Topology >> Mesh::InvertedBit) & 1) != 0 ? -1 : 1;
    entering = crossing == -outward;
    return crossing != 0 && std::isfinite(t);
  }

  const Mesh::BoundaryTriangleOf<Real>* Triangles = nullptr;
  const Mesh::CellOf<Real>* Cells = nullptr;
  std::vector<Node> Nodes;
  std::vector<int> Order;
  double RoundingPad = 0.0; // added to every box's padding (Build)
};

// What one ray did.
struct RayStatistics
{
  int Cells = 0;
  int Spans = 0;
  int Skipped = 0; // cells crossed without integrating
  int WithinPiece = 0; // segments integrated by IntegrateWithinPiece
  int Entries = 0;
  bool Truncated = false;
  std::vector<int>* Path = nullptr; // the cells visited, if wanted
  double SurfaceT = -1.0;            // the first iso-surface crossing, if any
  dvec3 SurfaceNormal = dvec3(0.0);  // its unit field gradient, world coordinates
  double SurfaceSlope = 0.0;         // |df/dt| there
  double SurfaceGradient = 0.0;      // |grad f| there (world)
  double ProjectedValue = 0.0;       // maximum or minimum intensity projection: the extreme
  double ProjectedT = -1.0;          // and where it is (-1: the ray met no cell)
};

// What the iso-surfaces need beyond the packed mesh: their table, the
// lighting, and the volume's matrix for positions and normals.
struct SurfaceShading
{
  IsoSurfaceTable Iso;
  SurfaceLighting Lighting;
  glm::dmat4 DataToWorld = glm::dmat4(1.0);
  glm::dmat3 NormalToWorld = glm::dmat3(1.0); // inverse transpose of the matrix's 3x3
  dvec3 Shift = dvec3(0.0);
};

// Walks one ray through the packed mesh, stored in precision Real (the
// arithmetic is double either way); `integrate(fLocal, optics, length)`
// returns the SpanResult of each span and may record more.
template <typename Real>
class RayWalker
{
public:
  Mesh::ArraysOf<Real> Arrays; // the packed mesh's
  const BoundaryHierarchy<Real>* Boundary = nullptr;
  const TransferFunctionTable* Table = nullptr;
  const SpanOptics* Pieces = nullptr; // PieceOptics of each of the table's pieces
  const SurfaceShading* Shading = nullptr; // iso-surfaces, or none
  const unsigned char* Invisible = nullptr; // per cell: crossed without integrating, or none
  bool Volume = true;                      // integrate the emission
  // Segments strictly inside one piece of the transfer function take
  // IntegrateWithinPiece; HEXRAYCAST_NO_PIECE_SHORTCUT in the environment
  // sends them through SplitSegment too, so that a test can compare the two.
  bool PieceShortcut = true;
  bool CellData = false; // the field is constant in each cell (vtkHexahedralMesh::GetCellData)
  int Projection = 0;    // +1, -1: maximum or minimum intensity projection instead of the integral
  const float* PointGradients = nullptr; // smooth surface normals: 3 per point, or none
  // ISOPARAMETRIC_FIELD: VTK's interpolation in the cells where it differs
  // from the fitted field, held by cubics within FieldTolerance (scalar units).
  bool Isoparametric = false;
  double FieldTolerance = 0.0;
  double SettledStep = 0.0; // vtkHexahedralIsoparametric::SettledStep of the tolerance
  // Per cell, how far VTK's interpolation is from the fitted field
  // (vtkHexahedralMesh::GetCellModelDifferences): the fitted cubic is kept
  // where that is within half the tolerance.
  const float* ModelDifferences = nullptr;
  double StopOpacity = 1.0; // >= 1: never stop
  int MaximumSteps = 100000;
  template <class Integrate>
  RayAccumulator Walk(const Ray& ray, double tMin, double tMax, Integrate&& integrate,
    RayStatistics& stats, std::vector<SegmentBreak>& breaks) const
  {
    RayAccumulator acc;
    const WalkLine<Real> line(ray);
    const Mesh::BoundaryTriangleOf<Real>* triangles = this->Arrays.BoundaryTriangles;
    double t = tMin;
    int steps = 0;
    int lastCell = -1;
    bool first = true;
    thread_local typename BoundaryHierarchy<Real>::HitsAhead ahead;
    ahead.Valid = false;
    while (t < tMax)
    {
      // The next boundary triangle. The first search also takes an exiting
      // one: then the ray starts inside the mesh. The later ones read the
      // hits ahead, all found in one traversal at the first of them, instead
      // of one search for each entry, with the same answers (the crushed
      // can's rays enter several times: their searches took half its frame).
      const double tFrom = t;
      typename BoundaryHierarchy<Real>::Hit hit;
      if (first)
      {
        hit = this->Boundary->FirstHit(
          line, tFrom, tMax, [](int, double, bool) { return true; });
      }
      else
      {
        if (!ahead.Valid || tFrom < ahead.From)
        {
          ahead.Collect(*this->Boundary, line, tFrom, tMax);
        }
        hit = ahead.NextEntry(triangles, tFrom, lastCell);
      }
      if (hit.Triangle < 0)
      {
        break;
      }
      // An entry is a step of the bound; a ray is truncated only where there
      // is one more to make (the GPU's count).
      if (++steps > this->MaximumSteps)
      {
        stats.Truncated = true;
        break;
      }
      int cell = triangles[hit.Triangle].Cell;
      Real tEnter = hit.LineT;
      if (first && !hit.Entering)
      {
        tEnter = line.LineT(tMin);
        cell = this->LocateBackwards(cell, line.Line, tEnter, hit.LineT, steps);
      }
      first = false;
      if (cell < 0)
      {
        t = hit.T;
        continue;
      }
      ++stats.Entries;
      t = this->WalkCells(cell, ray, line, tEnter, tMax, integrate, acc, stats, breaks, steps, lastCell);
      if (acc.Alpha() >= this->StopOpacity)
      {
        break;
      }
    }
    if (this->Projection != 0 && stats.ProjectedT >= 0.0)
    {
      dvec3 color;
      double alpha;
      ProjectedColor(this->Pieces[PieceIndex(*this->Table, stats.ProjectedValue)],
        this->Table->UnitDistance, stats.ProjectedValue, color, alpha);
      acc.Color = color;
      acc.Opacity = alpha;
    }
    return acc;
  }

private:
  // The triangle of `cell` that the line crosses (vtkHexahedralWalk::CellCrossing).
  vtkHexahedralWalk::Crossing<Real> CrossingOf(int cell, const vtkHexahedralWalk::Line<Real>& line,
    bool leaving, Real tFrom, bool ahead) const
  {
    const Mesh::CellOf<Real>& c = this->Arrays.Cells[cell];
    return vtkHexahedralWalk::CellCrossing(
      this->Arrays.Points, c.PointIds, c.Topology, line, leaving, tFrom, ahead);
  }

  int Across(int cell, int face) const
  {
    return this->Arrays.Cells[cell].Neighbors[face];
  }

  // The point gradients interpolated at the frame point q of `cell` (smooth
  // normals), data coordinates.
  dvec3 SmoothGradient(int cell, const dvec3& q) const
  {
    const Mesh::CellOf<Real>& c = this->Arrays.Cells[cell];
    double w[8];
    SmoothWeights(q, w);
    dvec3 g(0.0);
    for (int v = 0; v < 8; ++v)
    {
      const float* p = this->PointGradients + 3 * static_cast<size_t>(c.PointIds[v]);
      g += w[v] * dvec3(p[0], p[1], p[2]);
    }
    return g;
  }

  // The normal (not of unit length) of triangle `triangle` of the cell's face
  // `face`, in data coordinates, its vertices in the walk's order.
  dvec3 FaceNormal(int cell, int face, int triangle) const
  {
    const Mesh::CellOf<Real>& c = this->Arrays.Cells[cell];
    const int* v = vtkHexahedralWalk::Triangles.Vertex[face][(c.Topology >> face) & 1][triangle];
    dvec3 p[3];
    for (int j = 0; j < 3; ++j)
    {
      const Real* q = this->Arrays.Points + 3 * c.PointIds[v[j]];
      p[j] = dvec3(q[0], q[1], q[2]);
    }
    return glm::cross(p[1] - p[0], p[2] - p[0]);
  }

  // The cell that holds the line's point tStart, found by walking backwards
  // from `cell`, which the line leaves at tLeave; -1 if the walk leaves the
  // mesh first.
  int LocateBackwards(
    int cell, const vtkHexahedralWalk::Line<Real>& line, Real tStart, Real tLeave, int& steps) const
  {
    int stalled = 0; // zero-length steps back in a row
    while (cell >= 0 && steps++ < this->MaximumSteps)
    {
      const vtkHexahedralWalk::Crossing<Real> entry = this->CrossingOf(cell, line, false, tLeave, false);
      stalled = entry.T < tLeave ? 0 : stalled + 1;
      if (entry.Face < 0 || entry.T <= tStart || stalled > vtkHexahedralWalk::StallLimit)
      {
        return cell;
      }
      tLeave = entry.T;
      cell = this->Across(cell, entry.Face);
    }
    return -1;
  }

  // Walks from `cell`, entered at tEnter on the line, until the ray leaves
  // the mesh, reaches tMax or is opaque; returns the ray's t there.
  template <class Integrate>
  double WalkCells(int cell, const Ray& ray, const WalkLine<Real>& line, Real tEnter, double tMax,
    Integrate& integrate, RayAccumulator& acc, RayStatistics& stats,
    std::vector<SegmentBreak>& breaks, int& steps, int& lastCell) const
  {
    int stalled = 0; // zero-length steps in a row
    Real t = tEnter;
    IsoSurfaceTrack track; // the field is not continuous from one entry to the next
    dvec3 entryNormal(0.0); // of the triangle `cell` was entered through (cell data's surfaces)
    while (true)
    {
      lastCell = cell;
      if (stats.Path)
      {
        stats.Path->push_back(cell);
      }
      const Mesh::CellOf<Real>& c = this->Arrays.Cells[cell];
      const vtkHexahedralWalk::Crossing<Real> exit = vtkHexahedralWalk::ExitCrossing(
        this->Arrays.Points, c.PointIds, c.Topology, line.Line, t, stalled);
      if (exit.Face < 0)
      {
        // No way out (overlapping cells send the line back and forth at one
        // t): leave the mesh here; the next boundary entry goes on.
        return line.RayT(t);
      }
      const Real tExit = exit.T;
      const double t0 = line.RayT(t), t1 = std::min(line.RayT(tExit), tMax);
      ++stats.Cells;
      if (this->Projection != 0)
      {
        if (t1 > t0)
        {
          this->ProjectCell(cell, ray, t0, t1, stats);
        }
      }
      else if (t1 > t0 && this->Invisible && this->Invisible[cell] &&
        this->PassInvisibleCell(cell, ray, t0, t1, track))
      {
        ++stats.Skipped; // nothing to add, and no surface inside
      }
      else if (t1 > t0)
      {
        this->IntegrateCell(cell, ray, t0, t1, integrate, acc, stats, breaks, track, entryNormal);
        if (acc.Alpha() >= this->StopOpacity)
        {
          return t1;
        }
      }
      if (line.RayT(tExit) >= tMax)
      {
        return t1;
      }
      t = tExit;
      if (this->Shading && this->CellData)
      {
        entryNormal = this->FaceNormal(cell, exit.Face, exit.Triangle);
      }
      cell = this->Across(cell, exit.Face);
      if (cell < 0)
      {
        return line.RayT(t);
      }
      if (++steps > this->MaximumSteps) // truncated only where a cell is left to cross
      {
        stats.Truncated = true;
        return tMax;
      }
    }
  }

  // The ray in a cell's frame from t0 on.
  struct CellFrame
  {
    dvec3 Q0, DQ; // the ray's point at t0 and its direction, in the frame
  };

  // The fitted field along the ray in `cell` from t0 on, as a cubic in t - t0.
  Cubic CellCubic(int cell, const Ray& ray, double t0, CellFrame& frame) const
  {
    const Mesh::CellOf<Real>& c = this->Arrays.Cells[cell];
    const dvec3 origin(c.Origin[0], c.Origin[1], c.Origin[2]);
    double coefficients[8];
    std::copy(c.Coefficients, c.Coefficients + 8, coefficients);
    const dvec3 q0 = ToLocal(c, ray.Origin + t0 * ray.Direction - origin);
    const dvec3 dq = ToLocal(c, ray.Direction);
    frame.Q0 = q0;
    frame.DQ = dq;
    return RayCubic(coefficients, q0, dq);
  }

  // The fitted field's gradient in `cell` at the frame point q, in data
  // coordinates: the frame's matrix transposed times the frame's gradient
  // (GLM takes the elements column by column, so its columns are the
  // frame's rows).
  dvec3 FittedGradient(int cell, const dvec3& q) const
  {
    const Mesh::CellOf<Real>& c = this->Arrays.Cells[cell];
    double coefficients[8];
    std::copy(c.Coefficients, c.Coefficients + 8, coefficients);
    const glm::dmat3 toLocalTransposed(c.ToLocal[0][0], c.ToLocal[0][1], c.ToLocal[0][2],
      c.ToLocal[1][0], c.ToLocal[1][1], c.ToLocal[1][2], c.ToLocal[2][0], c.ToLocal[2][1],
      c.ToLocal[2][2]);
    return toLocalTransposed * TrilinearGradient(coefficients, q);
  }

  // A vector in the frame of cell c (its ToLocal rows times v, summed as
  // glm sums it): the library's copy of glm's product was not inlined, and
  // reading its result back whole stalled (about a tenth of a cell step).
  static dvec3 ToLocal(const Mesh::CellOf<Real>& c, const dvec3& v)
  {
    dvec3 r;
    for (int i = 0; i < 3; ++i)
    {
      r[i] = (static_cast<double>(c.ToLocal[i][0]) * v.x +
               static_cast<double>(c.ToLocal[i][1]) * v.y) +
        static_cast<double>(c.ToLocal[i][2]) * v.z;
    }
    return r;
  }

  // The fitted field of `cell` at x (shifted data coordinates): CellCubic's
  // value there, without the ray.
  double FittedValue(int cell, const dvec3& x) const
  {
    const Mesh::CellOf<Real>& c = this->Arrays.Cells[cell];
    double coefficients[8];
    std::copy(c.Coefficients, c.Coefficients + 8, coefficients);
    return EvaluateTrilinear(coefficients, ToLocal(c, x - dvec3(c.Origin[0], c.Origin[1], c.Origin[2])));
  }

  // Whether `cell` takes the isoparametric field: the model asks for it and
  // the field VTK interpolates there is further from the fitted one than
  // half the tolerance.
  bool IsIsoparametric(int cell) const
  {
    return this->Isoparametric &&
      ((this->Arrays.Cells[cell].Topology >> Mesh::IsoparametricBit) & 1) != 0 &&
      this->ModelDifferences[cell] > 0.5 * this->FieldTolerance;
  }

  // VTK's interpolation in `cell`: its stored points, and its fitted field's
  // values there (the fit is exact at the vertices).
  vtkHexahedralIsoparametric::Cell IsoparametricCell(int cell) const
  {
    const Mesh::CellOf<Real>& c = this->Arrays.Cells[cell];
    vtkHexahedralIsoparametric::Cell iso;
    for (int v = 0; v < 8; ++v)
    {
      const Real* p = this->Arrays.Points + 3 * static_cast<size_t>(c.PointIds[v]);
      iso.Points[v] = dvec3(p[0], p[1], p[2]);
      iso.Values[v] = this->FittedValue(cell, iso.Points[v]);
    }
    if (vtkHexahedralWalk::CollapsesTop(c.PointIds))
    {
      iso.Upper.z = 1.0; // a pyramid's apex (or a tetrahedron's)
    }
    else if (vtkHexahedralWalk::CollapsesEdges(c.PointIds))
    {
      iso.Upper.y = 1.0; // a wedge's collapsed edge
    }
    return iso;
  }

  // The fitted field of `cell` at x (shifted data coordinates) and its
  // derivative along `direction`.
  void FittedSample(int cell, const dvec3& x, const dvec3& direction, double& value, double& slope) const
  {
    CellFrame frame;
    const Cubic f = this->CellCubic(cell, Ray{ x, direction }, 0.0, frame);
    value = f.x;
    slope = f.y;
  }

  // The isoparametric field along a ray in one cell, sampled where
  // IsoparametricPieces fits its cubics: VTK's interpolation in the cell, or
  // in the neighbour across the face whose bilinear patch the point is
  // beyond. Each Newton inversion starts from the last parametric point
  // found in the same cell.
  class IsoparametricSampler
  {
  public:
    IsoparametricSampler(const RayWalker& walker, int cell, const vtkHexahedralIsoparametric::Cell& iso,
      const Ray& ray)
      : Walker(walker)
      , CellId(cell)
      , Iso(iso)
      , R(ray)
    {
    }

    // The face whose patch the part of the segment being made lies beyond
    // (between a kink and the segment's end), or -1.
    int PartBeyond = -1;

    // The field and its slope at t. Where Newton's method does not converge
    // (near a wedge's collapsed edge, a pyramid's apex), the cell's fitted
    // field, which is exact at its vertices.
    vtkHexahedralIsoparametric::Sample operator()(double t)
    {
      using vtkHexahedralIsoparametric::FaceBeyond;
      using vtkHexahedralIsoparametric::Locate;
      const dvec3 x = this->R.Origin + t * this->R.Direction;
      vtkHexahedralIsoparametric::Sample sample;
      const int beyondOther = this->PartBeyond >= 0 ? this->NeighborAcross(this->PartBeyond) : -1;
      if (beyondOther >= 0 && this->Walker.IsIsoparametric(beyondOther))
      {
        // Beyond the patch: the neighbour's field where it holds the point.
        this->AcrossFrom(beyondOther);
        if (Locate(this->Across, x, this->R.Direction, t, this->There, this->V,
              this->Walker.SettledStep) &&
          FaceBeyond(this->V) < 0)
        {
          vtkHexahedralIsoparametric::SampleOnTrack(
            this->Across, this->V, this->There, this->R.Direction, sample.Value, sample.Slope);
          return sample;
        }
      }
      if (!Locate(
            this->Iso, x, this->R.Direction, t, this->Here, this->U, this->Walker.SettledStep))
      {
        this->Walker.FittedSample(this->CellId, x, this->R.Direction, sample.Value, sample.Slope);
        return sample;
      }
      const int face = FaceBeyond(this->U);
      const int other = face >= 0 ? this->NeighborAcross(face) : -1;
      if (other < 0)
      {
        vtkHexahedralIsoparametric::SampleOnTrack(
          this->Iso, this->U, this->Here, this->R.Direction, sample.Value, sample.Slope);
      }
      else if (!this->Walker.IsIsoparametric(other))
      {
        // VTK's field there too
        this->Walker.FittedSample(other, x, this->R.Direction, sample.Value, sample.Slope);
      }
      else
      {
        this->AcrossFrom(other);
        // The neighbour's field where it holds the point; else this cell's,
        // extended (a point beyond two faces, near an edge).
        const bool inside =
          Locate(this->Across, x, this->R.Direction, t, this->There, this->V,
            this->Walker.SettledStep) &&
          FaceBeyond(this->V) < 0;
        vtkHexahedralIsoparametric::SampleOnTrack(inside ? this->Across : this->Iso,
          inside ? this->V : this->U, inside ? this->There : this->Here, this->R.Direction,
          sample.Value, sample.Slope);
      }
      return sample;
    }

    // Where the ray is beyond a face's bilinear patch near the segment's
    // ends (a sliver between the patch and its triangles), the field has a
    // kink where it crosses the patch: each end's cut (its t where there is
    // none) and the face crossed there (-1 where none).
    void FindKinks(double t0, double t1, double cuts[2], int kinkFace[2])
    {
      cuts[0] = t0;
      cuts[1] = t1;
      kinkFace[0] = kinkFace[1] = -1;
      const double inset = 1e-9 * (t1 - t0);
      for (int end = 0; end < 2; ++end)
      {
        const double tEnd = end == 0 ? t0 + inset : t1 - inset;
        const double tOther = end == 0 ? t1 - inset : t0 + inset;
        const int face = this->FaceBeyondAt(tEnd);
        // No crossing: not beyond the patch, or beyond it all along.
        if (face >= 0 &&
          vtkHexahedralIsoparametric::PatchCrossing(
            this->Iso, face, this->R.Origin, this->R.Direction, tEnd, tOther, cuts[end]))
        {
          kinkFace[end] = face;
        }
      }
    }

  private:
    int NeighborAcross(int face) const { return this->Walker.Arrays.Cells[this->CellId].Neighbors[face]; }

    // The face with a neighbour whose patch the ray is beyond at t, or -1.
    int FaceBeyondAt(double t)
    {
      vtkHexahedralIsoparametric::Locate(this->Iso, this->R.Origin + t * this->R.Direction,
        this->R.Direction, t, this->Here, this->U, this->Walker.SettledStep);
      const int face = vtkHexahedralIsoparametric::FaceBeyond(this->U);
      return face >= 0 && this->NeighborAcross(face) >= 0 ? face : -1;
    }

    void AcrossFrom(int other)
    {
      if (other != this->Neighbor)
      {
        this->Neighbor = other;
        this->Across = this->Walker.IsoparametricCell(other);
        this->There = vtkHexahedralIsoparametric::ParametricTrack();
      }
    }

    const RayWalker& Walker;
    const int CellId;
    const vtkHexahedralIsoparametric::Cell& Iso;
    const Ray& R;
    dvec3 U = dvec3(0.5), V = dvec3(0.5); // the last parametric points in the cell and in its neighbour
    vtkHexahedralIsoparametric::ParametricTrack Here, There;
    int Neighbor = -1;
    vtkHexahedralIsoparametric::Cell Across;
  };

  // The isoparametric field along the ray in `cell` (`iso`) over [t0, t1]
  // as cubics (IsoparametricSampler), made on either side of the kinks
  // (IsoparametricSampler::FindKinks).
  void IsoparametricPieces(int cell, const vtkHexahedralIsoparametric::Cell& iso, const Ray& ray,
    double t0, double t1, std::vector<vtkHexahedralIsoparametric::Piece>& pieces) const
  {
    IsoparametricSampler field(*this, cell, iso, ray);
    double cuts[2];
    int kinkFace[2]; // the face whose patch the ray crosses at each cut, if any
    field.FindKinks(t0, t1, cuts, kinkFace);
    pieces.clear();
    // A region shorter than 1e-6 of the segment (a kink within rounding of
    // an end) is left to its neighbour: its cubics would be ill-conditioned.
    const double shortest = 1e-6 * (t1 - t0);
    double bounds[4] = { t0, std::max(t0, std::min(cuts[0], cuts[1])), std::min(t1, std::max(cuts[0], cuts[1])), t1 };
    bounds[1] = bounds[1] - t0 < shortest ? t0 : bounds[1];
    bounds[2] = t1 - bounds[2] < shortest ? t1 : bounds[2];
    bounds[2] = bounds[2] - bounds[1] < shortest ? bounds[1] : bounds[2];
    for (int k = 0; k < 3; ++k)
    {
      if (bounds[k + 1] > bounds[k])
      {
        // The parts between an end and its kink lie beyond the kink's face.
        const bool ordered = cuts[0] <= cuts[1];
        field.PartBeyond = ordered && k == 0 && bounds[1] == cuts[0]
          ? kinkFace[0]
          : (ordered && k == 2 && bounds[2] == cuts[1] ? kinkFace[1] : -1);
        vtkHexahedralIsoparametric::MakePieces(field, bounds[k], bounds[k + 1], this->FieldTolerance, pieces);
      }
    }
  }

  // Maximum or minimum intensity projection: the extreme of the field over
  // the cell's segment, kept if it is the ray's extreme so far (the first of
  // equal values).
  void ProjectCell(int cell, const Ray& ray, double t0, double t1, RayStatistics& stats) const
  {
    const auto keep = [&](const Cubic& f, double from, double to) {
      const SegmentExtreme e = CubicExtreme(f, to - from, this->Projection > 0);
      const bool further = this->Projection > 0 ? e.Value > stats.ProjectedValue
                                                : e.Value < stats.ProjectedValue;
      if (stats.ProjectedT < 0.0 || further)
      {
        stats.ProjectedValue = e.Value;
        stats.ProjectedT = from + e.S;
      }
    };
    if (this->IsIsoparametric(cell))
    {
      thread_local std::vector<vtkHexahedralIsoparametric::Piece> pieces;
      this->IsoparametricPieces(cell, this->IsoparametricCell(cell), ray, t0, t1, pieces);
      for (const auto& piece : pieces)
      {
        keep(piece.F, piece.T0, piece.T1);
      }
      return;
    }
    CellFrame frame;
    keep(this->CellCubic(cell, ray, t0, frame), t0, t1);
  }

  // Crosses an invisible cell without integrating: always without
  // iso-surfaces; with them, unless the field jumps over one at its entry
  // face (PassSegment), and then with the surface track carried through.
  // An isoparametric cell with iso-surfaces is integrated (its pieces'
  // track is carried by the integration).
  bool PassInvisibleCell(int cell, const Ray& ray, double t0, double t1, IsoSurfaceTrack& track) const
  {
    if (!this->Shading)
    {
      return true;
    }
    if (this->IsIsoparametric(cell))
    {
      return false;
    }
    CellFrame frame;
    const Cubic f = this->CellCubic(cell, ray, t0, frame);
    return PassSegment(f, t1 - t0, this->Shading->Iso.Value, track);
  }

  // Integrates `cell` from t0 to t1: its fitted field's cubic, or the
  // isoparametric field's pieces.
  template <class Integrate>
  void IntegrateCell(int cell, const Ray& ray, double t0, double t1, Integrate& integrate,
    RayAccumulator& acc, RayStatistics& stats, std::vector<SegmentBreak>& breaks,
    IsoSurfaceTrack& track, const dvec3& entryNormal) const
  {
    if (this->IsIsoparametric(cell))
    {
      const vtkHexahedralIsoparametric::Cell iso = this->IsoparametricCell(cell);
      thread_local std::vector<vtkHexahedralIsoparametric::Piece> pieces;
      this->IsoparametricPieces(cell, iso, ray, t0, t1, pieces);
      for (const auto& piece : pieces)
      {
        CellFrame frame;
        this->CellCubic(cell, ray, piece.T0, frame);
        this->IntegrateCubic(cell, ray, piece.T0, piece.T1, piece.F, frame, &iso, integrate, acc,
          stats, breaks, track, entryNormal);
        if (acc.Alpha() >= this->StopOpacity)
        {
          return;
        }
      }
      return;
    }
    CellFrame frame;
    const Cubic f = this->CellCubic(cell, ray, t0, frame);
    this->IntegrateCubic(
      cell, ray, t0, t1, f, frame, nullptr, integrate, acc, stats, breaks, track, entryNormal);
  }

  // Integrates the field `f` (a cubic in t - t0) of `cell` from t0 to t1.
  // Its iso-surface crossings are lit with the field's gradient there (the
  // fitted field's in `frame`, or the isoparametric one's of `iso`); with
  // cell data (a constant field) they lie on the face entered through, whose
  // normal `entryNormal` is turned the way the field jumps there.
  template <class Integrate>
  void IntegrateCubic(int cell, const Ray& ray, double t0, double t1, const Cubic& f,
    const CellFrame& frame, const vtkHexahedralIsoparametric::Cell* iso, Integrate& integrate,
    RayAccumulator& acc, RayStatistics& stats, std::vector<SegmentBreak>& breaks,
    IsoSurfaceTrack& track, const dvec3& entryNormal) const
  {
    const double length = t1 - t0;
    const double jump = f.x - track.Value; // at the entry face, where the track is known
    static const std::vector<double> noSurfaces;
    const std::vector<double>& surfaces = this->Shading ? this->Shading->Iso.Value : noSurfaces;
    if (this->Volume && surfaces.empty() && this->PieceShortcut &&
      this->IntegrateWithinPiece(f, length, integrate, acc, stats))
    {
      ++stats.WithinPiece;
      return;
    }
    SplitSegment(f, length, this->Volume ? this->Table : nullptr, surfaces, track, breaks);
    double s = 0.0;
    for (const SegmentBreak& b : breaks)
    {
      if (this->Volume && b.S > s)
      {
        const SpanOptics& optics =
          this->Pieces[PieceIndex(*this->Table, EvaluateCubic(f, SpanSample(f, length, s, b.S)))];
        acc.Add(integrate(ShiftCubic(f, s), optics, b.S - s, acc));
        ++stats.Spans;
      }
      s = std::max(s, b.S);
      if (b.Surface >= 0)
      {
        const dvec3 q = frame.Q0 + s * frame.DQ;
        dvec3 gradient;
        if (this->CellData)
        {
          gradient = glm::dot(entryNormal, ray.Direction) * jump < 0.0 ? -entryNormal : entryNormal;
        }
        else if (this->PointGradients)
        {
          gradient = this->SmoothGradient(cell, q);
        }
        else if (iso)
        {
          dvec3 u(0.5);
          iso->Invert(ray.Origin + (t0 + s) * ray.Direction, u);
          gradient = iso->Gradient(u);
        }
        else
        {
          gradient = this->FittedGradient(cell, q);
        }
        this->AddSurface(b.Surface, ray, t0 + s, gradient, EvaluateCubicDerivative(f, s), acc, stats);
      }
      if (acc.Alpha() >= this->StopOpacity)
      {
        return;
      }
    }
  }

  // Integrates the field `f` from 0 to `length` where it stays strictly
  // inside one piece of the transfer function (between two adjacent nodes)
  // and no iso-surface is shown; returns false, having done nothing, where
  // it does not. There SplitSegment finds no node crossing and breaks the
  // segment only at the field's extrema, and PieceIndex picks that piece for
  // each span (its sample, the span's middle, is checked too): the same
  // spans and optics, to the bit, without the searches.
  template <class Integrate>
  bool IntegrateWithinPiece(const Cubic& f, double length, Integrate& integrate,
    RayAccumulator& acc, RayStatistics& stats) const
  {
    double ends[4] = { 0.0 };
    const int nExtrema = CubicExtrema(f, length, ends + 1);
    const int nSpans = nExtrema + 1;
    ends[nSpans] = length;
    const std::vector<double>& nodes = this->Table->Scalar;
    const int piece = PieceIndex(*this->Table, f.x);
    const double low = piece > 0 ? nodes[piece - 1] : -std::numeric_limits<double>::infinity();
    const double high = piece < this->Table->Size() ? nodes[piece] : std::numeric_limits<double>::infinity();
    const auto inside = [&](double s) {
      const double v = EvaluateCubic(f, s);
      return v > low && v < high;
    };
    for (int i = 0; i < nSpans; ++i)
    {
      if (!inside(ends[i]) || !inside(ends[i + 1]) ||
        (ends[i + 1] > ends[i] && !inside(0.5 * (ends[i] + ends[i + 1]))))
      {
        return false;
      }
    }
    const SpanOptics& optics = this->Pieces[piece];
    for (int i = 0; i < nSpans; ++i)
    {
      if (ends[i + 1] > ends[i])
      {
        acc.Add(integrate(ShiftCubic(f, ends[i]), optics, ends[i + 1] - ends[i], acc));
        ++stats.Spans;
      }
      if (acc.Alpha() >= this->StopOpacity)
      {
        break;
      }
    }
    return true;
  }

  // Composites iso-surface `iso` where the ray crosses it at t, with the
  // field's data-space `gradient` and slope df/dt there.
  void AddSurface(int iso, const Ray& ray, double t, const dvec3& gradient, double slope,
    RayAccumulator& acc, RayStatistics& stats) const
  {
    const SurfaceShading& shading = *this->Shading;
    const dvec3 direction = glm::normalize(dvec3(shading.DataToWorld * glm::dvec4(ray.Direction, 0.0)));
    const dvec3 g = shading.NormalToWorld * gradient;
    const double size = glm::length(g);
    const dvec3 normal = size > 0.0 ? g / size : -direction;
    if (stats.SurfaceT < 0.0)
    {
      stats.SurfaceT = t;
      stats.SurfaceNormal = normal;
      stats.SurfaceSlope = std::abs(slope);
      stats.SurfaceGradient = size;
    }
    const dvec3 facing = glm::dot(normal, direction) > 0.0 ? -normal : normal;
    const dvec3 position =
      dvec3(shading.DataToWorld * glm::dvec4(ray.Origin + t * ray.Direction + shading.Shift, 1.0));
    const double alpha = shading.Iso.Opacity[iso];
    const dvec3 color = ShadeSurface(shading.Iso.Color[iso], facing, -direction, position, shading.Lighting);
    acc.AddSurface(alpha * color, alpha);
  }
};
} // namespace

struct vtkHexahedralReferenceMapper::vtkInternals
{
  vtkHexahedralMesh* Mesh = nullptr; // the mapper's, shared or its own
  // The boundary's hierarchy in the precision of the mesh (the other is empty).
  std::tuple<BoundaryHierarchy<float>, BoundaryHierarchy<double>> Boundaries;
  vtkHexahedralMesh* BoundaryMesh = nullptr;
  int BoundaryPackCount = -1;
  TransferFunctionTable Table;
  std::vector<SpanOptics> Pieces; // PieceOptics of each piece of Table, made with it
  vtkMTimeType TableTime = 0;
  vtkVolumeProperty* TableProperty = nullptr;
  GaussLegendreRule Rule;
  glm::dmat4 WorldToData = glm::dmat4(1.0);
  bool Volume = true;    // the blend mode shows the emission
  bool Surfaces = false; // and the iso-surfaces
  int Projection = 0;    // or the maximum (+1) or minimum (-1) intensity projection
  bool SmoothNormals = false; // lit surfaces take the interpolated point gradients
  SurfaceShading Shading;
  std::vector<SurfaceLight> Lights; // for the next PrepareScene
  std::vector<int> LastRayPath;      // the cells of the last TraceRay
  vtkNew<vtkImageData> Image;
  std::vector<float> SceneDepth; // per ray: the opaque geometry's depth, or empty
  // The image over the scene: a float texture and the OpenGL path's composite shader.
  vtkNew<vtkTextureObject> Texture;
  vtkOpenGLQuadHelper* Composite = nullptr; // deleted with the graphics resources

  ~vtkInternals() { delete this->Composite; }

  // Per cell, 1 where the ray crosses it without integrating; and what it
  // was classified for.
  std::vector<unsigned char> Invisible;
  vtkHexahedralMesh* InvisibleMesh = nullptr;
  int InvisiblePackCount = -1;
  vtkMTimeType InvisibleTableTime = 0;
  vtkVolumeProperty* InvisibleProperty = nullptr;
  std::vector<double> InvisibleIsoValues;
  bool InvisibleVolume = true;

  template <typename Real>
  RayWalker<Real> Walker(vtkHexahedralReferenceMapper* self) const
  {
    RayWalker<Real> w;
    this->Mesh->GetArrays(w.Arrays);
    w.Boundary = &std::get<BoundaryHierarchy<Real>>(this->Boundaries);
    w.Table = &this->Table;
    w.Pieces = this->Pieces.data();
    w.Volume = this->Volume;
    static const bool pieceShortcut = std::getenv("HEXRAYCAST_NO_PIECE_SHORTCUT") == nullptr;
    w.PieceShortcut = pieceShortcut;
    w.CellData = this->Mesh->GetCellData();
    w.Projection = this->Projection;
    w.PointGradients = this->SmoothNormals ? this->Mesh->GetPointGradients() : nullptr;
    w.Isoparametric = self->GetFieldModel() == ISOPARAMETRIC_FIELD && !w.CellData;
    if (w.Isoparametric)
    {
      const bool groundTruth = self->GetIntegrationMode() == ADAPTIVE;
      w.FieldTolerance = self->GetFieldToleranceInScalarUnits(groundTruth);
      w.SettledStep =
        vtkHexahedralIsoparametric::SettledStep(self->GetFieldToleranceFraction(groundTruth));
      w.ModelDifferences = this->Mesh->GetCellModelDifferences();
      w.Isoparametric = w.ModelDifferences != nullptr;
    }
    w.Shading = this->Surfaces && this->Shading.Iso.Size() > 0 ? &this->Shading : nullptr;
    w.Invisible = this->Invisible.empty() ? nullptr : this->Invisible.data(); // none with a projection
    w.MaximumSteps = self->GetMaximumStepsPerRay();
    w.StopOpacity = self->GetIntegrationMode() == GAUSS ? self->GetEarlyTerminationOpacity() : 2.0;
    if (w.StopOpacity >= 1.0)
    {
      w.StopOpacity = 2.0; // transmittance never reaches exactly 0: never stop
    }
    return w;
  }

  // Which cells add nothing to a ray: their field range is invisible in the
  // transfer function (or the volume is not shown) and holds no iso value
  // shown. Redone only when one of those changed.
  bool ClassifyCells(vtkVolumeProperty* property, bool skip)
  {
    if (!skip)
    {
      this->Invisible.clear();
      this->InvisibleMesh = nullptr;
      return false;
    }
    const std::vector<double>& iso = this->Shading.Iso.Value;
    const std::vector<double> shown = this->Surfaces ? iso : std::vector<double>();
    if (this->InvisibleMesh == this->Mesh && this->InvisiblePackCount == this->Mesh->GetPackCount() &&
      this->InvisibleProperty == property && this->InvisibleTableTime == this->TableTime &&
      this->InvisibleIsoValues == shown && this->InvisibleVolume == this->Volume)
    {
      return false;
    }
    const vtkIdType n = this->Mesh->GetNumberOfCells();
    this->Invisible.assign(n, 0);
    const float* ranges = this->Mesh->GetCellScalarRanges();
    const bool volume = this->Volume;
    vtkHexahedralThreads::For(0, n, [&](vtkIdType begin, vtkIdType end) {
      for (vtkIdType c = begin; c < end; ++c)
      {
        this->Invisible[c] =
          IsInvisibleCell(ranges[2 * c], ranges[2 * c + 1], this->Table, volume, shown) ? 1 : 0;
      }
    });
    this->InvisibleMesh = this->Mesh;
    this->InvisiblePackCount = this->Mesh->GetPackCount();
    this->InvisibleProperty = property;
    this->InvisibleTableTime = this->TableTime;
    this->InvisibleIsoValues = shown;
    this->InvisibleVolume = this->Volume;
    return true;
  }

  Ray MakeRay(const double origin[3], const double direction[3]) const
  {
    dvec3 d(direction[0], direction[1], direction[2]);
    const double length = glm::length(d);
    d = length > 0.0 ? d / length : dvec3(0.0, 0.0, 1.0);
    const glm::dvec4 o = this->WorldToData * glm::dvec4(origin[0], origin[1], origin[2], 1.0);
    const glm::dvec4 v = this->WorldToData * glm::dvec4(d, 0.0);
    const double* shift = this->Mesh->GetShift();
    Ray ray;
    ray.Origin = dvec3(o) / o.w - dvec3(shift[0], shift[1], shift[2]);
    ray.Direction = dvec3(v);
    return ray;
  }

  // What the rays read per cell: the mesh's arrays, the boundary's hierarchy
  // and the invisible flags.
  double BytesPerCell() const
  {
    const vtkIdType cells = this->Mesh ? this->Mesh->GetNumberOfCells() : 0;
    const size_t bytes = cells > 0 ? this->Mesh->GetArrayBytes() + std::get<0>(this->Boundaries).Bytes() +
        std::get<1>(this->Boundaries).Bytes() + this->Invisible.size()
                                   : 0;
    return cells > 0 ? static_cast<double>(bytes) / cells : 0.0;
  }

  // f(walker) with the walker of the mesh's precision.
  template <class F>
  auto WithWalker(vtkHexahedralReferenceMapper* self, F&& f) const
  {
    return this->Mesh->VisitArrays([&](const auto& arrays) {
      using Real = typename std::decay_t<decltype(arrays)>::RealType;
      return f(this->Walker<Real>(self));
    });
  }

  // Integrates one ray with the mapper's mode.
  template <class Walker>
  RayAccumulator Trace(vtkHexahedralReferenceMapper* self, const Walker& walker, const Ray& ray,
    double tMin, double tMax, RayStatistics& stats, std::vector<SegmentBreak>& breaks) const
  {
    if (self->GetIntegrationMode() == ADAPTIVE)
    {
      const double perLength = self->GetTolerance() / this->Mesh->GetLength();
      return walker.Walk(
        ray, tMin, tMax,
        [&](const Cubic& f, const SpanOptics& o, double length, const RayAccumulator&) {
          return IntegrateSpanAdaptive(f, o, length, perLength * length * glm::length(ray.Direction));
        },
        stats, breaks);
    }
    return walker.Walk(
      ray, tMin, tMax,
      [&](const Cubic& f, const SpanOptics& o, double length, const RayAccumulator&) {
        return IntegrateSpanGauss(f, o, length, this->Rule);
      },
      stats, breaks);
  }
};

//------------------------------------------------------------------------------
vtkHexahedralReferenceMapper::vtkHexahedralReferenceMapper()
  : Internals(new vtkInternals)
{
  this->MaximumStepsPerRay = 100000; // steps and re-entries of the whole ray
  this->UseDoublePrecision = true;    // the ground truth
}

//------------------------------------------------------------------------------
vtkHexahedralReferenceMapper::~vtkHexahedralReferenceMapper() = default;

//------------------------------------------------------------------------------
vtkHexahedralMesh* vtkHexahedralReferenceMapper::UpdateMesh()
{
  vtkInternals& in = *this->Internals;
  in.Mesh = this->Superclass::UpdateMesh();
  if (in.BoundaryMesh != in.Mesh || in.BoundaryPackCount != in.Mesh->GetPackCount())
  {
    in.Boundaries = {};
    in.Mesh->VisitArrays([&](const auto& arrays) {
      using Real = typename std::decay_t<decltype(arrays)>::RealType;
      std::get<BoundaryHierarchy<Real>>(in.Boundaries)
        .Build(arrays.BoundaryTriangles, static_cast<int>(in.Mesh->GetNumberOfBoundaryTriangles()),
          arrays.Cells);
      return 0;
    });
    in.BoundaryMesh = in.Mesh;
    in.BoundaryPackCount = in.Mesh->GetPackCount();
  }
  return in.Mesh;
}

//------------------------------------------------------------------------------
bool vtkHexahedralReferenceMapper::PrepareScene(vtkVolume* volume)
{
  vtkInternals& in = *this->Internals;
  if (!volume || !volume->GetProperty())
  {
    vtkErrorMacro(<< "A vtkVolume with a vtkVolumeProperty is needed.");
    return false;
  }
  this->UpdateMesh();
  vtkVolumeProperty* property = volume->GetProperty();
  if (in.TableProperty != property || in.TableTime != property->GetMTime())
  {
    in.Table = MakeTransferFunctionTable(property);
    in.Pieces.clear();
    for (int piece = 0; piece <= in.Table.Size(); ++piece)
    {
      in.Pieces.push_back(PieceOptics(in.Table, piece));
    }
    in.TableProperty = property;
    in.TableTime = property->GetMTime();
  }
  if (static_cast<int>(in.Rule.Nodes.size()) != this->NumberOfGaussPoints)
  {
    in.Rule = MakeGaussLegendreRule(this->NumberOfGaussPoints);
  }
  double dataToWorld[16];
  vtkMatrix4x4::DeepCopy(dataToWorld, volume->GetMatrix());
  glm::dmat4 m;
  for (int i = 0; i < 4; ++i)
  {
    for (int j = 0; j < 4; ++j)
    {
      m[j][i] = dataToWorld[4 * i + j];
    }
  }
  in.WorldToData = glm::inverse(m);
  this->GetBlendParts(in.Volume, in.Surfaces);
  in.Projection = this->GetProjection();
  in.Shading.Iso = MakeIsoSurfaceTable(property);
  in.Shading.Lighting = MakeSurfaceLighting(property, in.Lights);
  in.SmoothNormals = in.Surfaces && in.Shading.Lighting.Shade &&
    this->SurfaceNormalMode == SMOOTH_NORMALS && !in.Mesh->GetCellData();
  in.Shading.DataToWorld = m;
  in.Shading.NormalToWorld = glm::inverse(glm::transpose(glm::dmat3(m)));
  const double* shift = in.Mesh->GetShift();
  in.Shading.Shift = dvec3(shift[0], shift[1], shift[2]);
  if (in.Mesh->GetNumberOfCells() == 0)
  {
    return false;
  }
  // (A projection reaches every cell: none is skipped.)
  this->NumberOfCellClassifications +=
    in.ClassifyCells(property, this->SkipInvisibleCells && in.Projection == 0) ? 1 : 0;
  return true;
}

//------------------------------------------------------------------------------
void vtkHexahedralReferenceMapper::IntegrateRay(vtkVolume* volume, const double origin[3],
  const double direction[3], double tMin, double tMax, double rgba[4])
{
  this->Internals->Lights = CollectLights(nullptr, direction);
  this->TraceRay(volume, origin, direction, tMin, tMax, rgba);
}

//------------------------------------------------------------------------------
void vtkHexahedralReferenceMapper::IntegrateRay(vtkRenderer* renderer, vtkVolume* volume,
  const double origin[3], const double direction[3], double tMin, double tMax, double rgba[4])
{
  this->Internals->Lights = CollectLights(renderer, direction);
  this->TraceRay(volume, origin, direction, tMin, tMax, rgba);
}

//------------------------------------------------------------------------------
void vtkHexahedralReferenceMapper::TraceRay(vtkVolume* volume, const double origin[3],
  const double direction[3], double tMin, double tMax, double rgba[4])
{
  rgba[0] = rgba[1] = rgba[2] = rgba[3] = 0.0;
  this->LastRayNumberOfCells = this->LastRayNumberOfSpans = this->LastRayNumberOfEntries = 0;
  this->LastRaySurfaceDistance = -1.0;
  this->LastRayProjectedValue = 0.0;
  this->LastRayProjectedDistance = -1.0;
  this->Internals->LastRayPath.clear();
  if (!this->PrepareScene(volume))
  {
    return;
  }
  RayStatistics stats;
  stats.Path = &this->Internals->LastRayPath;
  std::vector<SegmentBreak> breaks;
  const vtkInternals& in = *this->Internals;
  const RayAccumulator acc = in.WithWalker(this, [&](const auto& walker) {
    return in.Trace(this, walker, in.MakeRay(origin, direction), tMin, tMax, stats, breaks);
  });
  rgba[0] = acc.Color.r;
  rgba[1] = acc.Color.g;
  rgba[2] = acc.Color.b;
  rgba[3] = acc.Alpha();
  this->LastRayNumberOfCells = stats.Cells;
  this->LastRayNumberOfSpans = stats.Spans;
  this->LastRayNumberOfEntries = stats.Entries;
  this->LastRaySurfaceDistance = stats.SurfaceT;
  this->LastRayProjectedValue = stats.ProjectedValue;
  this->LastRayProjectedDistance = stats.ProjectedT;
  for (int i = 0; i < 3; ++i)
  {
    this->LastRaySurfaceNormal[i] = stats.SurfaceNormal[i];
  }
  if (stats.Truncated)
  {
    vtkWarningMacro(<< "The ray stopped at MaximumStepsPerRay (" << this->MaximumStepsPerRay
                    << ").");
  }
}

//------------------------------------------------------------------------------
void vtkHexahedralReferenceMapper::GetLastRayCells(vtkIdList* cells)
{
  if (!cells)
  {
    return;
  }
  const std::vector<int>& path = this->Internals->LastRayPath;
  cells->SetNumberOfIds(static_cast<vtkIdType>(path.size()));
  for (size_t i = 0; i < path.size(); ++i)
  {
    cells->SetId(static_cast<vtkIdType>(i), path[i]);
  }
}

//------------------------------------------------------------------------------
double vtkHexahedralReferenceMapper::ComputeGaussErrorBound(vtkVolume* volume,
  const double origin[3], const double direction[3], double tMin, double tMax)
{
  if (!this->PrepareScene(volume))
  {
    return 0.0;
  }
  vtkInternals& in = *this->Internals;
  RayStatistics stats;
  std::vector<SegmentBreak> breaks;
  double bound = 0.0;
  const int n = this->NumberOfGaussPoints;
  in.WithWalker(this, [&](auto walker) {
    walker.StopOpacity = 2.0;
    walker.Walk(
      in.MakeRay(origin, direction), tMin, tMax,
      [&](const Cubic& f, const SpanOptics& o, double length, const RayAccumulator& acc) {
        const dvec3 b = GaussErrorBound(f, o, length, n);
        bound += acc.Transmittance() * std::max(b.x, std::max(b.y, b.z));
        return IntegrateSpanGauss(f, o, length, in.Rule);
      },
      stats, breaks);
    return 0;
  });
  return bound;
}

//------------------------------------------------------------------------------
void vtkHexahedralReferenceMapper::RenderImage(
  vtkVolume* volume, vtkCamera* camera, int width, int height, vtkImageData* output)
{
  if (!output || !camera || width <= 0 || height <= 0)
  {
    vtkErrorMacro(<< "RenderImage needs a camera, an output image and a positive size.");
    return;
  }
  double direction[3];
  camera->GetDirectionOfProjection(direction);
  this->Internals->Lights = CollectLights(nullptr, direction);
  this->RenderRays(
    volume, camera, width, height, static_cast<double>(width) / height, nullptr, output);
}

//------------------------------------------------------------------------------
void vtkHexahedralReferenceMapper::RenderImage(
  vtkRenderer* renderer, vtkVolume* volume, vtkImageData* output)
{
  if (!renderer || !renderer->GetActiveCamera() || !output)
  {
    vtkErrorMacro(<< "RenderImage needs a renderer with a camera and an output image.");
    return;
  }
  double direction[3];
  renderer->GetActiveCamera()->GetDirectionOfProjection(direction);
  this->Internals->Lights = CollectLights(renderer, direction);
  int* size = renderer->GetSize();
  if (size[0] > 0 && size[1] > 0)
  {
    this->RenderRays(volume, renderer->GetActiveCamera(), size[0], size[1],
      static_cast<double>(size[0]) / size[1], nullptr, output);
  }
}

namespace
{
// The output arrays of RenderRays, named and sized.
vtkDoubleArray* AddRayArray(vtkImageData* output, const char* name, int components, vtkIdType n)
{
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->SetNumberOfComponents(components);
  a->SetNumberOfTuples(n);
  output->GetPointData()->AddArray(a);
  return a;
}

// RenderRays' image: a tuple a ray in each array. RGBA (the scalars) and
// Cells always; the first iso-surface's depth, normal, slope and gradient
// with surfaces; the projected value and its depth with a projection.
struct RayImage
{
  double* Pixels = nullptr;
  int* Cells = nullptr;
  vtkDoubleArray* SurfaceDepth = nullptr;
  vtkDoubleArray* SurfaceNormal = nullptr;
  vtkDoubleArray* SurfaceSlope = nullptr;
  vtkDoubleArray* SurfaceGradient = nullptr;
  vtkDoubleArray* ProjectedScalar = nullptr;
  vtkDoubleArray* ProjectedDepth = nullptr;

  RayImage(vtkImageData* output, int width, int height)
  {
    const vtkIdType n = static_cast<vtkIdType>(width) * height;
    output->SetDimensions(width, height, 1);
    output->GetPointData()->Initialize();
    vtkDoubleArray* rgba = AddRayArray(output, "RGBA", 4, n);
    rgba->Fill(0.0);
    output->GetPointData()->SetScalars(rgba);
    this->Pixels = rgba->GetPointer(0);
    vtkNew<vtkIntArray> cells;
    cells->SetName("Cells");
    cells->SetNumberOfTuples(n);
    cells->Fill(0);
    output->GetPointData()->AddArray(cells);
    this->Cells = cells->GetPointer(0);
  }

  void AddSurfaceArrays(vtkImageData* output, vtkIdType n)
  {
    this->SurfaceDepth = AddRayArray(output, "SurfaceDepth", 1, n);
    this->SurfaceNormal = AddRayArray(output, "SurfaceNormal", 3, n);
    this->SurfaceSlope = AddRayArray(output, "SurfaceSlope", 1, n);
    this->SurfaceGradient = AddRayArray(output, "SurfaceGradient", 1, n);
  }

  void AddProjectionArrays(vtkImageData* output, vtkIdType n)
  {
    this->ProjectedScalar = AddRayArray(output, "ProjectedScalar", 1, n);
    this->ProjectedDepth = AddRayArray(output, "ProjectedDepth", 1, n);
  }

  void Store(vtkIdType id, const RayAccumulator& acc, const RayStatistics& stats)
  {
    double* pixel = this->Pixels + 4 * id;
    pixel[0] = acc.Color.r;
    pixel[1] = acc.Color.g;
    pixel[2] = acc.Color.b;
    pixel[3] = acc.Alpha();
    this->Cells[id] = stats.Cells;
    if (this->SurfaceDepth)
    {
      this->SurfaceDepth->SetValue(id, stats.SurfaceT);
      this->SurfaceSlope->SetValue(id, stats.SurfaceSlope);
      this->SurfaceGradient->SetValue(id, stats.SurfaceGradient);
      this->SurfaceNormal->SetTypedTuple(id, &stats.SurfaceNormal.x);
    }
    if (this->ProjectedScalar)
    {
      this->ProjectedScalar->SetValue(id, stats.ProjectedValue);
      this->ProjectedDepth->SetValue(id, stats.ProjectedT);
    }
  }
};

// The counts RenderRays reports, summed by each thread over its rays and
// then added up.
struct RayTotals
{
  vtkIdType Truncated = 0, Steps = 0, Skipped = 0, WithinPiece = 0;

  void Add(const RayStatistics& stats)
  {
    this->Truncated += stats.Truncated ? 1 : 0;
    this->Steps += stats.Cells;
    this->Skipped += stats.Skipped;
    this->WithinPiece += stats.WithinPiece;
  }

  void Add(const RayTotals& other)
  {
    this->Truncated += other.Truncated;
    this->Steps += other.Steps;
    this->Skipped += other.Skipped;
    this->WithinPiece += other.WithinPiece;
  }
};

// The ray of pixel (x, y): from its centre on the near plane to the far
// plane, or to the opaque geometry's depth (`depth`, if given, where it is
// nearer), through ndcToWorld (the inverse of the camera's world-to-NDC
// matrix). Returns the length of `direction` (origin to end).
double PixelRay(const double ndcToWorld[16], int x, int y, int width, int height,
  const float* depth, double origin[3], double direction[3])
{
  const vtkIdType id = static_cast<vtkIdType>(y) * width + x;
  double nearPoint[4] = { 2.0 * (x + 0.5) / width - 1.0, 2.0 * (y + 0.5) / height - 1.0, -1.0,
    1.0 };
  double farPoint[4] = { nearPoint[0], nearPoint[1], 1.0, 1.0 };
  // Opaque geometry in front of the far plane ends the ray there.
  if (depth && depth[id] < 1.0f)
  {
    farPoint[2] = 2.0 * depth[id] - 1.0;
  }
  vtkMatrix4x4::MultiplyPoint(ndcToWorld, nearPoint, nearPoint);
  vtkMatrix4x4::MultiplyPoint(ndcToWorld, farPoint, farPoint);
  for (int i = 0; i < 3; ++i)
  {
    origin[i] = nearPoint[i] / nearPoint[3];
    direction[i] = farPoint[i] / farPoint[3] - origin[i];
  }
  return std::sqrt(
    direction[0] * direction[0] + direction[1] * direction[1] + direction[2] * direction[2]);
}

// The pixels whose rays can meet the box low-high (data coordinates, the
// volume's matrix dataToWorld, the camera's world-to-NDC matrix
// worldToNdc): x0 <= x < x1, y0 <= y < y1 in `range`, the box's corners
// projected and widened by a pixel. False if a corner is not in front of
// the camera (then any pixel's ray may).
bool PixelRange(const dvec3& low, const dvec3& high, vtkMatrix4x4* dataToWorld,
  vtkMatrix4x4* worldToNdc, int width, int height, int range[4])
{
  double ndcLow[2] = { std::numeric_limits<double>::max(), std::numeric_limits<double>::max() };
  double ndcHigh[2] = { std::numeric_limits<double>::lowest(),
    std::numeric_limits<double>::lowest() };
  for (int corner = 0; corner < 8; ++corner)
  {
    double p[4] = { corner & 1 ? high.x : low.x, corner & 2 ? high.y : low.y,
      corner & 4 ? high.z : low.z, 1.0 };
    dataToWorld->MultiplyPoint(p, p);
    worldToNdc->MultiplyPoint(p, p);
    if (!(p[3] > 0.0))
    {
      return false;
    }
    for (int i = 0; i < 2; ++i)
    {
      ndcLow[i] = std::min(ndcLow[i], p[i] / p[3]);
      ndcHigh[i] = std::max(ndcHigh[i], p[i] / p[3]);
    }
  }
  // Pixel x's centre is at NDC 2 (x + 1/2) / width - 1.
  const int size[2] = { width, height };
  for (int i = 0; i < 2; ++i)
  {
    const double first = std::floor((ndcLow[i] + 1.0) / 2.0 * size[i] - 0.5) - 1.0;
    const double last = std::ceil((ndcHigh[i] + 1.0) / 2.0 * size[i] - 0.5) + 1.0;
    const double end = static_cast<double>(size[i]);
    range[i] = static_cast<int>(std::max(0.0, std::min(first, end)));
    range[2 + i] = static_cast<int>(std::max(0.0, std::min(last + 1.0, end)));
  }
  return true;
}

// The pixels whose rays can meet the mesh, in blocks of 4 x 4: those that
// the screen rectangles (PixelRange) of the boundary hierarchy's boxes at
// one depth touch, or all of them where a box is not in front of the camera.
class ScreenCoverage
{
public:
  ScreenCoverage(int width, int height)
    : Columns((width + 3) / 4)
    , Blocks(static_cast<size_t>(Columns) * ((height + 3) / 4), 0)
  {
  }

  template <class Boundary>
  void AddBoundary(const Boundary& boundary, const double shift[3], vtkMatrix4x4* dataToWorld,
    vtkMatrix4x4* worldToNdc, int width, int height)
  {
    const dvec3 toData(shift[0], shift[1], shift[2]);
    bool all = false;
    boundary.ForEachBox(BoxDepth, [&](const dvec3& low, const dvec3& high) {
      int range[4];
      if (all ||
        !PixelRange(low + toData, high + toData, dataToWorld, worldToNdc, width, height, range))
      {
        all = true;
        return;
      }
      for (int by = range[1] / 4; by < (range[3] + 3) / 4; ++by)
      {
        std::fill_n(this->Blocks.begin() + by * this->Columns + range[0] / 4,
          (range[2] + 3) / 4 - range[0] / 4, static_cast<unsigned char>(1));
      }
    });
    if (all)
    {
      std::fill(this->Blocks.begin(), this->Blocks.end(), static_cast<unsigned char>(1));
    }
  }

  bool Covers(int x, int y) const { return this->Blocks[(y / 4) * this->Columns + x / 4] != 0; }

private:
  static constexpr int BoxDepth = 10; // up to 1,024 boxes
  int Columns;
  std::vector<unsigned char> Blocks;
};

// f(x0, y0, x1, y1) for square tiles of the image, in parallel: neighbouring
// rays cross the same cells, which then stay in the core's cache. Each tile
// is a task of its own: the tiles' costs differ by far (the mesh covers part
// of the image), and the backend's 4 tasks a thread left a thread idle.
template <class F>
void ForEachTile(int width, int height, F&& f)
{
  const int tile = 16;
  const int tilesX = (width + tile - 1) / tile, tilesY = (height + tile - 1) / tile;
  vtkHexahedralThreads::For(0, static_cast<vtkIdType>(tilesX) * tilesY, 1,
    [&](vtkIdType begin, vtkIdType end) {
      for (vtkIdType k = begin; k < end; ++k)
      {
        const int x0 = static_cast<int>(k % tilesX) * tile;
        const int y0 = static_cast<int>(k / tilesX) * tile;
        f(x0, y0, std::min(x0 + tile, width), std::min(y0 + tile, height));
      }
    });
}
}

//------------------------------------------------------------------------------
void vtkHexahedralReferenceMapper::RenderRays(vtkVolume* volume, vtkCamera* camera, int width,
  int height, double aspect, const float* depth, vtkImageData* output)
{
  const vtkIdType n = static_cast<vtkIdType>(width) * height;
  RayImage image(output, width, height);
  this->NumberOfTruncatedRays = this->NumberOfCellSteps = this->NumberOfSkippedCells = 0;
  this->NumberOfSegmentsWithinPiece = 0;
  if (!this->PrepareScene(volume))
  {
    return;
  }
  const vtkInternals& in = *this->Internals;
  if (in.Surfaces)
  {
    image.AddSurfaceArrays(output, n);
  }
  if (in.Projection != 0)
  {
    image.AddProjectionArrays(output, n);
  }
  // Pixel centres between the near and far planes, through the inverse of
  // the camera's world-to-NDC matrix.
  vtkMatrix4x4* projection = camera->GetCompositeProjectionTransformMatrix(aspect, -1.0, 1.0);
  double ndcToWorld[16];
  vtkMatrix4x4::Invert(*projection->Element, ndcToWorld);
  // Rays that miss every box of the boundary on the screen meet nothing:
  // they are not cast, and keep what a ray that meets nothing gives.
  ScreenCoverage coverage(width, height);
  RayTotals totals;
  std::mutex totalsMutex;
  in.WithWalker(this, [&](const auto& walker) {
    coverage.AddBoundary(
      *walker.Boundary, in.Mesh->GetShift(), volume->GetMatrix(), projection, width, height);
    ForEachTile(width, height, [&](int x0, int y0, int x1, int y1) {
      std::vector<SegmentBreak> breaks;
      RayTotals tileTotals;
      for (int y = y0; y < y1; ++y)
      {
        for (int x = x0; x < x1; ++x)
        {
          RayStatistics stats;
          RayAccumulator acc;
          if (coverage.Covers(x, y))
          {
            double origin[3], direction[3];
            const double length =
              PixelRay(ndcToWorld, x, y, width, height, depth, origin, direction);
            acc = in.Trace(this, walker, in.MakeRay(origin, direction), 0.0, length, stats, breaks);
          }
          image.Store(static_cast<vtkIdType>(y) * width + x, acc, stats);
          tileTotals.Add(stats);
        }
      }
      const std::lock_guard<std::mutex> lock(totalsMutex);
      totals.Add(tileTotals);
    });
    return 0;
  });
  this->NumberOfTruncatedRays = totals.Truncated;
  this->NumberOfCellSteps = totals.Steps;
  this->NumberOfSkippedCells = totals.Skipped;
  this->NumberOfSegmentsWithinPiece = totals.WithinPiece;
  if (this->NumberOfTruncatedRays)
  {
    vtkWarningMacro(<< this->NumberOfTruncatedRays << " rays stopped at MaximumStepsPerRay ("
                    << this->MaximumStepsPerRay << ").");
  }
}

//------------------------------------------------------------------------------
// The CPU path, VTK's ray-cast mapper's stages: the frame's sample distance,
// the scene's depth, the rays, the float capture, and the image over the scene.
void vtkHexahedralReferenceMapper::Render(vtkRenderer* renderer, vtkVolume* volume)
{
  vtkInternals& in = *this->Internals;
  int width, height, x0, y0;
  renderer->GetTiledSizeAndOrigin(&width, &height, &x0, &y0);
  if (width <= 0 || height <= 0 || !renderer->GetActiveCamera())
  {
    return;
  }
  const float distance = this->BeginFrame(renderer, volume);
  const int rayWidth = std::max(1, static_cast<int>(width / distance));
  const int rayHeight = std::max(1, static_cast<int>(height / distance));

  in.SceneDepth = this->ReadSceneDepth(renderer, rayWidth, rayHeight);
  double direction[3];
  renderer->GetActiveCamera()->GetDirectionOfProjection(direction);
  in.Lights = CollectLights(renderer, direction);
  this->RenderRays(volume, renderer->GetActiveCamera(), rayWidth, rayHeight,
    renderer->GetTiledAspectRatio(), in.SceneDepth.empty() ? nullptr : in.SceneDepth.data(),
    in.Image);
  this->CaptureFloatRays();
  this->DisplayImage(renderer, volume);
  this->LastBytesPerCell = in.BytesPerCell();
  this->EndFrame(static_cast<vtkIdType>(rayWidth) * rayHeight, this->NumberOfCellSteps,
    this->NumberOfSkippedCells);
}

//------------------------------------------------------------------------------
// The depth of the opaque geometry drawn so far (none: an empty vector), one
// value per ray of a width x height image over the renderer's tile.
std::vector<float> vtkHexahedralReferenceMapper::ReadSceneDepth(
  vtkRenderer* renderer, int width, int height)
{
  std::vector<float> depth;
  vtkRenderWindow* window = renderer->GetRenderWindow();
  if (!window || renderer->GetNumberOfPropsRendered() == 0)
  {
    return depth;
  }
  int tileWidth, tileHeight, x0, y0;
  renderer->GetTiledSizeAndOrigin(&tileWidth, &tileHeight, &x0, &y0);
  std::vector<float> zbuffer(static_cast<size_t>(tileWidth) * tileHeight, 1.0f);
  window->GetZbufferData(x0, y0, x0 + tileWidth - 1, y0 + tileHeight - 1, zbuffer.data());
  depth.resize(static_cast<size_t>(width) * height);
  for (int y = 0; y < height; ++y)
  {
    // The window pixel under the ray's centre.
    const int py = std::min(tileHeight - 1, static_cast<int>((y + 0.5) * tileHeight / height));
    for (int x = 0; x < width; ++x)
    {
      const int px = std::min(tileWidth - 1, static_cast<int>((x + 0.5) * tileWidth / width));
      depth[static_cast<size_t>(y) * width + x] = zbuffer[static_cast<size_t>(py) * tileWidth + px];
    }
  }
  return depth;
}

//------------------------------------------------------------------------------
// FloatImage from the last rays, as the OpenGL path keeps it: float RGBA and,
// with iso-surfaces, SurfaceDepth (double) and SurfaceNormal (float); with a
// projection, ProjectedScalar (float) and ProjectedDepth (double).
void vtkHexahedralReferenceMapper::CaptureFloatRays()
{
  if (!this->CaptureFloatImage)
  {
    return;
  }
  vtkImageData* image = this->Internals->Image;
  this->FloatImage->Initialize();
  this->FloatImage->SetDimensions(image->GetDimensions());
  vtkPointData* rays = image->GetPointData();
  vtkPointData* captured = this->FloatImage->GetPointData();
  // A copy of the rays' array `name` (double, RenderRays), of the type
  // (VTK_FLOAT, VTK_DOUBLE) the OpenGL path keeps it in: converted value by
  // value on its raw memory (DeepCopy across types goes tuple by tuple: 50 ms
  // a frame at 512^2).
  const auto capture = [rays, captured](const char* name, int type) {
    vtkDoubleArray* source = vtkDoubleArray::SafeDownCast(rays->GetArray(name));
    auto array = vtkSmartPointer<vtkDataArray>::Take(vtkDataArray::CreateDataArray(type));
    if (type == VTK_FLOAT)
    {
      const double* values = source->GetPointer(0);
      const vtkIdType n = source->GetNumberOfValues();
      vtkFloatArray* copy = vtkFloatArray::SafeDownCast(array);
      copy->SetNumberOfComponents(source->GetNumberOfComponents());
      copy->SetNumberOfTuples(source->GetNumberOfTuples());
      std::copy(values, values + n, copy->GetPointer(0));
    }
    else
    {
      array->DeepCopy(source);
    }
    array->SetName(name);
    captured->AddArray(array);
  };
  capture("RGBA", VTK_FLOAT);
  captured->SetActiveScalars("RGBA");
  if (rays->GetArray("SurfaceDepth"))
  {
    capture("SurfaceDepth", VTK_DOUBLE);
    capture("SurfaceNormal", VTK_FLOAT);
  }
  if (rays->GetArray("ProjectedScalar"))
  {
    capture("ProjectedScalar", VTK_FLOAT);
    capture("ProjectedDepth", VTK_DOUBLE);
  }
}

//------------------------------------------------------------------------------
// The rays' image over the scene, premultiplied, stretched over the
// renderer's tile (bilinearly where fewer rays than pixels were cast), with
// the OpenGL path's composite shader: a float texture, so that each pixel
// gets its ray's value, rounded only by the window's own format. The rays
// stopped at the opaque geometry: no depth test, no depth written.
void vtkHexahedralReferenceMapper::DisplayImage(vtkRenderer* renderer, vtkVolume*)
{
  vtkInternals& in = *this->Internals;
  vtkOpenGLRenderWindow* window = vtkOpenGLRenderWindow::SafeDownCast(renderer->GetRenderWindow());
  vtkDoubleArray* rgba = vtkDoubleArray::SafeDownCast(in.Image->GetPointData()->GetArray("RGBA"));
  if (!window || !rgba || rgba->GetNumberOfTuples() == 0)
  {
    return;
  }
  const int* dimensions = in.Image->GetDimensions();
  std::vector<float> texels(rgba->GetPointer(0), rgba->GetPointer(0) + 4 * rgba->GetNumberOfTuples());
  in.Texture->SetContext(window);
  in.Texture->SetWrapS(vtkTextureObject::ClampToEdge);
  in.Texture->SetWrapT(vtkTextureObject::ClampToEdge);
  in.Texture->Create2DFromRaw(dimensions[0], dimensions[1], 4, VTK_FLOAT, texels.data());

  vtkHexahedralImageComposite::Draw(window, renderer, in.Texture, in.Composite);
}

//------------------------------------------------------------------------------
void vtkHexahedralReferenceMapper::ReleaseGraphicsResources(vtkWindow* window)
{
  vtkInternals& in = *this->Internals;
  in.Texture->ReleaseGraphicsResources(window);
  if (in.Composite)
  {
    in.Composite->ReleaseGraphicsResources(window);
    delete in.Composite;
    in.Composite = nullptr;
  }
}

//------------------------------------------------------------------------------
void vtkHexahedralReferenceMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "IntegrationMode: " << (this->IntegrationMode == GAUSS ? "GAUSS" : "ADAPTIVE")
     << "\n";
  os << indent << "Tolerance: " << this->Tolerance << "\n";
  os << indent << "NumberOfTruncatedRays: " << this->NumberOfTruncatedRays << "\n";
  os << indent << "NumberOfCellSteps: " << this->NumberOfCellSteps << "\n";
  os << indent << "NumberOfSkippedCells: " << this->NumberOfSkippedCells << "\n";
  os << indent << "NumberOfSegmentsWithinPiece: " << this->NumberOfSegmentsWithinPiece << "\n";
  os << indent << "NumberOfCellClassifications: " << this->NumberOfCellClassifications << "\n";
}
