// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file   vtkHexahedralIsoparametric.h
 * @brief  The field VTK interpolates in a cell, and cubics along a ray that
 *         hold it within a tolerance (the ISOPARAMETRIC_FIELD model).
 *
 * VTK interpolates a hexahedron's vertex values trilinearly in its
 * parametric coordinates (r, s, t) in [0, 1]^3, which the trilinear map of
 * its vertices takes to space (vtkHexahedron's InterpolationFunctions and
 * EvaluatePosition). A pyramid or a wedge laid out as a hexahedron with
 * collapsed edges (vtkHexahedralMesh) gets VTK's own pyramid and wedge
 * interpolation from the same map: the pyramid's weights are the
 * hexahedron's with its top four summed, the wedge's triangle weights are
 * its square's collapsed onto the triangle, linear in the triangle's
 * barycentric coordinates.
 *
 * - **Inversion.** Newton's method on the map, from the cubic Hermite
 *   through the parametric points of the last two samples along the ray in
 *   the cell and their rates along it (ParametricTrack; the centre first,
 *   then the line along the last point's rate), to 1e-13 of
 *   the parametric cube, at most 32 iterations, each step at most half the
 *   cube and the point kept within [-0.5, 1.5]^3, and at most 1 along a
 *   wedge's or a pyramid's collapsed direction, past which the map folds
 *   back onto the cell (near the collapsed edge or apex it is nearly
 *   singular; a point on it, where it is singular, steps back towards the
 *   centre).
 * - **Which cell.** The walk's cells are bounded by their faces' triangles,
 *   VTK's by the faces' bilinear patches. Where the ray is in the walk's
 *   cell but beyond the patch (the parametric point is outside the cube),
 *   the value is the neighbour's across that face, as VTK's locator would
 *   find it; the field is then continuous, with a kink where the ray
 *   crosses the patch, which is found in closed form (PatchCrossing: a
 *   quadratic) and the pieces made on either side of it.
 * - **Along the ray.** Over a cell's segment the field is held by the cubic
 *   Hermite of its values and slopes at the segment's ends (the slope from
 *   the gradient, J^-T times the parametric one), checked by the value and
 *   the slope at its middle (HoldsField); where it is off by more than the
 *   tolerance the segment is halved, at most 12 times (4,096 pieces), the
 *   samples reused. Each
 *   piece's cubic goes through the fitted model's machinery: splitting,
 *   quadrature, iso-surface roots, projections.
 *
 * This header is internal to the module (not wrapped, not installed).
 */

#ifndef vtkHexahedralIsoparametric_h
#define vtkHexahedralIsoparametric_h

#include "vtkHexahedralRayIntegration.h" // Cubic

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace vtkHexahedralIsoparametric
{
/// Newton's tolerance on the parametric point, in double precision (the
/// GLSL takes the larger of it and 64 ulps of its own precision).
constexpr double NewtonTolerance = 1e-13;

/// HoldsField's factor K = 16 / (50 sqrt 5), rounded up (derived there).
constexpr double HermiteErrorFactor = 0.14311;

/// The constants above as GLSL (HRC_ISO_NEWTON_TOLERANCE,
/// HRC_ISO_HERMITE_FACTOR), for shaders/vtkHexahedralIsoparametric.glsl.
inline std::string ConstantsGLSL()
{
  std::ostringstream out;
  out.precision(17);
  out << std::showpoint; // float literals
  out << "#define HRC_ISO_NEWTON_TOLERANCE " << NewtonTolerance << "\n";
  out << "#define HRC_ISO_HERMITE_FACTOR " << HermiteErrorFactor << "\n";
  return out.str();
}

/**
 * The largest last Newton step after which the field's slope at the point
 * found is taken from that step's Jacobian (SampleOnTrack, below), for a
 * field tolerance of `toleranceFraction` of the scalar range. The slope is
 * then off by at most about s L of itself, s the step and L = ||J^-1||
 * ||dJ/du|| the cell's departure from a parallelepiped; the Hermite pieces'
 * ends are off by at most 4/27 h of the slope's error, which over a piece
 * of variation h |f'| within the range is s L (4/27) of the range: a tenth of
 * the tolerance takes a tenth of it where L is about 1, and HoldsField's
 * check (by the value, found exactly) halves the piece where it is more.
 * The GLSL takes at least its own Newton tolerance, to which its point is
 * found anyway.
 */
inline double SettledStep(double toleranceFraction)
{
  return 0.1 * toleranceFraction;
}

using vtkHexahedralRayIntegration::Cubic;
using vtkHexahedralRayIntegration::dvec3;

/// A cell's vertices (VTK_HEXAHEDRON order, repeats included) and values.
struct Cell
{
  dvec3 Points[8];
  double Values[8];
  /// The parametric point's upper bounds while inverting: 1 along a
  /// collapsed direction (a wedge's s, a pyramid's t), beyond which the map
  /// folds back onto the cell (another branch, outside it), 1.5 elsewhere.
  dvec3 Upper = dvec3(1.5);

  /**
   * The trilinear interpolant of the vertex quantities c (VTK_HEXAHEDRON
   * order) at u, and its derivatives along r, s and t: linear along the
   * four edges in r, then in s, then in t (vtkHexahedron's interpolation
   * functions, summed in about a third of the operations; the derivatives
   * come from the same edge differences).
   */
  template <class T>
  static T Trilinear(const T c[8], const dvec3& u, T derivative[3])
  {
    const double r = u.x, s = u.y, t = u.z;
    const T e0 = c[1] - c[0], e1 = c[2] - c[3], e2 = c[5] - c[4], e3 = c[6] - c[7];
    const T a = c[0] + r * e0, b = c[3] + r * e1, d = c[4] + r * e2, e = c[7] + r * e3;
    const T ab = a + s * (b - a), de = d + s * (e - d);
    const T along0 = e0 + s * (e1 - e0), along1 = e2 + s * (e3 - e2);
    derivative[0] = along0 + t * (along1 - along0);
    derivative[1] = (b - a) + t * ((e - d) - (b - a));
    derivative[2] = de - ab;
    return ab + t * derivative[2];
  }

  /// The inverse of a matrix with columns c: its rows are the columns'
  /// cross products over the determinant (Det, 0 if singular).
  struct Inverse
  {
    dvec3 Rows[3];
    double Det;
    explicit Inverse(const dvec3 c[3])
      : Rows{ glm::cross(c[1], c[2]), glm::cross(c[2], c[0]), glm::cross(c[0], c[1]) }
      , Det(glm::dot(c[0], this->Rows[0]))
    {
    }
    /// The inverse times v.
    dvec3 Times(const dvec3& v) const
    {
      return dvec3(glm::dot(this->Rows[0], v), glm::dot(this->Rows[1], v), glm::dot(this->Rows[2], v)) *
        (1.0 / this->Det);
    }
    /// The inverse's transpose times g.
    dvec3 TransposeTimes(const dvec3& g) const
    {
      return (g.x * this->Rows[0] + g.y * this->Rows[1] + g.z * this->Rows[2]) * (1.0 / this->Det);
    }
  };

  /// The trilinear map's position at u and its Jacobian's columns (d
  /// position / dr, ds, dt).
  dvec3 Map(const dvec3& u, dvec3 jacobian[3]) const { return Trilinear(this->Points, u, jacobian); }

  /// The parametric point of x, by Newton's method from `u` (updated);
  /// whether it converged.
  bool Invert(const dvec3& x, dvec3& u) const
  {
    dvec3 tangent;
    return this->InvertAlong(x, dvec3(0.0), u, tangent);
  }

  /// Invert, and where it converged, how fast the parametric point moves
  /// along `direction` there (du/dt = J^-1 direction, with the last step's
  /// Jacobian: within that step's size of the point's).
  bool InvertAlong(const dvec3& x, const dvec3& direction, dvec3& u, dvec3& tangent) const
  {
    double lastStep;
    return this->InvertAlong(x, direction, u, tangent, lastStep);
  }

  /// The same, and the size of the last step taken (`lastStep`): the
  /// tangent's Jacobian is that far from the point's.
  bool InvertAlong(
    const dvec3& x, const dvec3& direction, dvec3& u, dvec3& tangent, double& lastStep) const
  {
    double previous = 0.0; // the last step's size
    for (int iteration = 0; iteration < 32; ++iteration)
    {
      dvec3 jacobian[3];
      const dvec3 position = this->Map(u, jacobian);
      const Inverse inverse(jacobian);
      if (!(std::abs(inverse.Det) > 1e-300))
      {
        u = 0.5 * (u + dvec3(0.5)); // on a collapsed edge or apex: step back towards the centre
        continue;
      }
      dvec3 step = inverse.Times(x - position);
      const double size = std::max(std::abs(step.x), std::max(std::abs(step.y), std::abs(step.z)));
      // Near a collapsed edge or apex (a wedge's, a pyramid's) the map is
      // nearly singular and a full step can leave for another branch: at
      // most half the cube a step, and never far outside it.
      step *= size > 0.5 ? 0.5 / size : 1.0;
      u = glm::clamp(u + step, dvec3(-0.5), this->Upper);
      if (Converged(size, previous, NewtonTolerance))
      {
        tangent = inverse.Times(direction);
        lastStep = size;
        return true;
      }
      previous = size;
    }
    return false;
  }

  /**
   * Whether Newton's method is within `tolerance` once its step of `size`
   * (after one of `previous`, 0 for none) is taken: the step was below it,
   * or the steps contract by a ratio q < 1/2, so that those still to come
   * sum to at most size q / (1 - q) (one step fewer where the convergence is
   * quadratic).
   */
  static bool Converged(double size, double previous, double tolerance)
  {
    const double q = size < 0.5 * previous ? size / previous : 1.0;
    return size < tolerance || size * q < tolerance * (1.0 - q);
  }

  /// The trilinear map's position at parametric point u.
  dvec3 Position(const dvec3& u) const
  {
    dvec3 jacobian[3];
    return this->Map(u, jacobian);
  }

  /// The interpolated value at parametric point u.
  double Value(const dvec3& u) const
  {
    double parametric[3];
    return Trilinear(this->Values, u, parametric);
  }

  /// The interpolated value at u and its derivative along `direction`.
  void Sample(const dvec3& u, const dvec3& direction, double& value, double& slope) const
  {
    double parametric[3];
    value = Trilinear(this->Values, u, parametric);
    slope = glm::dot(this->GradientOf(u, dvec3(parametric[0], parametric[1], parametric[2])), direction);
  }

  /// The interpolated value at u and its derivative along the ray, from
  /// the parametric point's rate du/dt there (`tangent`): the parametric
  /// gradient times it (the chain rule; no Jacobian to invert).
  void SampleAlong(const dvec3& u, const dvec3& tangent, double& value, double& slope) const
  {
    double parametric[3];
    value = Trilinear(this->Values, u, parametric);
    slope = (parametric[0] * tangent.x + parametric[1] * tangent.y) + parametric[2] * tangent.z;
  }

  /// The interpolated field's gradient in space at parametric point u.
  dvec3 Gradient(const dvec3& u) const
  {
    double parametric[3];
    Trilinear(this->Values, u, parametric);
    return this->GradientOf(u, dvec3(parametric[0], parametric[1], parametric[2]));
  }

private:
  // The gradient in space of a field whose parametric gradient at u is
  // `parametric` (J^-T times it; 0 where the map is singular).
  dvec3 GradientOf(const dvec3& u, const dvec3& parametric) const
  {
    dvec3 jacobian[3];
    this->Map(u, jacobian);
    const Inverse inverse(jacobian);
    return std::abs(inverse.Det) > 0.0 ? inverse.TransposeTimes(parametric) : dvec3(0.0);
  }
};

/// A value and its derivative along the ray.
struct Sample
{
  double Value, Slope;
};

/// The cubic in s = t - a with the values and slopes of `fa` at a and `fb`
/// at b (cubic Hermite).
inline Cubic Hermite(const Sample& fa, const Sample& fb, double h)
{
  if (!(h > 0.0))
  {
    return Cubic(fa.Value, 0.0, 0.0, 0.0);
  }
  const double d = (fb.Value - fa.Value) / h;
  const double c2 = (3.0 * d - 2.0 * fa.Slope - fb.Slope) / h;
  const double c3 = (fa.Slope + fb.Slope - 2.0 * d) / (h * h);
  return Cubic(fa.Value, fa.Slope, c2, c3);
}

/**
 * The parametric points found along a ray in one cell and how fast each
 * moves along the ray (du/dt), where the next inversion starts: on the
 * cubic Hermite through the last two, else on the line from the last along
 * its rate, else at the centre: closer than the line through the last two
 * points, by the curvature of the point's path (FieldModels.md).
 */
struct ParametricTrack
{
  double T[2] = { 0.0, 0.0 };
  dvec3 U[2] = { dvec3(0.5), dvec3(0.5) };
  dvec3 Slope[2] = { dvec3(0.0), dvec3(0.0) }; // du/dt
  int Count = 0;
  /// The last point's last Newton step was at most Locate's `settledStep`:
  /// its rate (from the Jacobian before that step) gives the field's slope
  /// there (SampleOnTrack, below).
  bool Settled = false;

  /// Where Newton's method starts for the ray's point t, within [-0.5, upper].
  dvec3 Start(double t, const dvec3& upper) const
  {
    if (this->Count == 0)
    {
      return this->U[1];
    }
    if (this->Count < 2 || this->T[1] == this->T[0])
    {
      return glm::clamp(this->U[1] + (t - this->T[1]) * this->Slope[1], dvec3(-0.5), upper);
    }
    // Each coordinate's Hermite, from the earlier of the two points.
    const int a = this->T[0] < this->T[1] ? 0 : 1, b = 1 - a;
    dvec3 start;
    for (int k = 0; k < 3; ++k)
    {
      const Cubic p = Hermite(Sample{ this->U[a][k], this->Slope[a][k] },
        Sample{ this->U[b][k], this->Slope[b][k] }, this->T[b] - this->T[a]);
      start[k] = vtkHexahedralRayIntegration::EvaluateCubic(p, t - this->T[a]);
    }
    return glm::clamp(start, dvec3(-0.5), upper);
  }

  void Add(double t, const dvec3& u, const dvec3& slope, bool settled)
  {
    this->Settled = settled;
    this->T[0] = this->T[1];
    this->U[0] = this->U[1];
    this->Slope[0] = this->Slope[1];
    this->T[1] = t;
    this->U[1] = u;
    this->Slope[1] = slope;
    this->Count = std::min(this->Count + 1, 2);
  }
};

/**
 * The parametric point u in c of the ray's point x at t: Newton's method
 * from the track's start, and where it does not converge, from the centre.
 * Whether it converged; the point found is added to the track, settled
 * where the last step was at most `settledStep` (SettledStep).
 */
inline bool Locate(const Cell& c, const dvec3& x, const dvec3& direction, double t,
  ParametricTrack& track, dvec3& u, double settledStep)
{
  dvec3 slope;
  double lastStep;
  u = track.Start(t, c.Upper);
  if (!c.InvertAlong(x, direction, u, slope, lastStep))
  {
    u = dvec3(0.5);
    if (!c.InvertAlong(x, direction, u, slope, lastStep))
    {
      return false;
    }
  }
  track.Add(t, u, slope, lastStep <= settledStep);
  return true;
}

/**
 * The field's value and slope along the ray at the track's last point u
 * (Locate's): where that point settled, the parametric gradient times its
 * rate du/dt, whose Jacobian is within the last step of u's (SettledStep
 * bounds what that costs); else from the Jacobian at u (Cell::Sample).
 */
inline void SampleOnTrack(const Cell& c, const dvec3& u, const ParametricTrack& track,
  const dvec3& direction, double& value, double& slope)
{
  if (track.Settled)
  {
    c.SampleAlong(u, track.Slope[1], value, slope);
  }
  else
  {
    c.Sample(u, direction, value, slope);
  }
}

/// A piece of a cell's segment, [T0, T1] along the ray, and the cubic in
/// t - T0 that holds the field there.
struct Piece
{
  double T0, T1;
  Cubic F;
};

/// Whether parametric point u lies in the cell (within 1e-9), and if not,
/// the local face (vtkHexahedralMesh::GetFaceVertices) it lies beyond most.
inline int FaceBeyond(const dvec3& u)
{
  int face = -1;
  double worst = 1e-9;
  for (int k = 0; k < 3; ++k)
  {
    if (-u[k] > worst)
    {
      worst = -u[k];
      face = 2 * k; // r = 0: face 0 (0, 4, 7, 3); s = 0: face 2; t = 0: face 4
    }
    if (u[k] - 1.0 > worst)
    {
      worst = u[k] - 1.0;
      face = 2 * k + 1;
    }
  }
  return face;
}

/// The cell's vertex (VTK_HEXAHEDRON order) at the parametric corner u (each 0 or 1).
inline int CornerVertex(const dvec3& u)
{
  const bool r = u.x > 0.5, s = u.y > 0.5;
  return (u.z > 0.5 ? 4 : 0) + (s ? (r ? 2 : 3) : (r ? 1 : 0));
}

/// The parametric corner (a, b) of local face `face`: the face's bound
/// along k = face / 2, a and b along the other two axes in order.
inline dvec3 FaceCorner(int face, int a, int b)
{
  const int k = face / 2;
  dvec3 u(0.0);
  u[k] = face % 2;
  u[k == 0 ? 1 : 0] = a;
  u[k == 2 ? 1 : 2] = b;
  return u;
}

/// A face's bilinear patch seen along a ray (PatchCrossing, below).
struct PatchView
{
  dvec3 A, B, C, D;          ///< the patch P00 + B a + C b + A a b, and D = P00 - o
  glm::dvec2 A2, B2, C2, D2; ///< A, B, C, D sheared onto the plane across d
  double Qa, Qb, Qc;         ///< the quadratic Qa b^2 + Qb b + Qc = 0
  double Roots[2];
  int Count; ///< of roots
};

/// The patch of the cell's local face `face` seen along d from o, and its
/// quadratic's roots (stable form: q = -(Qb + sign(Qb) sqrt(disc)) / 2,
/// roots q / Qa and Qc / q).
inline PatchView ViewPatch(const Cell& c, int face, const dvec3& o, const dvec3& d)
{
  PatchView v;
  const dvec3 p00 = c.Points[CornerVertex(FaceCorner(face, 0, 0))];
  const dvec3 p10 = c.Points[CornerVertex(FaceCorner(face, 1, 0))];
  const dvec3 p01 = c.Points[CornerVertex(FaceCorner(face, 0, 1))];
  const dvec3 p11 = c.Points[CornerVertex(FaceCorner(face, 1, 1))];
  v.B = p10 - p00;
  v.C = p01 - p00;
  v.D = p00 - o;
  v.A = (p11 - p10) - v.C;
  int z = std::abs(d.x) >= std::abs(d.y) ? 0 : 1;
  z = std::abs(d.z) > std::abs(d[z]) ? 2 : z;
  const int x = (z + 1) % 3, y = (z + 2) % 3;
  const glm::dvec2 shear(d[x] / d[z], d[y] / d[z]);
  v.A2 = glm::dvec2(v.A[x], v.A[y]) - v.A[z] * shear;
  v.B2 = glm::dvec2(v.B[x], v.B[y]) - v.B[z] * shear;
  v.C2 = glm::dvec2(v.C[x], v.C[y]) - v.C[z] * shear;
  v.D2 = glm::dvec2(v.D[x], v.D[y]) - v.D[z] * shear;
  v.Qa = v.A2.x * v.C2.y - v.A2.y * v.C2.x;
  v.Qb = (v.A2.x * v.D2.y - v.A2.y * v.D2.x) + (v.B2.x * v.C2.y - v.B2.y * v.C2.x);
  v.Qc = v.B2.x * v.D2.y - v.B2.y * v.D2.x;
  v.Roots[0] = v.Roots[1] = 0.0;
  v.Count = 0;
  if (v.Qa == 0.0)
  {
    v.Roots[0] = -v.Qc / v.Qb;
    v.Count = v.Qb != 0.0 ? 1 : 0;
  }
  else
  {
    const double discriminant = v.Qb * v.Qb - 4.0 * v.Qa * v.Qc;
    if (discriminant >= 0.0)
    {
      const double q =
        -0.5 * (v.Qb + (v.Qb >= 0.0 ? std::sqrt(discriminant) : -std::sqrt(discriminant)));
      v.Roots[0] = q / v.Qa;
      v.Roots[1] = v.Qc / q;
      v.Count = q != 0.0 ? 2 : 1;
    }
  }
  return v;
}

/// The patch's other coordinate a at its root b, from the better
/// conditioned of its two equations (the one with the larger coefficient of a).
inline double PatchA(const PatchView& v, double b)
{
  const double e0 = v.A2.x * b + v.B2.x, e1 = v.A2.y * b + v.B2.y;
  const bool first = std::abs(e0) >= std::abs(e1);
  return -(first ? v.C2.x * b + v.D2.x : v.C2.y * b + v.D2.y) / (first ? e0 : e1);
}

/**
 * Where the ray o + t d crosses the bilinear patch of the cell's local face
 * `face` (r = 0, r = 1, s = 0, s = 1, t = 0, t = 1 for faces 0 to 5, as
 * FaceBeyond numbers them), its other two parametric coordinates within
 * [-0.5, Upper]: of its crossings strictly between tNear and tFar, the one
 * nearest tNear (`t`); whether there is one. There the parametric point of
 * the ray's point reaches the face's bound, and the field has its kink.
 *
 * The patch is P00 + B a + C b + A a b (a and b the two other parametric
 * coordinates). Seen along d (each vector sheared onto the plane across d,
 * as the walk places points), the ray's point is where
 * A' a b + B' a + C' b + D' = 0, D' = P00 - o: two equations, whose
 * elimination of a b leaves the quadratic
 * (A' x C') b^2 + (A' x D' + B' x C') b + B' x D' = 0 (x: the 2D cross
 * product); a follows from the better conditioned of the two, t from the
 * point.
 */
inline bool PatchCrossing(const Cell& c, int face, const dvec3& o, const dvec3& d, double tNear,
  double tFar, double& t)
{
  const int k = face / 2, ia = k == 0 ? 1 : 0, ib = k == 2 ? 1 : 2;
  const PatchView v = ViewPatch(c, face, o, d);
  const double low = std::min(tNear, tFar), high = std::max(tNear, tFar);
  bool found = false;
  for (int i = 0; i < v.Count; ++i)
  {
    const double b = v.Roots[i];
    const double a = PatchA(v, b);
    if (!(a >= -0.5 && a <= c.Upper[ia] && b >= -0.5 && b <= c.Upper[ib]))
    {
      continue;
    }
    const dvec3 point = v.D + a * v.B + b * v.C + (a * b) * v.A;
    const double crossing = glm::dot(point, d) / glm::dot(d, d);
    if (crossing > low && crossing < high && (!found || std::abs(crossing - tNear) < std::abs(t - tNear)))
    {
      t = crossing;
      found = true;
    }
  }
  return found;
}

/**
 * Whether the cubic Hermite p of a piece of length h holds the field within
 * `tolerance`, from the field's value and slope at the piece's middle
 * (`middle`). A cubic Hermite's error is e(s) = f^(4)(xi) / 24 s^2 (h - s)^2;
 * with f^(4) taken linear along the piece (the next term of its expansion),
 * e(s) = (A + B (s - h/2)) s^2 (h - s)^2, whose value and slope at the
 * middle are A h^4 / 16 and B h^4 / 16. Over the piece it is then at most
 * |e| + K h |e'| for the errors e and e' of the value and the slope at the
 * middle, K = 16 / (50 sqrt 5) (the largest of s^2 (h - s)^2 |s - h/2| is
 * h^5 / (50 sqrt 5)).
 */
inline bool HoldsField(const Cubic& p, double h, const Sample& middle, double tolerance)
{
  const double e = middle.Value - vtkHexahedralRayIntegration::EvaluateCubic(p, 0.5 * h);
  const double de = middle.Slope - vtkHexahedralRayIntegration::EvaluateCubicDerivative(p, 0.5 * h);
  return std::abs(e) + HermiteErrorFactor * h * std::abs(de) <= tolerance;
}

/**
 * `field(t)` (a Sample) over [t0, t1] as pieces whose cubics are within
 * `tolerance` of it, in order, appended to `pieces`: the cubic Hermite of
 * the ends' values and slopes, checked at the piece's middle (HoldsField);
 * halved where it is off, at most 12 times (4,096 pieces), the middle
 * becoming the halves' end. Depth first, so at most 13 intervals wait at
 * once (the GLSL's stack, hrcIsoMakePieces).
 */
template <class Field>
void MakePieces(Field& field, double t0, double t1, double tolerance, std::vector<Piece>& pieces)
{
  struct Interval
  {
    double A, B;
    Sample FA, FB; // at A and B
    int Depth;
  };
  constexpr int MaximumDepth = 12;
  Interval stack[MaximumDepth + 1];
  int top = 0;
  const Sample f0 = field(t0);
  stack[top++] = { t0, t1, f0, field(t1), 0 };
  // The nearer half last pushed: pieces come out in order.
  while (top > 0)
  {
    const Interval in = stack[--top];
    const double h = in.B - in.A;
    const Cubic p = Hermite(in.FA, in.FB, h);
    if (!(h > 1e-9 * (t1 - t0)) || in.Depth >= MaximumDepth)
    {
      pieces.push_back({ in.A, in.B, p });
      continue;
    }
    const double mid = in.A + 0.5 * h;
    const Sample fm = field(mid);
    if (HoldsField(p, h, fm, tolerance))
    {
      pieces.push_back({ in.A, in.B, p });
      continue;
    }
    stack[top++] = { mid, in.B, fm, in.FB, in.Depth + 1 };
    stack[top++] = { in.A, mid, in.FA, fm, in.Depth + 1 };
  }
}
} // namespace vtkHexahedralIsoparametric

#endif
