// SPDX-License-Identifier: BSD-3-Clause
//
// The walk's exit test, watertight by construction: the GLSL twin of
// vtkHexahedralWalk.h, which explains the method. Its constants
// (HRC_NUMBER_OF_EDGES, HRC_INVERTED_BIT, HRC_STALL_LIMIT) and its edges and
// triangles, written out with constant indices (HRC_CELL_SIDES,
// HRC_CELL_TRIANGLES), come from vtkHexahedralWalk::TablesGLSL. The
// includer defines
//   hrc_vec3 hrcMeshPoint(int i)
// the position of packed point i, and HRC_LOOP_TICK, a statement each loop
// iteration runs (the ray-cast shader's loop budget). Every product is `precise`, so that no
// multiply and add are fused: every cell computes a shared edge's side from
// the same operands with the same roundings, as the C++ twin does.

#if __VERSION__ >= 400 || defined(GL_ARB_gpu_shader5)
#define HRC_PRECISE precise
#else
#define HRC_PRECISE
#endif

struct hrcLine
{
  hrc_vec3 Anchor;    // shifted data coordinates, near the mesh's centre
  hrc_vec3 Direction; // the ray's direction (t is the ray's parameter)
  // The position across the ray, x = dot(RowX, u) and y = dot(RowY, u): the
  // direction's largest component is z, and the shear takes the direction to z.
  hrc_vec3 RowX;
  hrc_vec3 RowY;
};

// The line through `anchor` along `direction`, with its frame.
hrcLine hrcLineThrough(hrc_vec3 anchor, hrc_vec3 direction)
{
  hrcLine line;
  line.Anchor = anchor;
  line.Direction = direction;
  hrc_vec3 d = direction;
  int z = abs(d.x) >= abs(d.y) ? 0 : 1;
  z = abs(d.z) > abs(d[z]) ? 2 : z;
  int x = (z + 1) % 3, y = (z + 2) % 3;
  if (d[z] < 0.0)
  {
    int swapped = x;
    x = y;
    y = swapped;
  }
  hrc_vec2 shear = d[z] != 0.0 ? hrc_vec2(d[x] / d[z], d[y] / d[z]) : hrc_vec2(0.0);
  line.RowX = hrc_vec3(0.0);
  line.RowY = hrc_vec3(0.0);
  line.RowX[x] = 1.0;
  line.RowX[z] = -shear.x;
  line.RowY[y] = 1.0;
  line.RowY[z] = -shear.y;
  return line;
}

// The line of the ray o + t d, and the ray's t at the line's anchor.
hrcLine hrcMakeLine(hrc_vec3 origin, hrc_vec3 direction, out hrc_real anchorT)
{
  hrc_real dd = dot(direction, direction);
  anchorT = dd > 0.0 ? -dot(origin, direction) / dd : hrc_real(0.0);
  return hrcLineThrough(origin + anchorT * direction, direction);
}

// A point as the side products see it: u = p - anchor, and (x, y) its
// position in the plane across the ray.
struct hrcPointOffset
{
  hrc_vec3 U;
  hrc_vec2 P;
};

hrcPointOffset hrcOffsetPoint(hrc_vec3 p, hrcLine line)
{
  hrcPointOffset o;
  HRC_PRECISE hrc_vec3 u = p - line.Anchor;
  // One product is rounded (the shear's), the others are by 1 and 0: as
  // u[x] - Shear[0] u[z] in the C++ twin, without indexing u by a variable.
  HRC_PRECISE hrc_real x = (u.x * line.RowX.x + u.y * line.RowX.y) + u.z * line.RowX.z;
  HRC_PRECISE hrc_real y = (u.x * line.RowY.x + u.y * line.RowY.y) + u.z * line.RowY.z;
  o.U = u;
  o.P = hrc_vec2(x, y);
  return o;
}

// a b - c d with its sign exact, as vtkHexahedralWalk::ExactSignCross: from
// floats in double (HRC_EXACT_SIDES: the products are exact), from doubles
// redone with fused multiply-adds where the plain result is within rounding.
#if defined(HRC_DOUBLE_PRECISION)
#define hrc_exact double
hrc_exact hrcExactSignCross(double a, double b, double c, double d)
{
  HRC_PRECISE double ab = a * b;
  HRC_PRECISE double cd = c * d;
  HRC_PRECISE double plain = ab - cd;
  if (abs(plain) > 4.0 * HRC_EPSILON * (abs(ab) + abs(cd)))
  {
    return plain;
  }
  HRC_PRECISE double e = fma(-c, d, cd);
  HRC_PRECISE double f = fma(a, b, -cd);
  return f + e;
}
#elif defined(HRC_EXACT_SIDES)
#define hrc_exact double
hrc_exact hrcExactSignCross(float a, float b, float c, float d)
{
  HRC_PRECISE double r = double(a) * double(b) - double(c) * double(d);
  return r;
}
#else
#define hrc_exact float
hrc_exact hrcExactSignCross(float a, float b, float c, float d)
{
  HRC_PRECISE float r = a * b - c * d;
  return r;
}
#endif

// The side of the edge from a to b (point indices ia, ib) in that direction,
// and its sign after ties (0 if collapsed or along the ray), exact for the
// points' planar positions (with HRC_EXACT_SIDES in single precision), so
// exactly reversed with the edge.
hrc_real hrcEdgeSide(int ia, int ib, hrcPointOffset a, hrcPointOffset b, out int sign)
{
  if (ia == ib)
  {
    sign = 0;
    return hrc_real(0.0);
  }
  HRC_PRECISE hrc_exact side = hrcExactSignCross(a.P.x, b.P.y, a.P.y, b.P.x);
  if (side != 0.0)
  {
    sign = side > 0.0 ? 1 : -1;
  }
  else if (a.P.y != b.P.y)
  {
    sign = a.P.y > b.P.y ? 1 : -1; // the line moved by (e, e^2) across it
  }
  else
  {
    sign = b.P.x > a.P.x ? 1 : (b.P.x < a.P.x ? -1 : 0);
  }
  return hrc_real(side);
}

// t along the line (from its anchor) where it crosses the plane of the
// triangle with vertex offsets a, b, c and edge sides ab, bc, ca.
hrc_real hrcCrossingT(hrcPointOffset a, hrcPointOffset b, hrcPointOffset c, hrc_real ab,
  hrc_real bc, hrc_real ca, hrcLine line)
{
  hrc_vec3 d = line.Direction;
  HRC_PRECISE hrc_real weight = (ab + bc) + ca;
  HRC_PRECISE hrc_real along = hrc_real(0.0);
  for (int i = 0; i < 3; ++i)
  {
    along += ((bc * a.U[i] + ca * b.U[i]) + ab * c.U[i]) * d[i];
  }
  HRC_PRECISE hrc_real dd = (d.x * d.x + d.y * d.y) + d.z * d.z;
  return along / (weight * dd);
}

// Where the line crosses a cell's surface: local face (-1 if none), its
// triangle, t along the line.
struct hrcCrossing
{
  int Face;
  int Triangle;
  hrc_real T;
};

// Where the walk crosses a cell's near miss: vtkHexahedralWalk::NearMissT.
hrc_real hrcNearMissT(hrcPointOffset offsets[8], hrc_real t, hrc_real tFrom, bool leaving)
{
  hrc_vec3 low = offsets[0].U, high = offsets[0].U;
  for (int v = 1; v < 8; ++v)
  {
    low = hrc_vec3(offsets[v].U.x < low.x ? offsets[v].U.x : low.x,
      offsets[v].U.y < low.y ? offsets[v].U.y : low.y, offsets[v].U.z < low.z ? offsets[v].U.z : low.z);
    high = hrc_vec3(offsets[v].U.x > high.x ? offsets[v].U.x : high.x,
      offsets[v].U.y > high.y ? offsets[v].U.y : high.y, offsets[v].U.z > high.z ? offsets[v].U.z : high.z);
  }
  HRC_PRECISE hrc_real extent = ((high.x - low.x) + (high.y - low.y)) + (high.z - low.z);
  if (!leaving)
  {
    return !(t < tFrom) ? tFrom : (t > tFrom - extent ? t : tFrom - extent);
  }
  return !(t > tFrom) ? tFrom : (t < tFrom + extent ? t : tFrom + extent);
}

// One triangle of hrcCellCrossing (the edges it goes along forwards and
// backwards as bits, its oriented edge sides, its vertices): kept as the
// crossing asked for if the line crosses it (its forward edges have the sign
// wanted, its backward edges the other) and it is nearer; or, in the
// near-miss pass, kept if none of its edges lacks a sign and the line misses
// it by less.
void hrcConsiderTriangle(int f, int k, uint forward, uint backward, hrc_real ab, hrc_real bc,
  hrc_real ca, hrcPointOffset a, hrcPointOffset b, hrcPointOffset c, uint withWanted,
  uint withOther, int wanted, bool leaving, hrc_real tFrom, bool ahead, hrcLine line,
  bool nearMissPass, inout hrcCrossing best, inout hrcCrossing other, inout hrc_real nearMissGap)
{
  uint edges = forward | backward;
  bool crossed = ((withWanted & forward) | (withOther & backward)) == edges;
  if (nearMissPass)
  {
    // How far the line passes outside it, in side units.
    hrc_real w = hrc_real(wanted);
    HRC_PRECISE hrc_real gap = -min(min(w * ab, w * bc), w * ca);
    if (((withWanted | withOther) & edges) == edges && (best.Face < 0 || gap < nearMissGap))
    {
      best = hrcCrossing(f, k, hrcCrossingT(a, b, c, ab, bc, ca, line));
      nearMissGap = gap;
    }
    return;
  }
  if (!crossed)
  {
    return;
  }
  hrc_real t = hrcCrossingT(a, b, c, ab, bc, ca, line);
  bool inOrder = leaving ? (ahead ? t > tFrom : t >= tFrom) : t <= tFrom;
  hrcCrossing kept = inOrder ? best : other;
  bool nearer = leaving == inOrder ? t < kept.T : t > kept.T;
  if (kept.Face < 0 || nearer)
  {
    kept = hrcCrossing(f, k, t);
    if (inOrder)
    {
      best = kept;
    }
    else
    {
      other = kept;
    }
  }
}

// The triangle of a cell (packed point indices `ids`, topology bits) that
// the line crosses outwards (`leaving`) or inwards, chosen as
// vtkHexahedralWalk::CellCrossing does. The edges and triangles are written
// out by vtkHexahedralWalk::TablesGLSL (HRC_CELL_SIDES, HRC_CELL_TRIANGLES)
// with constant indices, so that no local array is indexed by a variable.
hrcCrossing hrcCellCrossing(int ids[8], int topology, hrcLine line, bool leaving, hrc_real tFrom,
  bool ahead)
{
  hrcPointOffset offsets[8];
  for (int v = 0; v < 8; ++v)
  {
    offsets[v] = hrcOffsetPoint(hrcMeshPoint(ids[v]), line);
  }
  hrc_real side[HRC_NUMBER_OF_EDGES];
  int sign[HRC_NUMBER_OF_EDGES];
  // The edges' sides, and their signs as bits: positive, negative (neither:
  // collapsed, or along the ray).
  uint positive = 0u, negative = 0u;
  HRC_CELL_SIDES
  bool inverted = ((topology >> HRC_INVERTED_BIT) & 1) != 0;
  int wanted = (inverted ? -1 : 1) * (leaving ? 1 : -1);
  uint withWanted = wanted > 0 ? positive : negative;
  uint withOther = wanted > 0 ? negative : positive;
  hrcCrossing best = hrcCrossing(-1, 0, hrc_real(0.0));
  hrcCrossing other = hrcCrossing(-1, 0, hrc_real(0.0));
  hrc_real nearMissGap = 0.0;
  // Two passes over the triangles: the crossings; then, if the line crosses
  // none of them the way asked (it passes by the cell within rounding, or
  // rasterisation started it in the cell next to its own), the triangle it
  // misses by the least.
  bool nearMissPass = false;
  for (int pass = 0; pass < 2; ++pass)
  {
    nearMissPass = pass == 1;
    HRC_CELL_TRIANGLES
    if (best.Face >= 0 || other.Face >= 0 || (leaving && ahead))
    {
      break;
    }
  }
  if (!nearMissPass && best.Face < 0 && other.Face >= 0 && !(leaving && ahead))
  {
    return other;
  }
  if (nearMissPass && best.Face >= 0)
  {
    best.T = hrcNearMissT(offsets, best.T, tFrom, leaving);
  }
  return best;
}

// The exit of a cell entered at tEnter after `stalled` zero-length steps (T
// no earlier than tEnter), with `stalled` updated: vtkHexahedralWalk::ExitCrossing.
hrcCrossing hrcExitCrossing(int ids[8], int topology, hrcLine line, hrc_real tEnter,
  inout int stalled)
{
  hrcCrossing exit = hrcCellCrossing(ids, topology, line, true, tEnter, stalled >= HRC_STALL_LIMIT);
  if (exit.Face >= 0)
  {
    exit.T = exit.T > tEnter ? exit.T : tEnter;
    stalled = exit.T > tEnter ? 0 : stalled + 1;
  }
  return exit;
}

// Whether the line crosses the triangle (p0, p1, p2; point indices ids): +1
// along the normal its vertex order gives, -1 against it, 0 not at all; t
// where it meets the triangle's plane, and `way` the sign it crosses the
// plane with (0 if parallel), even where it misses the triangle.
int hrcTriangleCrossing(hrc_vec3 p0, hrc_vec3 p1, hrc_vec3 p2, ivec3 ids, hrcLine line,
  out hrc_real t, out int way)
{
  hrc_vec3 p[3] = hrc_vec3[3](p0, p1, p2);
  hrcPointOffset offsets[3];
  for (int v = 0; v < 3; ++v)
  {
    offsets[v] = hrcOffsetPoint(p[v], line);
  }
  hrc_real side[3];
  int sign[3];
  for (int j = 0; j < 3; ++j)
  {
    int k = (j + 1) % 3;
    side[j] = hrcEdgeSide(ids[j], ids[k], offsets[j], offsets[k], sign[j]);
  }
  HRC_PRECISE hrc_real weight = (side[0] + side[1]) + side[2];
  way = weight > 0.0 ? 1 : (weight < 0.0 ? -1 : 0);
  t = way != 0 ? hrcCrossingT(offsets[0], offsets[1], offsets[2], side[0], side[1], side[2], line)
               : hrc_real(0.0);
  if (sign[0] == 0 || sign[0] != sign[1] || sign[1] != sign[2])
  {
    return 0;
  }
  return sign[0];
}
