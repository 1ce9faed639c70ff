// SPDX-License-Identifier: BSD-3-Clause
// The isoparametric field model's GLSL cell functions against their C++
// twin (vtkHexahedralIsoparametric.h), in an OSMesa compute shader.
//
// Random twisted hexahedra, wedges and pyramids (a jittered unit cube, its
// edges or top collapsed as the packing lays those cells out, 100 away from
// the origin), a random parametric point u* inside each (within [0.1, 0.9]
// along each direction, away from a pyramid's apex) and its position x: the
// shader's hrcIsoInvertAlong from the centre against Cell::InvertAlong
// (the parametric point, and its rate along the direction: TangentBound
// derives that bound), the track's Hermite start from the shader's point
// and rate (hrcParametricTrackStart against ParametricTrack::Start, within
// the rounding of its terms), then
// hrcIsoSample (the value and the slope along a random direction) at its u
// against Cell::Sample at the C++'s, hrcIsoSampleAlong (the slope from the
// rate du/dt) against Cell::SampleAlong on each side's own u and rate
// (SampleAlongBound), and hrcFaceBeyond against FaceBeyond
// at a point up to 0.3 outside the cube. Both sides get the inputs as the
// shader sees them (rounded to its precision), so they differ by the
// shader's arithmetic and its Newton tolerance only.
//
// Bounds. Newton's method stops after a step below tol (1e-13 in double
// precision, 64 ulps of the cube in single: HRC_ISO_NEWTON), or after one
// whose steps contract by q < 1/2 so that size q / (1 - q), what is still
// to come, is below tol (Cell::Converged), so each side's u is within tol
// of the solution but for rounding: the map's residual is computed from
// the cell's edges, lerped along r, s and t (at most m = 64 roundings of
// relative size e, the precision's epsilon, of the points' size), which
// the inverse Jacobian amplifies by its condition number k (infinity norm,
// from the C++ side). So
//   |u_GLSL - u_C++| <= 2 tol + m e k = Bu,
// the values, multilinear in u, differ by at most |grad_u f|_1 Bu + m e
// sum |f_i|, and the slopes (the gradient through J^-T, each factor
// multilinear in u with at most 8 terms) by at most
// (|slope| + |grad f| |d|) (m e k + 8 Bu). The C++ must not converge where
// the shader does not. FaceBeyond must agree but where the two largest
// excesses are within m e (a tie).
//
// hrcIsoPatchCrossing against PatchCrossing, along the line through each
// case's point (a direction not of unit length), for each face with a
// patch, within t in [-2, 2]: both find a crossing or neither, and the same
// one, within the first-order rounding bound PatchCrossingRounding derives
// (the shader's, plus the C++'s own in double), but where the C++ sees a
// tie within that bound (a root at an acceptance bound, two crossings at
// about the same distance, a discriminant near 0; at most 1 % of faces).
// hrcIsoHoldsField against HoldsField on a Hermite piece per case whose
// middle is off by up to 1.6 times the tolerance: the same answer but where
// |e| + K h |e'| is within rounding of the tolerance; each answer in at
// least a tenth of the cases.
//
// PatchCrossing (C++ only, double precision): along the line through each
// cell's point, each face's bilinear-patch crossing, where it lies on the
// face itself (the other two parametric coordinates, inverted from the
// centre, within [0, 1]; off the face the map's extension folds and the
// point has another parametric point), inverts to within 2 tol + m e k of
// the face's bound.
//
//   vtkRenderingHexRayCastOSMesaTests TestHexahedralIsoparametric [number of cells, default 3000]
#include "vtkHexahedralIsoparametric.h"

#include <glm/glm.hpp>

#include "vtkHexahedralIsoparametricGLSL.h"

#include "HexRayCastOSMesa.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

namespace iso = vtkHexahedralIsoparametric;
using hexraycast_osmesa::Compile;
using vtkHexahedralRayIntegration::dvec3;

namespace
{
// points, values, upper, x, direction, outside, then a Hermite piece: its
// cubic, length, the field's value and slope at its middle, the tolerance
constexpr int CaseSize = 24 + 8 + 3 + 3 + 3 + 3 + 4 + 1 + 2 + 1;
// converged, u, value, slope, face beyond, each face's patch crossing
// (found, t), whether the piece holds the field, the tangent du/dt, the
// track's start, the slope from the tangent
constexpr int ResultSize = 7 + 12 + 1 + 3 + 3 + 1;
const char* KindNames[3] = { "hexahedra", "wedges", "pyramids" };

// What vtkHexahedralIsoparametric.glsl reads from the mesh and the kernels
// (unused by the cell functions under test), then the file, then the cases.
std::string ComputeMain()
{
  return R"(
layout(std430, binding = 0) readonly buffer Cases { hrc_real cases[]; };
layout(std430, binding = 1) writeonly buffer Results { hrc_real results[]; };
uniform int caseCount;
hrc_vec3 hrcMeshPoint(int i) { return hrc_vec3(0.0); }
void hrcCellTopology(int cell, out int ids[8], out int topology)
{
  ids = int[8](0, 1, 2, 3, 4, 5, 6, 7);
  topology = 0;
}
void hrcCellFrame(int ids[8], out hrc_vec3 origin, out hrc_vec3 rows[3])
{
  origin = hrc_vec3(0.0);
  rows = hrc_vec3[3](hrc_vec3(1.0, 0.0, 0.0), hrc_vec3(0.0, 1.0, 0.0), hrc_vec3(0.0, 0.0, 1.0));
}
void hrcCellCoefficients(int cell, out hrc_vec4 k0, out hrc_vec4 k1)
{
  k0 = hrc_vec4(0.0);
  k1 = hrc_vec4(0.0);
}
int hrcCellNeighbor(int cell, int face) { return -1; }
bool hrcCellIsoparametric(int cell) { return false; }
hrc_vec4 hrcRayCubic(hrc_vec4 k0, hrc_vec4 k1, hrc_vec3 q0, hrc_vec3 dq) { return k0; }
hrc_real hrcEvaluateCubic(hrc_vec4 c, hrc_real s) { return ((c.w * s + c.z) * s + c.y) * s + c.x; }
hrc_real hrcEvaluateCubicDerivative(hrc_vec4 c, hrc_real s) { return (3.0 * c.w * s + 2.0 * c.z) * s + c.y; }
//VTK::Isoparametric
bool hrcIsoparametricPiece(hrc_real t0, hrc_real t1, hrc_vec4 f) { return true; }
hrc_vec3 hrcCaseVector(int c, int k)
{
  return hrc_vec3(cases[c + k], cases[c + k + 1], cases[c + k + 2]);
}
void main()
{
  int id = int(gl_GlobalInvocationID.x);
  if (id >= caseCount)
  {
    return;
  }
  int c = )" + std::to_string(CaseSize) + R"( * id;
  hrcIsoCell cell;
  cell.Origin = hrcCaseVector(c, 0);
  for (int v = 0; v < 8; ++v)
  {
    cell.Points[v] = hrcCaseVector(c, 3 * v) - cell.Origin;
    cell.Values[v] = cases[c + 24 + v];
  }
  cell.Upper = hrcCaseVector(c, 32);
  hrc_vec3 u = hrc_vec3(0.5);
  hrc_vec3 tangent;
  bool converged = hrcIsoInvertAlong(cell, hrcCaseVector(c, 35), hrcCaseVector(c, 38), u, tangent);
  hrc_vec2 field = hrcIsoSample(cell, u, hrcCaseVector(c, 38));
  int r = )" + std::to_string(ResultSize) + R"( * id;
  results[r] = converged ? 1.0 : 0.0;
  results[r + 1] = u.x;
  results[r + 2] = u.y;
  results[r + 3] = u.z;
  results[r + 4] = field.x;
  results[r + 5] = field.y;
  results[r + 6] = hrc_real(hrcFaceBeyond(hrcCaseVector(c, 41)));
  for (int face = 0; face < 6; ++face)
  {
    hrc_real t = 0.0;
    bool found = hrcIsoPatchCrossing(cell, face, hrcCaseVector(c, 35), hrcCaseVector(c, 38), -2.0, 2.0, t);
    results[r + 7 + 2 * face] = found ? 1.0 : 0.0;
    results[r + 8 + 2 * face] = t;
  }
  hrc_vec4 piece = hrc_vec4(cases[c + 44], cases[c + 45], cases[c + 46], cases[c + 47]);
  bool holds = hrcIsoHoldsField(piece, cases[c + 48], hrc_vec2(cases[c + 49], cases[c + 50]), cases[c + 51]);
  results[r + 19] = holds ? 1.0 : 0.0;
  results[r + 20] = tangent.x;
  results[r + 21] = tangent.y;
  results[r + 22] = tangent.z;
  // The track through this point and one a quarter of the cube on, with
  // the tangent and 7/8 of it (exact in float: the shader's literals are
  // float), its start half a step past the second.
  hrcParametricTrack track = hrcNewParametricTrack();
  hrcParametricTrackAdd(track, 0.0, u, tangent, false);
  hrcParametricTrackAdd(track, 0.25, u + hrc_vec3(0.25), 0.875 * tangent, false);
  hrc_vec3 start = hrcParametricTrackStart(track, 0.375, hrc_vec3(1.5));
  results[r + 23] = start.x;
  results[r + 24] = start.y;
  results[r + 25] = start.z;
  results[r + 26] = hrcIsoSampleAlong(cell, u, tangent).y;
}
)";
}

struct Case
{
  int Kind = 0;
  iso::Cell Cell;
  dvec3 X, Direction, Outside;
  // A Hermite piece for HoldsField: its cubic and length, the field at its
  // middle, and the tolerance (the middle's errors make |e| + K h |e'| up to
  // 1.6 times it, so that both answers come up).
  iso::Cubic Piece;
  double Length = 0.0, Tolerance = 0.0;
  iso::Sample Middle{ 0.0, 0.0 };
};

// A random cell of `kind` (0 hexahedron, 1 wedge, 2 pyramid) in the
// packing's layout, a point inside it, a direction and a point outside
// the parametric cube, rounded to Real.
template <typename Real>
Case MakeCase(int kind, std::mt19937_64& random)
{
  std::uniform_real_distribution<double> jitter(-0.2, 0.2), unit(0.0, 1.0), inside(0.1, 0.9),
    around(-0.3, 1.3), offset(-100.0, 100.0);
  const auto round = [](double v) { return static_cast<double>(static_cast<Real>(v)); };
  const dvec3 shift(offset(random), offset(random), offset(random));
  Case c;
  c.Kind = kind;
  for (int v = 0; v < 8; ++v)
  {
    const dvec3 corner((v == 1 || v == 2 || v == 5 || v == 6) ? 1.0 : 0.0,
      (v == 2 || v == 3 || v == 6 || v == 7) ? 1.0 : 0.0, v >= 4 ? 1.0 : 0.0);
    c.Cell.Points[v] = corner + dvec3(jitter(random), jitter(random), jitter(random)) + shift;
    c.Cell.Values[v] = unit(random);
  }
  const auto collapse = [&](int from, int to) {
    c.Cell.Points[to] = c.Cell.Points[from];
    c.Cell.Values[to] = c.Cell.Values[from];
  };
  if (kind == 1) // a wedge: the edges (2, 3) and (6, 7) collapsed
  {
    collapse(2, 3);
    collapse(6, 7);
    c.Cell.Upper.y = 1.0;
  }
  else if (kind == 2) // a pyramid: the top collapsed to its apex
  {
    collapse(4, 5);
    collapse(4, 6);
    collapse(4, 7);
    c.Cell.Upper.z = 1.0;
  }
  for (int v = 0; v < 8; ++v)
  {
    for (int i = 0; i < 3; ++i)
    {
      c.Cell.Points[v][i] = round(c.Cell.Points[v][i]);
    }
    c.Cell.Values[v] = round(c.Cell.Values[v]);
  }
  c.X = c.Cell.Position(dvec3(inside(random), inside(random), inside(random)));
  dvec3 d(unit(random) - 0.5, unit(random) - 0.5, unit(random) - 0.5);
  d /= std::max(glm::length(d), 1e-3);
  d *= std::exp2(2.0 * unit(random) - 1.0); // not of unit length, as a ray's may not be
  c.Outside = dvec3(around(random), around(random), around(random));
  for (int i = 0; i < 3; ++i)
  {
    c.X[i] = round(c.X[i]);
    c.Direction[i] = round(d[i]);
    c.Outside[i] = round(c.Outside[i]);
  }
  std::uniform_real_distribution<double> coefficient(-1.0, 1.0), length(0.05, 1.0), tolerance(-4.0, -2.0);
  c.Piece = iso::Cubic(round(coefficient(random)), round(coefficient(random)),
    round(coefficient(random)), round(coefficient(random)));
  c.Length = round(length(random));
  c.Tolerance = round(std::pow(10.0, tolerance(random)));
  const double middle = 0.5 * c.Length;
  c.Middle.Value = round(vtkHexahedralRayIntegration::EvaluateCubic(c.Piece, middle) +
    0.8 * c.Tolerance * coefficient(random));
  c.Middle.Slope = round(vtkHexahedralRayIntegration::EvaluateCubicDerivative(c.Piece, middle) +
    0.8 * c.Tolerance / (iso::HermiteErrorFactor * c.Length) * coefficient(random));
  return c;
}

// The map's Jacobian at u (columns d x / dr, ds, dt) and its condition
// number in the infinity norm.
double ConditionAt(const iso::Cell& cell, const dvec3& u)
{
  dvec3 columns[3];
  cell.Map(u, columns);
  const glm::dmat3 jacobian(columns[0], columns[1], columns[2]);
  const auto norm = [](const glm::dmat3& m) {
    double worst = 0.0;
    for (int row = 0; row < 3; ++row)
    {
      worst = std::max(worst, std::abs(m[0][row]) + std::abs(m[1][row]) + std::abs(m[2][row]));
    }
    return worst;
  };
  const double det = glm::determinant(jacobian);
  return std::abs(det) > 0.0 ? norm(jacobian) * norm(glm::inverse(jacobian))
                             : std::numeric_limits<double>::infinity();
}

// The bound on the two sides' tangents du/dt = J^-1 d (InvertAlong), from
// the C++ side's u and tangent t. Each side takes J where its last step
// started, within that step of its own u: below tol, or (the steps
// contracting by q < 1/2, size q < tol (1 - q)) below sqrt(tol p) after a
// step of p, taken here as at most 2 (the unclamped steps in these cells,
// from the centre to a point inside the cube); the two u differ by at most
// boundU. J's columns move by at most G = |e| + |f| + |g| + 4 |h| per unit
// of that distance (e, f, g, h the map's rs, rt, st and rst coefficients,
// the parametric point within 1.5 of 0, a distance within 1), so |J^-1 d|
// moves by |J^-1|_F sqrt(3) G times it, to first order (twice that here),
// plus the shader's rounding, `rounding` |t|.
double TangentBound(const iso::Cell& cell, const dvec3& u, const dvec3& tangent, double tol,
  double boundU, double rounding)
{
  const dvec3* p = cell.Points;
  const double e = glm::length(p[0] - p[1] + p[2] - p[3]);
  const double f = glm::length(p[0] - p[1] - p[4] + p[5]);
  const double g = glm::length(p[0] - p[3] - p[4] + p[7]);
  const double h = glm::length(-p[0] + p[1] - p[2] + p[3] + p[4] - p[5] + p[6] - p[7]);
  dvec3 columns[3];
  cell.Map(u, columns);
  const glm::dmat3 inverse = glm::inverse(glm::dmat3(columns[0], columns[1], columns[2]));
  double frobenius = 0.0;
  for (int i = 0; i < 3; ++i)
  {
    frobenius += glm::dot(inverse[i], inverse[i]);
  }
  const double step = std::min(0.5, std::sqrt(2.0 * tol)); // each side's, tol the larger
  const double moved = 2.0 * step + boundU;
  const double t = glm::length(tangent);
  return 2.0 * std::sqrt(frobenius) * std::sqrt(3.0) * (e + f + g + 4.0 * h) * moved * t +
    rounding * t + std::numeric_limits<double>::min();
}

// The bound on the two sides' slopes from their rates (SampleAlong: the
// parametric gradient g at u times the tangent t), each side on its own u
// and t: the tangents differ by at most `tangentBound` (TangentBound), the
// points by `boundU`, along which g moves by at most sqrt(3) G per unit
// (G = |e| + |f| + |g| + 4 |h| of the values' rs, rt, st and rst
// coefficients, as TangentBound's of the points), so the slopes differ by
// |g| tangentBound + sqrt(3) G boundU |t| to first order, plus the
// shader's rounding of g (m e of the values' sum) times |t|_1.
double SampleAlongBound(const iso::Cell& cell, const dvec3& u, const dvec3& tangent,
  double tangentBound, double boundU, double rounding)
{
  const double* v = cell.Values;
  const double e = std::abs(v[0] - v[1] + v[2] - v[3]);
  const double f = std::abs(v[0] - v[1] - v[4] + v[5]);
  const double g = std::abs(v[0] - v[3] - v[4] + v[7]);
  const double h = std::abs(-v[0] + v[1] - v[2] + v[3] + v[4] - v[5] + v[6] - v[7]);
  double derivative[3], sum = 0.0;
  iso::Cell::Trilinear(cell.Values, u, derivative);
  for (int k = 0; k < 8; ++k)
  {
    sum += std::abs(v[k]);
  }
  const double gradient = glm::length(dvec3(derivative[0], derivative[1], derivative[2]));
  const double t1 = std::abs(tangent.x) + std::abs(tangent.y) + std::abs(tangent.z);
  return gradient * tangentBound + std::sqrt(3.0) * (e + f + g + 4.0 * h) * boundU * glm::length(tangent) +
    rounding * sum * t1 + std::numeric_limits<double>::min();
}

// The shader's hrcParametricTrackStart against ParametricTrack::Start on
// the same track (its point u and tangent t, then u + 1/4 and 7/8 t a
// quarter on, the start half a step past): each coordinate's Hermite
// (d = (u1 - u0) / h, then c2 and c3) evaluated at s = 3/8, so within
// `rounding` (m e) of the magnitudes its operations add up, each, (and of
// u + 1/4); as a share of that bound.
double CompareTrackStart(const dvec3& u, const dvec3& t, const dvec3& startGLSL, double rounding)
{
  const double h = 0.25, s = 0.375;
  iso::ParametricTrack track;
  track.Add(0.0, u, t, false);
  track.Add(h, u + dvec3(h), 0.875 * t, false);
  const dvec3 start = track.Start(s, dvec3(1.5));
  double worst = 0.0;
  for (int k = 0; k < 3; ++k)
  {
    const double u0 = std::abs(u[k]), u1 = std::abs(u[k] + h), s0 = std::abs(t[k]),
                 s1 = 0.875 * s0, d = (u0 + u1) / h;
    const double magnitude = u0 + s0 * s + (3.0 * d + 2.0 * s0 + s1) / h * s * s +
      (s0 + s1 + 2.0 * d) / (h * h) * s * s * s;
    const double bound = rounding * (magnitude + 1.0) + std::numeric_limits<double>::min();
    worst = std::max(worst, std::abs(startGLSL[k] - start[k]) / bound);
  }
  return worst;
}

// The rounding of hrcIsoPatchCrossing, to first order, in a precision of
// epsilon e with m = 64 roundings a chain, at the root b (and its a) of the
// patch seen along d (PatchView v, exact but for the C++'s own rounding in
// double). Every vector the shader forms (A, B, C, D, from the points and o
// less the cell's origin, point 0, and their shears onto the plane across
// d, |shear| <= 1) is within s = m e S of its value per component, S the
// sum of the face's points' and o's distances from the origin (1-norms).
// A 2D cross product u x w is then within s (|u| + |w|) + m e |u| |w|, so
// each quadratic coefficient is; the root moves by the coefficients'
// change at b over |q'(b)| = |2 Qa b + Qb|; a = -(c b + d) / (a' b + b')
// (PatchA's row) by its numerator's and denominator's changes; the point
// D + a B + b C + a b A by s (1 + |a| + |b| + |a b|) plus its derivatives
// times da and db plus its own rounding; t = point . d / d . d by that
// times |d| over d . d, plus its rounding. The discriminant's rounding,
// 2 |Qb| dQb + 4 (|Qa| dQc + |Qc| dQa) + m e (Qb^2 + 4 |Qa Qc|), tells
// a pair of roots that rounding may remove.
struct PatchRounding
{
  double A, B, T, Discriminant;
};

PatchRounding PatchCrossingRounding(const iso::Cell& cell, int face, const dvec3& o,
  const dvec3& d, const iso::PatchView& v, double a, double b, double e)
{
  const double m = 64.0;
  const auto l1 = [](const dvec3& x) { return std::abs(x.x) + std::abs(x.y) + std::abs(x.z); };
  const auto l1of2 = [](const glm::dvec2& x) { return std::abs(x.x) + std::abs(x.y); };
  double scale = l1(o - cell.Points[0]);
  for (int i = 0; i < 2; ++i)
  {
    for (int j = 0; j < 2; ++j)
    {
      scale += l1(cell.Points[iso::CornerVertex(iso::FaceCorner(face, i, j))] - cell.Points[0]);
    }
  }
  const double s = m * e * scale;
  const auto cross = [&](const glm::dvec2& x, const glm::dvec2& y) {
    return s * (l1of2(x) + l1of2(y)) + m * e * l1of2(x) * l1of2(y);
  };
  const double dQa = cross(v.A2, v.C2), dQb = cross(v.A2, v.D2) + cross(v.B2, v.C2),
               dQc = cross(v.B2, v.D2);
  PatchRounding r;
  r.Discriminant = 2.0 * std::abs(v.Qb) * dQb + 4.0 * (std::abs(v.Qa) * dQc + std::abs(v.Qc) * dQa) +
    m * e * (v.Qb * v.Qb + 4.0 * std::abs(v.Qa * v.Qc));
  const double slope = std::abs(2.0 * v.Qa * b + v.Qb);
  r.B = (dQa * b * b + dQb * std::abs(b) + dQc) / slope + m * e * std::abs(b);
  const double e0 = v.A2.x * b + v.B2.x, e1 = v.A2.y * b + v.B2.y;
  const int k = std::abs(e0) >= std::abs(e1) ? 0 : 1;
  const double numerator = std::abs(v.C2[k] * b + v.D2[k]);
  const double dNumerator = std::abs(v.C2[k]) * r.B + s * (std::abs(b) + 1.0) + m * e * numerator;
  const double dDenominator = std::abs(v.A2[k]) * r.B + s * (std::abs(b) + 1.0) +
    m * e * std::abs(k == 0 ? e0 : e1);
  r.A = (dNumerator + std::abs(a) * dDenominator) / std::abs(k == 0 ? e0 : e1) + m * e * std::abs(a);
  const dvec3 point = v.D + a * v.B + b * v.C + (a * b) * v.A;
  const double dPoint = s * (1.0 + std::abs(a) + std::abs(b) + std::abs(a * b)) +
    l1(v.B + b * v.A) * r.A + l1(v.C + a * v.A) * r.B +
    m * e * (l1(v.D) + std::abs(a) * l1(v.B) + std::abs(b) * l1(v.C) + std::abs(a * b) * l1(v.A));
  const double dd = glm::dot(d, d);
  r.T = (dPoint * l1(d) + m * e * l1(point) * l1(d)) / dd +
    m * e * std::abs(glm::dot(point, d)) / dd;
  return r;
}

// What the patch-crossing twins did on one kind of cell.
struct PatchTwins
{
  int Compared = 0, Ties = 0, Mismatches = 0;
  double Worst = 0.0; // |t_GLSL - t_C++| over its bound, where both found one
};

// The shader's patch crossings of each face (`results`: found, t) against
// PatchCrossing's along the case's line, within [-2, 2]. Where they differ
// in whether or which, the C++ must see a tie within the rounding bound:
// a root's a or b within it of the acceptance bounds, its t within it of
// the interval's ends or of the other root's, or the discriminant within
// its rounding of 0.
template <typename Real>
void ComparePatchCrossings(const Case& c, const Real* results, double e, PatchTwins& twins)
{
  const double eDouble = std::numeric_limits<double>::epsilon();
  for (int face = 0; face < 6; ++face)
  {
    if (face % 2 == 1 && c.Cell.Upper[face / 2] < 1.5)
    {
      continue; // a collapsed edge or apex: no patch
    }
    ++twins.Compared;
    const iso::PatchView v = iso::ViewPatch(c.Cell, face, c.X, c.Direction);
    const int ia = face / 2 == 0 ? 1 : 0, ib = face / 2 == 2 ? 1 : 2;
    bool tie = v.Qa != 0.0 &&
      std::abs(v.Qb * v.Qb - 4.0 * v.Qa * v.Qc) <=
        PatchCrossingRounding(c.Cell, face, c.X, c.Direction, v, 0.0, 0.0, e).Discriminant;
    double bound = 0.0;
    std::vector<double> accepted;
    for (int i = 0; i < v.Count; ++i)
    {
      const double b = v.Roots[i], a = iso::PatchA(v, b);
      const PatchRounding r = PatchCrossingRounding(c.Cell, face, c.X, c.Direction, v, a, b, e);
      const PatchRounding own = PatchCrossingRounding(c.Cell, face, c.X, c.Direction, v, a, b, eDouble);
      const double t = glm::dot(v.D + a * v.B + b * v.C + (a * b) * v.A, c.Direction) /
        glm::dot(c.Direction, c.Direction);
      const double dT = r.T + own.T;
      const auto near = [](double x, double limit, double margin) { return std::abs(x - limit) <= margin; };
      tie = tie || !(r.B < 1e-2) || near(a, -0.5, r.A + own.A) || near(a, c.Cell.Upper[ia], r.A + own.A) ||
        near(b, -0.5, r.B + own.B) || near(b, c.Cell.Upper[ib], r.B + own.B) || near(t, -2.0, dT) ||
        near(t, 2.0, dT);
      if (a >= -0.5 && a <= c.Cell.Upper[ia] && b >= -0.5 && b <= c.Cell.Upper[ib] && t > -2.0 && t < 2.0)
      {
        accepted.push_back(t);
        bound = accepted.size() == 1 || std::abs(t + 2.0) < std::abs(accepted[0] + 2.0) ? dT : bound;
      }
    }
    if (accepted.size() == 2 && std::abs(std::abs(accepted[0] + 2.0) - std::abs(accepted[1] + 2.0)) <= 2.0 * bound)
    {
      tie = true; // which is nearer tNear is decided by rounding
    }
    double t = 0.0;
    const bool found = iso::PatchCrossing(c.Cell, face, c.X, c.Direction, -2.0, 2.0, t);
    const bool foundGLSL = results[7 + 2 * face] != 0.0;
    const double tGLSL = results[8 + 2 * face];
    if (found != foundGLSL || (found && std::abs(tGLSL - t) > bound))
    {
      twins.Ties += tie ? 1 : 0;
      twins.Mismatches += tie ? 0 : 1;
      if (!tie && std::getenv("HRC_ISO_DEBUG"))
      {
        std::cerr << "face " << face << ": C++ " << found << " " << t << ", GLSL " << foundGLSL << " "
                  << tGLSL << ", bound " << bound << std::endl;
      }
    }
    else if (found)
    {
      twins.Worst = std::max(twins.Worst, std::abs(tGLSL - t) / bound);
    }
  }
}

// HoldsField's answer against hrcIsoHoldsField's: they may differ only where
// |e| + K h |e'| is within their rounding of the tolerance (m roundings of
// the values summed, in each precision).
bool HoldsFieldTie(const Case& c, double e)
{
  const double m = 64.0, K = iso::HermiteErrorFactor, s = 0.5 * c.Length;
  const iso::Cubic& p = c.Piece;
  const double e0 = c.Middle.Value - vtkHexahedralRayIntegration::EvaluateCubic(p, s);
  const double e1 = c.Middle.Slope - vtkHexahedralRayIntegration::EvaluateCubicDerivative(p, s);
  const double size0 = std::abs(c.Middle.Value) + std::abs(p.x) + std::abs(p.y) * s +
    std::abs(p.z) * s * s + std::abs(p.w) * s * s * s;
  const double size1 = std::abs(c.Middle.Slope) + std::abs(p.y) + 2.0 * std::abs(p.z) * s +
    3.0 * std::abs(p.w) * s * s;
  const double margin = m * (e + std::numeric_limits<double>::epsilon()) *
    (size0 + K * c.Length * size1 + c.Tolerance);
  return std::abs(std::abs(e0) + K * c.Length * std::abs(e1) - c.Tolerance) <= margin;
}

// Whether FaceBeyond's choice at u is a tie: its two largest excesses
// within `margin`.
bool FaceTie(const dvec3& u, double margin)
{
  std::vector<double> excess{ 1e-9 };
  for (int k = 0; k < 3; ++k)
  {
    excess.push_back(-u[k]);
    excess.push_back(u[k] - 1.0);
  }
  std::sort(excess.begin(), excess.end(), std::greater<double>());
  return excess[0] - excess[1] <= margin;
}

template <typename Real>
int RunPrecision(int count)
{
  const bool fp64 = std::is_same<Real, double>::value;
  const char* name = fp64 ? "double" : "single";
  std::string source = hexraycast_osmesa::ComputeHeader(fp64);
  std::string main = ComputeMain();
  hexraycast_osmesa::Replace(
    main, "//VTK::Isoparametric", iso::ConstantsGLSL() + vtkHexahedralIsoparametricGLSL);
  source += main;
  const GLuint program = Compile(source);
  if (!program)
  {
    return 1;
  }
  std::mt19937_64 random(fp64 ? 20261217 : 20261216);
  std::vector<Case> cases;
  std::vector<Real> data;
  for (int k = 0; k < count; ++k)
  {
    cases.push_back(MakeCase<Real>(k % 3, random));
    const Case& c = cases.back();
    for (int v = 0; v < 8; ++v)
    {
      data.insert(data.end(), { static_cast<Real>(c.Cell.Points[v].x),
        static_cast<Real>(c.Cell.Points[v].y), static_cast<Real>(c.Cell.Points[v].z) });
    }
    for (int v = 0; v < 8; ++v)
    {
      data.push_back(static_cast<Real>(c.Cell.Values[v]));
    }
    for (const dvec3& vector : { c.Cell.Upper, c.X, c.Direction, c.Outside })
    {
      data.insert(data.end(),
        { static_cast<Real>(vector.x), static_cast<Real>(vector.y), static_cast<Real>(vector.z) });
    }
    for (double v : { c.Piece.x, c.Piece.y, c.Piece.z, c.Piece.w, c.Length, c.Middle.Value,
           c.Middle.Slope, c.Tolerance })
    {
      data.push_back(static_cast<Real>(v));
    }
  }
  const GLuint input = hexraycast_osmesa::Buffer(0, data);
  const GLuint output =
    hexraycast_osmesa::Buffer(1, std::vector<Real>(static_cast<size_t>(ResultSize) * count, Real(0)));
  glUseProgram(program);
  glUniform1i(glGetUniformLocation(program, "caseCount"), count);
  glDispatchCompute((count + 63) / 64, 1, 1);
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  const std::vector<Real> results =
    hexraycast_osmesa::ReadBuffer<Real>(output, static_cast<size_t>(ResultSize) * count);

  const double e = std::numeric_limits<Real>::epsilon(), m = 64.0;
  const double tol = std::max(iso::NewtonTolerance, m * e);
  int failed = 0;
  for (int kind = 0; kind < 3; ++kind)
  {
    int cells = 0, unconverged = 0, cppUnconverged = 0, ties = 0, faceMismatches = 0;
    int holdsTies = 0, holdsMismatches = 0, holdsTrue = 0;
    PatchTwins patches;
    double worstU = 0.0, worstValue = 0.0, worstSlope = 0.0; // as shares of their bounds
    double worstTangent = 0.0, worstStart = 0.0, worstAlong = 0.0;
    for (int k = 0; k < count; ++k)
    {
      const Case& c = cases[k];
      if (c.Kind != kind)
      {
        continue;
      }
      ++cells;
      const Real* r = results.data() + static_cast<size_t>(ResultSize) * k;
      dvec3 u(0.5), tangent;
      const bool converged = c.Cell.InvertAlong(c.X, c.Direction, u, tangent);
      cppUnconverged += converged ? 0 : 1;
      ComparePatchCrossings(c, r, e, patches);
      const bool holds = iso::HoldsField(c.Piece, c.Length, c.Middle, c.Tolerance);
      holdsTrue += holds ? 1 : 0;
      if (holds != (r[19] != 0))
      {
        const bool tie = HoldsFieldTie(c, e);
        holdsTies += tie ? 1 : 0;
        holdsMismatches += tie ? 0 : 1;
      }
      const int face = iso::FaceBeyond(c.Outside);
      if (face != static_cast<int>(r[6]))
      {
        const bool tie = FaceTie(c.Outside, m * e);
        ties += tie ? 1 : 0;
        faceMismatches += tie ? 0 : 1;
      }
      if (!converged)
      {
        continue;
      }
      if (r[0] == 0)
      {
        ++unconverged; // the shader did not converge where the C++ did
        continue;
      }
      const dvec3 uGLSL(r[1], r[2], r[3]);
      const double kappa = ConditionAt(c.Cell, u);
      const double boundU = 2.0 * tol + m * e * kappa;
      double value, slope;
      c.Cell.Sample(u, c.Direction, value, slope);
      double derivative[3];
      iso::Cell::Trilinear(c.Cell.Values, u, derivative);
      const dvec3 parametric(derivative[0], derivative[1], derivative[2]);
      double sum = 0.0;
      for (int v = 0; v < 8; ++v)
      {
        sum += std::abs(c.Cell.Values[v]);
      }
      const double gradient = glm::length(c.Cell.Gradient(u));
      const double boundValue = (std::abs(parametric.x) + std::abs(parametric.y) +
                                  std::abs(parametric.z)) * boundU + m * e * sum;
      const double boundSlope =
        (std::abs(slope) + gradient * glm::length(c.Direction)) * (m * e * kappa + 8.0 * boundU);
      const double du = std::max({ std::abs(uGLSL.x - u.x), std::abs(uGLSL.y - u.y),
        std::abs(uGLSL.z - u.z) });
      worstU = std::max(worstU, du / boundU);
      worstValue = std::max(worstValue, std::abs(r[4] - value) / boundValue);
      worstSlope = std::max(worstSlope, std::abs(r[5] - slope) / boundSlope);
      const dvec3 tangentGLSL(r[20], r[21], r[22]);
      const double tangentBound = TangentBound(c.Cell, u, tangent, tol, boundU, m * e * kappa);
      worstTangent = std::max(worstTangent, glm::length(tangentGLSL - tangent) / tangentBound);
      double alongValue, alongSlope;
      c.Cell.SampleAlong(u, tangent, alongValue, alongSlope);
      worstAlong = std::max(worstAlong,
        std::abs(r[26] - alongSlope) / SampleAlongBound(c.Cell, u, tangent, tangentBound, boundU, m * e));
      worstStart = std::max(worstStart, CompareTrackStart(uGLSL, tangentGLSL, dvec3(r[23], r[24], r[25]), m * e));
    }
    const bool ok = cells > 0 && unconverged == 0 && faceMismatches == 0 && worstU <= 1.0 &&
      worstValue <= 1.0 && worstSlope <= 1.0 && worstTangent <= 1.0 && worstStart <= 1.0 &&
      worstAlong <= 1.0 &&
      cppUnconverged < cells / 100 + 1 &&
      patches.Mismatches == 0 && patches.Worst <= 1.0 && patches.Ties <= patches.Compared / 100 &&
      holdsMismatches == 0 && holdsTrue > cells / 10 && holdsTrue < cells - cells / 10;
    failed += ok ? 0 : 1;
    std::cout << "| " << KindNames[kind] << " | " << name << " | " << cells << " | "
              << cppUnconverged << " | " << unconverged << " | " << worstU << " | " << worstValue
              << " | " << worstSlope << " | " << worstTangent << " | " << worstAlong << " | "
              << worstStart << " | "
              << faceMismatches << " (" << ties << " ties) | "
              << patches.Compared << " / " << patches.Mismatches << " (" << patches.Ties << " ties) / "
              << patches.Worst << " | " << holdsTrue << " / " << holdsMismatches << " (" << holdsTies
              << " ties) | " << (ok ? "ok" : "FAILED") << " |" << std::endl;
  }
  glDeleteBuffers(1, &input);
  glDeleteBuffers(1, &output);
  glDeleteProgram(program);
  return failed;
}
// PatchCrossing against Newton's inversion (C++ only): along the line
// through each case's point, the crossing of each face's bilinear patch,
// inverted, lies on the face's bound.
int CheckPatchCrossings(int count)
{
  std::mt19937_64 random(20261218);
  const double e = std::numeric_limits<double>::epsilon(), m = 64.0, tol = iso::NewtonTolerance;
  int crossings = 0, unconverged = 0, outside = 0;
  double worst = 0.0;
  for (int k = 0; k < count; ++k)
  {
    const Case c = MakeCase<double>(k % 3, random);
    for (int face = 0; face < 6; ++face)
    {
      if (face % 2 == 1 && c.Cell.Upper[face / 2] < 1.5)
      {
        continue; // a collapsed edge or apex: no patch
      }
      double t;
      if (!iso::PatchCrossing(c.Cell, face, c.X, c.Direction, -2.0, 2.0, t))
      {
        continue;
      }
      ++crossings;
      dvec3 u(0.5);
      if (!c.Cell.Invert(c.X + t * c.Direction, u))
      {
        ++unconverged;
        continue;
      }
      // Outside the face itself the map's extension folds (the point has
      // another parametric point, which Newton's method may find instead).
      const int ka = face / 2 == 0 ? 1 : 0, kb = face / 2 == 2 ? 1 : 2;
      if (!(u[ka] >= 0.0 && u[ka] <= 1.0 && u[kb] >= 0.0 && u[kb] <= 1.0))
      {
        ++outside;
        continue;
      }
      const double excess = std::abs(u[face / 2] - face % 2);
      const double bound = 2.0 * tol + m * e * ConditionAt(c.Cell, u);
      worst = std::max(worst, excess / bound);
    }
  }
  const bool ok = crossings > count && unconverged < count / 100 + 1 && worst <= 1.0;
  std::cout << "PatchCrossing: " << crossings << " crossings, " << unconverged << " not inverted, "
            << outside << " off the face; on it, the worst distance from the face's bound / bound "
            << worst << (ok ? " ok" : " FAILED") << std::endl;
  return ok ? 0 : 1;
}
} // namespace

int TestHexahedralIsoparametric(int argc, char* argv[])
{
  const int count = argc > 1 ? std::max(3, std::atoi(argv[1])) : 3000;
  return hexraycast_osmesa::RunMain("isoparametric", [&] {
    std::cout << "| cells | precision | cases | C++ not converged | GLSL not converged where C++ "
                 "did | worst u / bound | worst value / bound | worst slope / bound | worst tangent / "
                 "bound | worst slope from the tangent / bound | worst track start / bound | face beyond "
                 "differs | patch crossings: faces / differ / worst t / bound | holds field: true / "
                 "differ | |"
              << std::endl;
    int failed = RunPrecision<float>(count);
    failed += RunPrecision<double>(count);
    failed += CheckPatchCrossings(count);
    return failed;
  });
}
