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
 * - **Inversion.** Newton's method on the map, from the parametric point of
 *   the previous sample along the ray (the cell's centre first), to 1e-13 of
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
 *   find it; the field is then continuous, with a kink at the patch, which
 *   is found (false position on the parametric coordinate) and the pieces
 *   made on either side of it.
 * - **Along the ray.** Over a cell's segment the field is held by the cubic
 *   Hermite of its values and slopes at the segment's ends (the slope from
 *   the gradient, J^-T times the parametric one), checked at its quarters
 *   and middle; where it is off by more than the tolerance the segment is
 *   halved, at most 12 times (4,096 pieces), the samples reused. Each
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
#include <vector>

namespace vtkHexahedralIsoparametric
{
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

  /// The trilinear weights at parametric point u and their derivatives.
  static void Weights(const dvec3& u, double w[8], dvec3 dw[8])
  {
    const double r = u.x, s = u.y, t = u.z, rm = 1.0 - r, sm = 1.0 - s, tm = 1.0 - t;
    w[0] = rm * sm * tm;
    w[1] = r * sm * tm;
    w[2] = r * s * tm;
    w[3] = rm * s * tm;
    w[4] = rm * sm * t;
    w[5] = r * sm * t;
    w[6] = r * s * t;
    w[7] = rm * s * t;
    dw[0] = dvec3(-sm * tm, -rm * tm, -rm * sm);
    dw[1] = dvec3(sm * tm, -r * tm, -r * sm);
    dw[2] = dvec3(s * tm, r * tm, -r * s);
    dw[3] = dvec3(-s * tm, rm * tm, -rm * s);
    dw[4] = dvec3(-sm * t, -rm * t, rm * sm);
    dw[5] = dvec3(sm * t, -r * t, r * sm);
    dw[6] = dvec3(s * t, r * t, r * s);
    dw[7] = dvec3(-s * t, rm * t, rm * s);
  }

  /// The parametric point of x, by Newton's method from `u` (updated);
  /// whether it converged.
  bool Invert(const dvec3& x, dvec3& u) const
  {
    for (int iteration = 0; iteration < 32; ++iteration)
    {
      double w[8];
      dvec3 dw[8];
      Weights(u, w, dw);
      dvec3 position(0.0);
      glm::dmat3 jacobian(0.0); // columns: d position / dr, ds, dt
      for (int i = 0; i < 8; ++i)
      {
        position += w[i] * this->Points[i];
        for (int k = 0; k < 3; ++k)
        {
          jacobian[k] += dw[i][k] * this->Points[i];
        }
      }
      const double det = glm::determinant(jacobian);
      if (!(std::abs(det) > 1e-300))
      {
        u = 0.5 * (u + dvec3(0.5)); // on a collapsed edge or apex: step back towards the centre
        continue;
      }
      dvec3 step = glm::inverse(jacobian) * (x - position);
      const double size = std::max(std::abs(step.x), std::max(std::abs(step.y), std::abs(step.z)));
      // Near a collapsed edge or apex (a wedge's, a pyramid's) the map is
      // nearly singular and a full step can leave for another branch: at
      // most half the cube a step, and never far outside it.
      step *= size > 0.5 ? 0.5 / size : 1.0;
      u = glm::clamp(u + step, dvec3(-0.5), this->Upper);
      if (size < 1e-13)
      {
        return true;
      }
    }
    return false;
  }

  /// The trilinear map's position at parametric point u.
  dvec3 Position(const dvec3& u) const
  {
    double w[8];
    dvec3 dw[8];
    Weights(u, w, dw);
    dvec3 position(0.0);
    for (int i = 0; i < 8; ++i)
    {
      position += w[i] * this->Points[i];
    }
    return position;
  }

  /// The interpolated value at parametric point u.
  double Value(const dvec3& u) const
  {
    double w[8];
    dvec3 dw[8];
    Weights(u, w, dw);
    double value = 0.0;
    for (int i = 0; i < 8; ++i)
    {
      value += w[i] * this->Values[i];
    }
    return value;
  }

  /// The interpolated value at u and its derivative along `direction`.
  void Sample(const dvec3& u, const dvec3& direction, double& value, double& slope) const
  {
    value = this->Value(u);
    slope = glm::dot(this->Gradient(u), direction);
  }

  /// The interpolated field's gradient in space at parametric point u.
  dvec3 Gradient(const dvec3& u) const
  {
    double w[8];
    dvec3 dw[8];
    Weights(u, w, dw);
    glm::dmat3 jacobian(0.0);
    dvec3 parametric(0.0);
    for (int i = 0; i < 8; ++i)
    {
      parametric += this->Values[i] * dw[i];
      for (int k = 0; k < 3; ++k)
      {
        jacobian[k] += dw[i][k] * this->Points[i];
      }
    }
    const double det = glm::determinant(jacobian);
    return std::abs(det) > 0.0 ? glm::transpose(glm::inverse(jacobian)) * parametric : dvec3(0.0);
  }
};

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

/// A root of g between a and b, where g(a) = ga and g(b) = gb have opposite
/// signs: the Illinois variant of the false position, until its estimate
/// moves by less than 1e-10 of |b - a| (at most 60 steps).
template <class G>
double FindRoot(G&& g, double a, double ga, double b, double gb)
{
  const double tolerance = 1e-10 * std::abs(b - a);
  int side = 0;
  double c = a, previous = b;
  for (int iteration = 0; iteration < 60 && std::abs(c - previous) > tolerance; ++iteration)
  {
    previous = c;
    c = (a * gb - b * ga) / (gb - ga);
    const double gc = g(c);
    if (gc == 0.0)
    {
      return c;
    }
    if ((gc > 0.0) == (gb > 0.0))
    {
      b = c;
      gb = gc;
      ga *= side == -1 ? 0.5 : 1.0;
      side = -1;
    }
    else
    {
      a = c;
      ga = gc;
      gb *= side == 1 ? 0.5 : 1.0;
      side = 1;
    }
  }
  return c;
}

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
 * `field(t)` (a Sample) over [t0, t1] as pieces whose cubics are within
 * `tolerance` of it, in order: the cubic Hermite of the ends' values and
 * slopes, checked at a quarter, the middle and three quarters of the piece;
 * halved where it is off, at most 12 times (4,096 pieces), the middle
 * becoming the halves' end and the quarters their middles.
 */
template <class Field>
void MakePieces(Field& field, double t0, double t1, double tolerance, std::vector<Piece>& pieces)
{
  pieces.clear();
  struct Interval
  {
    double A, B;
    Sample FA, FB, FM; // at A, B and the middle
    int Depth;
  };
  std::vector<Interval> stack{ { t0, t1, field(t0), field(t1), field(0.5 * (t0 + t1)), 0 } };
  // Depth first, the nearer half last pushed: pieces come out in order.
  while (!stack.empty())
  {
    const Interval in = stack.back();
    stack.pop_back();
    const double h = in.B - in.A;
    const Cubic p = Hermite(in.FA, in.FB, h);
    if (!(h > 1e-9 * (t1 - t0)) || in.Depth >= 12)
    {
      pieces.push_back({ in.A, in.B, p });
      continue;
    }
    const Sample q1 = field(in.A + 0.25 * h), q3 = field(in.A + 0.75 * h);
    const auto off = [&](const Sample& f, double s) {
      return std::abs(f.Value - vtkHexahedralRayIntegration::EvaluateCubic(p, s));
    };
    const double error = std::max(off(in.FM, 0.5 * h), std::max(off(q1, 0.25 * h), off(q3, 0.75 * h)));
    if (error <= tolerance)
    {
      pieces.push_back({ in.A, in.B, p });
      continue;
    }
    const double mid = in.A + 0.5 * h;
    stack.push_back({ mid, in.B, in.FM, in.FB, q3, in.Depth + 1 });
    stack.push_back({ in.A, mid, in.FA, in.FM, q1, in.Depth + 1 });
  }
}
} // namespace vtkHexahedralIsoparametric

#endif
