// SPDX-License-Identifier: BSD-3-Clause
//
// The isoparametric field model (ISOPARAMETRIC_FIELD): the GLSL twin of
// vtkHexahedralIsoparametric.h and of the C++ walk's IsoparametricPieces,
// function for function. The ray-cast shader includes it in its
// HRC_ISOPARAMETRIC variant, after the mesh's buffers (hrcMeshPoint,
// hrcCellTopology, hrcCellFrame, hrcCellCoefficients, hrcCellNeighbor,
// hrcCellIsoparametric) and the kernels (hrcRayCubic, hrcEvaluateCubic),
// and defines after it
//
//   bool hrcIsoparametricPiece(hrc_real t0, hrc_real t1, hrc_vec4 f)
//
// which takes each piece of a cell's segment in order along the ray (f is
// the cubic in t - t0 that holds the field over [t0, t1]) and returns
// whether the ray goes on. Its loops tick HRC_ISO_LOOP_TICK (the ray-cast
// shader's loop budget).
//
// One difference from the C++: a cell's points are taken relative to its
// first point, so that in single precision Newton's method converges to the
// precision of the cell rather than of the mesh's coordinates. Its
// tolerance is the C++'s (HRC_ISO_NEWTON_TOLERANCE, 1e-13) in double
// precision, and 64 ulps of the parametric cube in single.

#define HRC_ISO_NEWTON max(hrc_real(HRC_ISO_NEWTON_TOLERANCE), 64.0 * HRC_EPSILON)

// Where the ray-cast shader keeps a loop budget (HRC_LOOP_BUDGET), an
// iteration here counts 8: the budget counts a ray's own iterations, and
// llvmpipe the 8 lanes' it shades together, which Newton's method, taking
// a different number of steps in each lane, keeps apart the most. Counted
// as 1, the count reached 8,000 well after llvmpipe had ended the loops (a
// twisted 12^3 lattice of mixed cells at 96 x 80: 1,148 of 3,239 pixels
// wrong, 1,128 of them reported as truncated); counted as 8, the rays stop
// in time and go on in the next pass (none wrong, 4 passes).
#ifdef HRC_LOOP_BUDGET
#define HRC_ISO_LOOP_TICK hrcLoopCount += 8;
#else
#define HRC_ISO_LOOP_TICK HRC_LOOP_TICK
#endif

// Loops over a cell's 8 vertices are written out: llvmpipe counts every
// loop iteration of an invocation against one budget (65,535), which loops
// over vertices in every cell of a ray would spend.
#define HRC_ISO_SUM8(TERM) TERM(0) TERM(1) TERM(2) TERM(3) TERM(4) TERM(5) TERM(6) TERM(7)

bool hrcIsoparametricPiece(hrc_real t0, hrc_real t1, hrc_vec4 f);

// A cell's vertices (VTK_HEXAHEDRON order, repeats included, relative to
// Origin) and values; Upper bounds the parametric point while inverting: 1
// along a collapsed direction (a wedge's s, a pyramid's t), 1.5 elsewhere.
struct hrcIsoCell
{
  hrc_vec3 Origin;
  hrc_vec3 Points[8];
  hrc_real Values[8];
  hrc_vec3 Upper;
};

// The trilinear interpolant of the vertex quantities C (8 of type T) at u,
// and its derivatives D0, D1, D2 along r, s and t: linear along the four
// edges in r, then in s, then in t (vtkHexahedralIsoparametric::Cell::Trilinear).
#define HRC_ISO_TRILINEAR(T, C, u, D0, D1, D2, RESULT)                                          \
  {                                                                                                \
    T e0 = C[1] - C[0], e1 = C[2] - C[3], e2 = C[5] - C[4], e3 = C[6] - C[7];                   \
    T a = C[0] + u.x * e0, b = C[3] + u.x * e1, d = C[4] + u.x * e2, e = C[7] + u.x * e3;       \
    T ab = a + u.y * (b - a), de = d + u.y * (e - d);                                            \
    T along0 = e0 + u.y * (e1 - e0), along1 = e2 + u.y * (e3 - e2);                              \
    D0 = along0 + u.z * (along1 - along0);                                                        \
    D1 = (b - a) + u.z * ((e - d) - (b - a));                                                     \
    D2 = de - ab;                                                                                 \
    RESULT = ab + u.z * D2;                                                                       \
  }

// The map's position at u (relative to the cell's Origin) and its Jacobian
// there (columns: d position / dr, ds, dt).
hrc_vec3 hrcIsoMap(hrcIsoCell c, hrc_vec3 u, out hrc_mat3 jacobian)
{
  hrc_vec3 position;
  HRC_ISO_TRILINEAR(hrc_vec3, c.Points, u, jacobian[0], jacobian[1], jacobian[2], position)
  return position;
}

// The interpolated value at u and its parametric gradient.
hrc_real hrcIsoValue(hrcIsoCell c, hrc_vec3 u, out hrc_vec3 parametric)
{
  hrc_real value;
  HRC_ISO_TRILINEAR(hrc_real, c.Values, u, parametric.x, parametric.y, parametric.z, value)
  return value;
}

// The inverse of a matrix with columns m: its rows are the columns' cross
// products over the determinant (Det, 0 if singular).
struct hrcIsoInverse
{
  hrc_vec3 Rows[3];
  hrc_real Det;
};

hrcIsoInverse hrcIsoInverseOf(hrc_mat3 m)
{
  hrcIsoInverse inverse;
  inverse.Rows[0] = cross(m[1], m[2]);
  inverse.Rows[1] = cross(m[2], m[0]);
  inverse.Rows[2] = cross(m[0], m[1]);
  inverse.Det = dot(m[0], inverse.Rows[0]);
  return inverse;
}

// Whether Newton's method is within `tolerance` once its step of `size`
// (after one of `previous`, 0 for none) is taken: the step was below it, or
// the steps contract by a ratio q < 1/2, so that those still to come sum to
// at most size q / (1 - q) (vtkHexahedralIsoparametric::Cell::Converged).
bool hrcIsoConverged(hrc_real size, hrc_real previous, hrc_real tolerance)
{
  hrc_real q = size < 0.5 * previous ? size / previous : 1.0;
  return size < tolerance || size * q < tolerance * (1.0 - q);
}

// The parametric point of x, by Newton's method from u (updated); whether
// it converged; and there, how fast the point moves along `direction`
// (du/dt, with the last step's Jacobian) and the last step's size. Each
// step at most half the cube, the point kept within [-0.5, Upper]; on a
// collapsed edge or apex (a singular map) a step back towards the centre
// (vtkHexahedralIsoparametric::Cell::InvertAlong).
bool hrcIsoInvertAlong(hrcIsoCell c, hrc_vec3 x, hrc_vec3 direction, inout hrc_vec3 u,
  out hrc_vec3 tangent, out hrc_real lastStep)
{
  tangent = hrc_vec3(0.0);
  lastStep = 0.0;
  hrc_vec3 target = x - c.Origin;
  hrc_real previous = 0.0; // the last step's size
  for (int iteration = 0; iteration < 32; ++iteration)
  {
    HRC_ISO_LOOP_TICK // early exits: not unrolled
    hrc_mat3 jacobian;
    hrc_vec3 residual = target - hrcIsoMap(c, u, jacobian);
    hrcIsoInverse inverse = hrcIsoInverseOf(jacobian);
    if (!(abs(inverse.Det) > 0.0))
    {
      u = 0.5 * (u + hrc_vec3(0.5));
      continue;
    }
    hrc_vec3 step = hrc_vec3(dot(inverse.Rows[0], residual), dot(inverse.Rows[1], residual),
                      dot(inverse.Rows[2], residual)) * (1.0 / inverse.Det);
    hrc_real size = max(abs(step.x), max(abs(step.y), abs(step.z)));
    step *= size > 0.5 ? 0.5 / size : 1.0;
    u = clamp(u + step, hrc_vec3(-0.5), c.Upper);
    if (hrcIsoConverged(size, previous, HRC_ISO_NEWTON))
    {
      tangent = hrc_vec3(dot(inverse.Rows[0], direction), dot(inverse.Rows[1], direction),
                  dot(inverse.Rows[2], direction)) * (1.0 / inverse.Det);
      lastStep = size;
      return true;
    }
    previous = size;
  }
  return false;
}

// The same, without the last step's size.
bool hrcIsoInvertAlong(
  hrcIsoCell c, hrc_vec3 x, hrc_vec3 direction, inout hrc_vec3 u, out hrc_vec3 tangent)
{
  hrc_real lastStep;
  return hrcIsoInvertAlong(c, x, direction, u, tangent, lastStep);
}

// The parametric point of x, by Newton's method from u (updated); whether
// it converged (vtkHexahedralIsoparametric::Cell::Invert).
bool hrcIsoInvert(hrcIsoCell c, hrc_vec3 x, inout hrc_vec3 u)
{
  hrc_vec3 tangent;
  return hrcIsoInvertAlong(c, x, hrc_vec3(0.0), u, tangent);
}

// The cubic in s = t - a with value and slope fa at a and fb at b = a + h.
hrc_vec4 hrcHermite(hrc_vec2 fa, hrc_vec2 fb, hrc_real h)
{
  if (!(h > 0.0))
  {
    return hrc_vec4(fa.x, 0.0, 0.0, 0.0);
  }
  hrc_real d = (fb.x - fa.x) / h;
  hrc_real c2 = (3.0 * d - 2.0 * fa.y - fb.y) / h;
  hrc_real c3 = (fa.y + fb.y - 2.0 * d) / (h * h);
  return hrc_vec4(fa.x, fa.y, c2, c3);
}

// The parametric points found along a ray in one cell and their rates
// along it, where the next inversion starts: on the cubic Hermite through
// the last two, else on the line from the last along its rate, else at the
// centre (vtkHexahedralIsoparametric::ParametricTrack).
struct hrcParametricTrack
{
  hrc_real T[2];
  hrc_vec3 U[2];
  hrc_vec3 Slope[2]; // du/dt
  int Count;
  bool Settled; // the last point's last Newton step was at most hrcIsoLocate's settledStep
};

hrcParametricTrack hrcNewParametricTrack()
{
  return hrcParametricTrack(hrc_real[2](0.0, 0.0), hrc_vec3[2](hrc_vec3(0.5), hrc_vec3(0.5)),
    hrc_vec3[2](hrc_vec3(0.0), hrc_vec3(0.0)), 0, false);
}

// Where Newton's method starts for the ray's point t, within [-0.5, upper].
hrc_vec3 hrcParametricTrackStart(hrcParametricTrack track, hrc_real t, hrc_vec3 upper)
{
  if (track.Count == 0)
  {
    return track.U[1];
  }
  if (track.Count < 2 || track.T[1] == track.T[0])
  {
    return clamp(track.U[1] + (t - track.T[1]) * track.Slope[1], hrc_vec3(-0.5), upper);
  }
  // Each coordinate's Hermite, from the earlier of the two points.
  int a = track.T[0] < track.T[1] ? 0 : 1, b = 1 - a;
  hrc_vec3 start;
  for (int k = 0; k < 3; ++k)
  {
    hrc_vec4 p = hrcHermite(hrc_vec2(track.U[a][k], track.Slope[a][k]),
      hrc_vec2(track.U[b][k], track.Slope[b][k]), track.T[b] - track.T[a]);
    start[k] = hrcEvaluateCubic(p, t - track.T[a]);
  }
  return clamp(start, hrc_vec3(-0.5), upper);
}

void hrcParametricTrackAdd(
  inout hrcParametricTrack track, hrc_real t, hrc_vec3 u, hrc_vec3 slope, bool settled)
{
  track.Settled = settled;
  track.T[0] = track.T[1];
  track.U[0] = track.U[1];
  track.Slope[0] = track.Slope[1];
  track.T[1] = t;
  track.U[1] = u;
  track.Slope[1] = slope;
  track.Count = min(track.Count + 1, 2);
}

// The parametric point u in c of the ray's point x at t: Newton's method
// from the track's start, and where it does not converge, from the centre.
// Whether it converged; the point found is added to the track, settled
// where the last step was at most `settledStep`, or within this precision's
// Newton tolerance (vtkHexahedralIsoparametric::Locate).
bool hrcIsoLocate(hrcIsoCell c, hrc_vec3 x, hrc_vec3 direction, hrc_real t,
  inout hrcParametricTrack track, out hrc_vec3 u, hrc_real settledStep)
{
  hrc_vec3 slope;
  hrc_real lastStep;
  u = hrcParametricTrackStart(track, t, c.Upper);
  if (!hrcIsoInvertAlong(c, x, direction, u, slope, lastStep))
  {
    u = hrc_vec3(0.5);
    if (!hrcIsoInvertAlong(c, x, direction, u, slope, lastStep))
    {
      return false;
    }
  }
  hrcParametricTrackAdd(track, t, u, slope, lastStep <= max(settledStep, HRC_ISO_NEWTON));
  return true;
}

// The gradient in space of a field whose parametric gradient at u is
// `parametric` (J^-T times it; 0 where the map is singular).
hrc_vec3 hrcIsoGradientOf(hrcIsoCell c, hrc_vec3 u, hrc_vec3 parametric)
{
  hrc_mat3 jacobian;
  hrcIsoMap(c, u, jacobian);
  hrcIsoInverse inverse = hrcIsoInverseOf(jacobian);
  return abs(inverse.Det) > 0.0 ? (parametric.x * inverse.Rows[0] + parametric.y * inverse.Rows[1] +
                                    parametric.z * inverse.Rows[2]) * (1.0 / inverse.Det)
                                : hrc_vec3(0.0);
}

// The interpolated field's gradient in space at parametric point u.
hrc_vec3 hrcIsoGradient(hrcIsoCell c, hrc_vec3 u)
{
  hrc_vec3 parametric;
  hrcIsoValue(c, u, parametric);
  return hrcIsoGradientOf(c, u, parametric);
}

// The interpolated value at u and its derivative along `direction`.
hrc_vec2 hrcIsoSample(hrcIsoCell c, hrc_vec3 u, hrc_vec3 direction)
{
  hrc_vec3 parametric;
  hrc_real value = hrcIsoValue(c, u, parametric);
  return hrc_vec2(value, dot(hrcIsoGradientOf(c, u, parametric), direction));
}

// The interpolated value at u and its derivative along the ray, from the
// parametric point's rate du/dt there: the parametric gradient times it
// (vtkHexahedralIsoparametric::Cell::SampleAlong).
hrc_vec2 hrcIsoSampleAlong(hrcIsoCell c, hrc_vec3 u, hrc_vec3 tangent)
{
  hrc_vec3 parametric;
  hrc_real value = hrcIsoValue(c, u, parametric);
  return hrc_vec2(value, (parametric.x * tangent.x + parametric.y * tangent.y) + parametric.z * tangent.z);
}

// The value and slope at the track's last point u: from its rate where it
// settled, else from the Jacobian at u (vtkHexahedralIsoparametric::SampleOnTrack).
hrc_vec2 hrcIsoSampleOnTrack(hrcIsoCell c, hrc_vec3 u, hrcParametricTrack track, hrc_vec3 direction)
{
  return track.Settled ? hrcIsoSampleAlong(c, u, track.Slope[1]) : hrcIsoSample(c, u, direction);
}

// -1 if parametric point u lies in the cell (within 1e-9), else the local
// face it lies beyond most (written out, as the sums over vertices).
int hrcFaceBeyond(hrc_vec3 u)
{
  int face = -1;
  hrc_real worst = 1.0e-9;
#define HRC_ISO_BEYOND(k)                                                                         \
  if (-u[k] > worst)                                                                               \
  {                                                                                                \
    worst = -u[k];                                                                                 \
    face = 2 * k;                                                                                  \
  }                                                                                                \
  if (u[k] - 1.0 > worst)                                                                          \
  {                                                                                                \
    worst = u[k] - 1.0;                                                                            \
    face = 2 * k + 1;                                                                              \
  }
  HRC_ISO_BEYOND(0) HRC_ISO_BEYOND(1) HRC_ISO_BEYOND(2)
  return face;
}

// A cell's fitted field: its points, frame (local = Rows * (x - Origin))
// and coefficients.
struct hrcFittedField
{
  int Ids[8];
  hrc_vec3 Origin, Rows[3];
  hrc_vec4 K0, K1;
};

hrcFittedField hrcFittedFieldOf(int cell)
{
  hrcFittedField field;
  int topology;
  hrcCellTopology(cell, field.Ids, topology);
  hrcCellFrame(field.Ids, field.Origin, field.Rows);
  hrcCellCoefficients(cell, field.K0, field.K1);
  return field;
}

// The fitted field along x + s d, as a cubic in s.
hrc_vec4 hrcFittedCubicAt(hrcFittedField field, hrc_vec3 x, hrc_vec3 d)
{
  hrc_vec3 q = x - field.Origin;
  hrc_vec3 rows[3] = field.Rows;
  return hrcRayCubic(field.K0, field.K1, hrc_vec3(dot(rows[0], q), dot(rows[1], q), dot(rows[2], q)),
    hrc_vec3(dot(rows[0], d), dot(rows[1], d), dot(rows[2], d)));
}

// The fitted field of `cell` at x and its derivative along d.
hrc_vec2 hrcFittedSample(int cell, hrc_vec3 x, hrc_vec3 d)
{
  return hrcFittedCubicAt(hrcFittedFieldOf(cell), x, d).xy;
}

// VTK's interpolation in `cell`: its points, and its fitted field's values
// there (the fit is exact at the vertices).
hrcIsoCell hrcIsoparametricCell(int cell)
{
  hrcFittedField field = hrcFittedFieldOf(cell);
  int ids[8] = field.Ids;
  hrcIsoCell c;
  c.Origin = hrcMeshPoint(ids[0]);
#define HRC_ISO_VERTEX(v)                                                                         \
  c.Points[v] = hrcMeshPoint(ids[v]) - c.Origin;                                                   \
  c.Values[v] = hrcFittedCubicAt(field, hrcMeshPoint(ids[v]), hrc_vec3(0.0)).x;
  HRC_ISO_SUM8(HRC_ISO_VERTEX)
  c.Upper = hrc_vec3(1.5);
  if (ids[4] == ids[5] && ids[5] == ids[6] && ids[6] == ids[7])
  {
    c.Upper.z = 1.0; // a pyramid's apex (or a tetrahedron's)
  }
  else if (ids[2] == ids[3] && ids[6] == ids[7])
  {
    c.Upper.y = 1.0; // a wedge's collapsed edge
  }
  return c;
}

// The segment being cut into pieces: the cell, VTK's interpolation there,
// the last parametric point and the track of those found; the neighbour
// last sampled across a face, the same there.
int hrcIsoCellId;
hrcIsoCell hrcIsoThis;
hrc_vec3 hrcIsoU;
hrcParametricTrack hrcIsoHere;
int hrcIsoNeighbor;
hrcIsoCell hrcIsoAcross;
hrc_vec3 hrcIsoV;
hrcParametricTrack hrcIsoThere;
// The face whose patch the part of the segment being made lies beyond
// (between a kink and the segment's end), or -1.
int hrcIsoPartBeyond;
hrc_vec3 hrcIsoOrigin, hrcIsoDirection; // the ray
hrc_real hrcIsoSettledStep; // hrcIsoLocate's, for the segment's samples

// The neighbour `other` as the one sampled across a face.
void hrcIsoAcrossFrom(int other)
{
  if (other != hrcIsoNeighbor)
  {
    hrcIsoNeighbor = other;
    hrcIsoAcross = hrcIsoparametricCell(other);
    hrcIsoThere = hrcNewParametricTrack();
  }
}

// The isoparametric field at t along the ray: VTK's interpolation in the
// cell, or in the neighbour across the face whose bilinear patch the point
// is beyond (the neighbour's fitted field where that is not isoparametric).
hrc_vec2 hrcIsoField(hrc_real t)
{
  hrc_vec3 x = hrcIsoOrigin + t * hrcIsoDirection;
  int beyondOther = hrcIsoPartBeyond >= 0 ? hrcCellNeighbor(hrcIsoCellId, hrcIsoPartBeyond) : -1;
  if (beyondOther >= 0 && hrcCellIsoparametric(beyondOther))
  {
    // Beyond the patch: the neighbour's field where it holds the point.
    hrcIsoAcrossFrom(beyondOther);
    if (hrcIsoLocate(hrcIsoAcross, x, hrcIsoDirection, t, hrcIsoThere, hrcIsoV, hrcIsoSettledStep) &&
      hrcFaceBeyond(hrcIsoV) < 0)
    {
      return hrcIsoSampleOnTrack(hrcIsoAcross, hrcIsoV, hrcIsoThere, hrcIsoDirection);
    }
  }
  if (!hrcIsoLocate(hrcIsoThis, x, hrcIsoDirection, t, hrcIsoHere, hrcIsoU, hrcIsoSettledStep))
  {
    return hrcFittedSample(hrcIsoCellId, x, hrcIsoDirection);
  }
  int face = hrcFaceBeyond(hrcIsoU);
  int other = face >= 0 ? hrcCellNeighbor(hrcIsoCellId, face) : -1;
  if (other < 0)
  {
    return hrcIsoSampleOnTrack(hrcIsoThis, hrcIsoU, hrcIsoHere, hrcIsoDirection);
  }
  if (!hrcCellIsoparametric(other))
  {
    return hrcFittedSample(other, x, hrcIsoDirection);
  }
  hrcIsoAcrossFrom(other);
  // The neighbour's field where it holds the point; else this cell's,
  // extended (a point beyond two faces, near an edge).
  bool inside =
    hrcIsoLocate(hrcIsoAcross, x, hrcIsoDirection, t, hrcIsoThere, hrcIsoV, hrcIsoSettledStep) &&
    hrcFaceBeyond(hrcIsoV) < 0;
  return inside ? hrcIsoSampleOnTrack(hrcIsoAcross, hrcIsoV, hrcIsoThere, hrcIsoDirection)
                : hrcIsoSampleOnTrack(hrcIsoThis, hrcIsoU, hrcIsoHere, hrcIsoDirection);
}

// The face whose patch the ray's point t is beyond, if a cell lies across it; else -1.
int hrcIsoFaceBeyondAt(hrc_real t)
{
  hrcIsoLocate(hrcIsoThis, hrcIsoOrigin + t * hrcIsoDirection, hrcIsoDirection, t, hrcIsoHere,
    hrcIsoU, hrcIsoSettledStep);
  int face = hrcFaceBeyond(hrcIsoU);
  return face >= 0 && hrcCellNeighbor(hrcIsoCellId, face) >= 0 ? face : -1;
}

// The cell's vertex (VTK_HEXAHEDRON order) at the parametric corner u (each 0 or 1).
int hrcIsoCornerVertex(hrc_vec3 u)
{
  bool r = u.x > 0.5, s = u.y > 0.5;
  return (u.z > 0.5 ? 4 : 0) + (s ? (r ? 2 : 3) : (r ? 1 : 0));
}

// The parametric corner (a, b) of local face `face`: the face's bound along
// k = face / 2, a and b along the other two axes in order.
hrc_vec3 hrcIsoFaceCorner(int face, int a, int b)
{
  int k = face / 2;
  hrc_vec3 u = hrc_vec3(0.0);
  u[k] = hrc_real(face % 2);
  u[k == 0 ? 1 : 0] = hrc_real(a);
  u[k == 2 ? 1 : 2] = hrc_real(b);
  return u;
}

// A face's bilinear patch P00 + B a + C b + A a b seen along a ray
// (vtkHexahedralIsoparametric::PatchView): D = P00 - o, the four sheared
// onto the plane across d, the quadratic in b and its roots.
struct hrcIsoPatchView
{
  hrc_vec3 A, B, C, D;
  hrc_vec2 A2, B2, C2, D2;
  hrc_real Qa, Qb, Qc;
  hrc_real Roots[2];
  int Count;
};

hrcIsoPatchView hrcIsoViewPatch(hrcIsoCell c, int face, hrc_vec3 o, hrc_vec3 d)
{
  hrcIsoPatchView v;
  hrc_vec3 p00 = c.Points[hrcIsoCornerVertex(hrcIsoFaceCorner(face, 0, 0))];
  hrc_vec3 p10 = c.Points[hrcIsoCornerVertex(hrcIsoFaceCorner(face, 1, 0))];
  hrc_vec3 p01 = c.Points[hrcIsoCornerVertex(hrcIsoFaceCorner(face, 0, 1))];
  hrc_vec3 p11 = c.Points[hrcIsoCornerVertex(hrcIsoFaceCorner(face, 1, 1))];
  v.B = p10 - p00;
  v.C = p01 - p00;
  v.D = p00 - (o - c.Origin);
  v.A = (p11 - p10) - v.C;
  int z = abs(d.x) >= abs(d.y) ? 0 : 1;
  z = abs(d.z) > abs(d[z]) ? 2 : z;
  int x = (z + 1) % 3, y = (z + 2) % 3;
  hrc_vec2 shear = hrc_vec2(d[x] / d[z], d[y] / d[z]);
  v.A2 = hrc_vec2(v.A[x], v.A[y]) - v.A[z] * shear;
  v.B2 = hrc_vec2(v.B[x], v.B[y]) - v.B[z] * shear;
  v.C2 = hrc_vec2(v.C[x], v.C[y]) - v.C[z] * shear;
  v.D2 = hrc_vec2(v.D[x], v.D[y]) - v.D[z] * shear;
  v.Qa = v.A2.x * v.C2.y - v.A2.y * v.C2.x;
  v.Qb = (v.A2.x * v.D2.y - v.A2.y * v.D2.x) + (v.B2.x * v.C2.y - v.B2.y * v.C2.x);
  v.Qc = v.B2.x * v.D2.y - v.B2.y * v.D2.x;
  v.Roots = hrc_real[2](0.0, 0.0);
  v.Count = 0;
  if (v.Qa == 0.0)
  {
    v.Roots[0] = -v.Qc / v.Qb;
    v.Count = v.Qb != 0.0 ? 1 : 0;
  }
  else
  {
    hrc_real discriminant = v.Qb * v.Qb - 4.0 * v.Qa * v.Qc;
    if (discriminant >= 0.0)
    {
      hrc_real q = -0.5 * (v.Qb + (v.Qb >= 0.0 ? sqrt(discriminant) : -sqrt(discriminant)));
      v.Roots[0] = q / v.Qa;
      v.Roots[1] = v.Qc / q;
      v.Count = q != 0.0 ? 2 : 1;
    }
  }
  return v;
}

// The patch's other coordinate a at its root b, from the better conditioned
// of its two equations.
hrc_real hrcIsoPatchA(hrcIsoPatchView v, hrc_real b)
{
  hrc_real e0 = v.A2.x * b + v.B2.x, e1 = v.A2.y * b + v.B2.y;
  bool first = abs(e0) >= abs(e1);
  return -(first ? v.C2.x * b + v.D2.x : v.C2.y * b + v.D2.y) / (first ? e0 : e1);
}

// Where the ray o + t d crosses the bilinear patch of the cell's local face
// `face`, its other two parametric coordinates within [-0.5, Upper]: of its
// crossings strictly between tNear and tFar, the one nearest tNear (`t`);
// whether there is one. Seen along d, the patch's equation for the ray's
// point is a quadratic in one parametric coordinate
// (vtkHexahedralIsoparametric::PatchCrossing derives it).
bool hrcIsoPatchCrossing(hrcIsoCell c, int face, hrc_vec3 o, hrc_vec3 d, hrc_real tNear,
  hrc_real tFar, inout hrc_real t)
{
  int k = face / 2, ia = k == 0 ? 1 : 0, ib = k == 2 ? 1 : 2;
  hrcIsoPatchView v = hrcIsoViewPatch(c, face, o, d);
  hrc_real low = min(tNear, tFar), high = max(tNear, tFar);
  bool found = false;
  for (int i = 0; i < v.Count; ++i)
  {
    HRC_ISO_LOOP_TICK
    hrc_real b = v.Roots[i];
    hrc_real a = hrcIsoPatchA(v, b);
    if (!(a >= -0.5 && a <= c.Upper[ia] && b >= -0.5 && b <= c.Upper[ib]))
    {
      continue;
    }
    hrc_vec3 point = v.D + a * v.B + b * v.C + (a * b) * v.A;
    hrc_real crossing = dot(point, d) / dot(d, d);
    if (crossing > low && crossing < high && (!found || abs(crossing - tNear) < abs(t - tNear)))
    {
      t = crossing;
      found = true;
    }
  }
  return found;
}

// The intervals hrcIsoMakePieces has still to check, depth first: at most
// one a level and the first.
hrc_real hrcIsoStackA[13], hrcIsoStackB[13];
hrc_vec2 hrcIsoStackFA[13], hrcIsoStackFB[13];
int hrcIsoStackDepth[13];
int hrcIsoStackTop = 0;

// Pushes [a, b] with the field at its ends, `depth` halvings in.
void hrcIsoPush(hrc_real a, hrc_real b, hrc_vec2 fa, hrc_vec2 fb, int depth)
{
  hrcIsoStackA[hrcIsoStackTop] = a;
  hrcIsoStackB[hrcIsoStackTop] = b;
  hrcIsoStackFA[hrcIsoStackTop] = fa;
  hrcIsoStackFB[hrcIsoStackTop] = fb;
  hrcIsoStackDepth[hrcIsoStackTop] = depth;
  ++hrcIsoStackTop;
}

// Whether the cubic Hermite p of a piece of length h holds the field within
// `tolerance`, from the field's value and slope at its middle: the error's
// value e and slope e' there bound it by |e| + K h |e'| over the piece, K =
// 16 / (50 sqrt 5) (vtkHexahedralIsoparametric::HoldsField derives it).
bool hrcIsoHoldsField(hrc_vec4 p, hrc_real h, hrc_vec2 middle, hrc_real tolerance)
{
  hrc_real e = middle.x - hrcEvaluateCubic(p, 0.5 * h);
  hrc_real de = middle.y - hrcEvaluateCubicDerivative(p, 0.5 * h);
  return abs(e) + HRC_ISO_HERMITE_FACTOR * h * abs(de) <= tolerance;
}

// The field over [t0, t1] as pieces whose cubics are within `tolerance` of
// it, handed to hrcIsoparametricPiece in order: the cubic Hermite of the
// ends' values and slopes, checked at its middle (hrcIsoHoldsField); halved
// where it is off, at most 12 times, the middle becoming the halves' end,
// the nearer half pushed last (vtkHexahedralIsoparametric::MakePieces).
// Returns whether the ray goes on.
bool hrcIsoMakePieces(hrc_real t0, hrc_real t1, hrc_real tolerance)
{
  hrcIsoStackTop = 0;
  hrc_vec2 f0 = hrcIsoField(t0);
  hrcIsoPush(t0, t1, f0, hrcIsoField(t1), 0);
  while (hrcIsoStackTop > 0)
  {
    HRC_ISO_LOOP_TICK
#ifdef HRC_LOOP_BUDGET
    if (hrcLoopCount > hrcCellLoopBudget)
    {
      hrcLoopBudgetInsideCell = true;
      return false; // the cell's part is dropped; the walk goes on from it in the next pass
    }
#endif
    int top = --hrcIsoStackTop;
    hrc_real a = hrcIsoStackA[top], b = hrcIsoStackB[top];
    hrc_vec2 fa = hrcIsoStackFA[top], fb = hrcIsoStackFB[top];
    int depth = hrcIsoStackDepth[top];
    hrc_real h = b - a;
    hrc_vec4 p = hrcHermite(fa, fb, h);
    bool leaf = !(h > 1.0e-9 * (t1 - t0)) || depth >= 12;
    hrc_real mid = a + 0.5 * h;
    hrc_vec2 fm = fa;
    if (!leaf)
    {
      fm = hrcIsoField(mid);
      leaf = hrcIsoHoldsField(p, h, fm, tolerance);
    }
    if (leaf)
    {
      if (!hrcIsoparametricPiece(a, b, p))
      {
        return false;
      }
      continue;
    }
    hrcIsoPush(mid, b, fm, fb, depth + 1);
    hrcIsoPush(a, mid, fa, fm, depth + 1);
  }
  return true;
}

// The isoparametric field along the ray (origin, direction) in `cell` over
// [t0, t1] as pieces (hrcIsoparametricPiece), within `tolerance` (scalar
// units). Where the ray is beyond a face's bilinear patch near the segment's
// ends, the field has a kink at the patch: the pieces are made on either
// side of it; a sample's slope comes from its Newton step's Jacobian where
// that step was at most `settledStep` (vtkHexahedralIsoparametric::SettledStep).
// Returns whether the ray goes on.
bool hrcIsoparametricPieces(int cell, hrc_vec3 origin, hrc_vec3 direction, hrc_real t0,
  hrc_real t1, hrc_real tolerance, hrc_real settledStep)
{
  hrcIsoSettledStep = settledStep;
  hrcIsoCellId = cell;
  hrcIsoThis = hrcIsoparametricCell(cell);
  hrcIsoU = hrc_vec3(0.5);
  hrcIsoHere = hrcNewParametricTrack();
  hrcIsoV = hrc_vec3(0.5);
  hrcIsoThere = hrcNewParametricTrack();
  hrcIsoNeighbor = -1;
  hrcIsoPartBeyond = -1;
  hrcIsoOrigin = origin;
  hrcIsoDirection = direction;
  hrc_real cuts[2] = hrc_real[2](t0, t1);
  int kinkFace[2] = int[2](-1, -1); // the face whose patch the ray crosses at each cut, if any
  hrc_real inset = 1.0e-9 * (t1 - t0);
  for (int end = 0; end < 2; ++end)
  {
    hrc_real tEnd = end == 0 ? t0 + inset : t1 - inset;
    hrc_real tOther = end == 0 ? t1 - inset : t0 + inset;
    int face = hrcIsoFaceBeyondAt(tEnd);
    // No crossing: not beyond the patch, or beyond it all along.
    if (face >= 0 &&
      hrcIsoPatchCrossing(hrcIsoThis, face, hrcIsoOrigin, hrcIsoDirection, tEnd, tOther, cuts[end]))
    {
      kinkFace[end] = face;
    }
  }
  // A region shorter than 1e-6 of the segment (a kink within rounding of an
  // end) is left to its neighbour: its cubics would be ill-conditioned.
  hrc_real shortest = 1.0e-6 * (t1 - t0);
  hrc_real bounds[4] = hrc_real[4](t0, max(t0, min(cuts[0], cuts[1])),
    min(t1, max(cuts[0], cuts[1])), t1);
  bounds[1] = bounds[1] - t0 < shortest ? t0 : bounds[1];
  bounds[2] = t1 - bounds[2] < shortest ? t1 : bounds[2];
  bounds[2] = bounds[2] - bounds[1] < shortest ? bounds[1] : bounds[2];
  for (int k = 0; k < 3; ++k)
  {
    if (bounds[k + 1] > bounds[k])
    {
      // The parts between an end and its kink lie beyond the kink's face.
      bool ordered = cuts[0] <= cuts[1];
      hrcIsoPartBeyond = ordered && k == 0 && bounds[1] == cuts[0]
        ? kinkFace[0]
        : (ordered && k == 2 && bounds[2] == cuts[1] ? kinkFace[1] : -1);
      if (!hrcIsoMakePieces(bounds[k], bounds[k + 1], tolerance))
      {
        return false;
      }
    }
  }
  return true;
}
