// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file   vtkHexahedralRayIntegration.h
 * @brief  The ray integral through one trilinear cell, in double precision.
 *
 * These functions are the C++ reference of the GPU kernels: they use GLM so
 * that they read like the GLSL they are checked against, one function per
 * step of the method:
 *
 *  1. `RayCubic`: the field along the ray inside a cell, f(s) = a0 + a1 s +
 *     a2 s^2 + a3 s^3, from the cell's 8 local-frame coefficients.
 *  2. `CubicExtrema`: the roots of f'(s), which split the segment into
 *     monotone pieces.
 *  3. `FindCrossing`: where a monotone piece crosses a transfer-function node,
 *     by Newton's method kept inside its bracket (bisection when a step
 *     leaves it).
 *  4. `IntegrateSpan`: the emission of a span whose scalar stays between two
 *     nodes, where colour and extinction are linear in the scalar. The optical
 *     depth tau(h) is a quartic in h and is exact; the colour term is
 *     integrated by Gauss-Legendre (or adaptively for the ground truth).
 *
 * The emission of a span of length H is
 *   I = int_0^H C(h) sigma(h) exp(-tau(h)) dh
 * which, integrating by parts with E(h) = 1 - exp(-tau(h)), is
 *   I = C(H) E(H) - int_0^H C'(h) E(h) dh .
 * The quadrature is applied to the second form: it is exact for a constant
 * colour at any optical thickness, and its integrand is bounded by |C'|, so
 * an optically thick span does not need more points.
 *
 * This header is internal to the module (not wrapped, not installed).
 */

#ifndef vtkHexahedralRayIntegration_h
#define vtkHexahedralRayIntegration_h

#include "vtkRenderingHexRayCastModule.h" // For export macro

#include <glm/glm.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

class vtkRenderer;
class vtkVolumeProperty;

namespace vtkHexahedralRayIntegration
{
using glm::dvec3;
using glm::dvec4;

/// f(s) = c.x + c.y s + c.z s^2 + c.w s^3
using Cubic = dvec4;

inline double EvaluateCubic(const Cubic& c, double s)
{
  return ((c.w * s + c.z) * s + c.y) * s + c.x;
}

inline double EvaluateCubicDerivative(const Cubic& c, double s)
{
  return (3.0 * c.w * s + 2.0 * c.z) * s + c.y;
}

/// The same cubic written about s0: f(s0 + h) as a cubic in h.
inline Cubic ShiftCubic(const Cubic& c, double s0)
{
  return Cubic(EvaluateCubic(c, s0), EvaluateCubicDerivative(c, s0), c.z + 3.0 * c.w * s0, c.w);
}

/**
 * The field along a ray inside one cell. `q0` is the ray's entry point and
 * `dq` its direction, both in the cell's local frame; `coef` holds
 * c0..c7 of f = c0 + c1 u + c2 v + c3 w + c4 uv + c5 vw + c6 uw + c7 uvw.
 */
inline Cubic RayCubic(const double coef[8], const dvec3& q0, const dvec3& dq)
{
  const double u = q0.x, v = q0.y, w = q0.z;
  const double du = dq.x, dv = dq.y, dw = dq.z;
  Cubic a;
  a.x = coef[0] + coef[1] * u + coef[2] * v + coef[3] * w + coef[4] * u * v + coef[5] * v * w +
    coef[6] * u * w + coef[7] * u * v * w;
  a.y = coef[1] * du + coef[2] * dv + coef[3] * dw + coef[4] * (u * dv + v * du) +
    coef[5] * (v * dw + w * dv) + coef[6] * (u * dw + w * du) +
    coef[7] * (du * v * w + u * dv * w + u * v * dw);
  a.z = coef[4] * du * dv + coef[5] * dv * dw + coef[6] * du * dw +
    coef[7] * (du * dv * w + du * v * dw + u * dv * dw);
  a.w = coef[7] * du * dv * dw;
  return a;
}

/// The field at a point of the cell's local frame.
inline double EvaluateTrilinear(const double coef[8], const dvec3& q)
{
  return coef[0] + coef[1] * q.x + coef[2] * q.y + coef[3] * q.z + coef[4] * q.x * q.y +
    coef[5] * q.y * q.z + coef[6] * q.x * q.z + coef[7] * q.x * q.y * q.z;
}

/**
 * Trilinear weights of a cell's 8 vertices (VTK_HEXAHEDRON order) at the
 * frame point q, clamped to the frame's box [-1, 1]^3, where a
 * parallelepiped's vertices sit: the interpolation of smooth normals.
 */
inline void SmoothWeights(const dvec3& q, double w[8])
{
  const dvec3 u = glm::clamp(q, dvec3(-1.0), dvec3(1.0));
  for (int v = 0; v < 8; ++v)
  {
    const double su = (v == 1 || v == 2 || v == 5 || v == 6) ? 1.0 : -1.0;
    const double sv = (v == 2 || v == 3 || v == 6 || v == 7) ? 1.0 : -1.0;
    const double sw = v >= 4 ? 1.0 : -1.0;
    w[v] = 0.125 * (1.0 + su * u.x) * (1.0 + sv * u.y) * (1.0 + sw * u.z);
  }
}

/// Gradient of the trilinear field in the local frame (the seed's eq. 3-10).
inline dvec3 TrilinearGradient(const double coef[8], const dvec3& q)
{
  return dvec3(coef[1] + coef[4] * q.y + coef[6] * q.z + coef[7] * q.y * q.z,
    coef[2] + coef[4] * q.x + coef[5] * q.z + coef[7] * q.x * q.z,
    coef[3] + coef[5] * q.y + coef[6] * q.x + coef[7] * q.x * q.y);
}

/**
 * Whether f'(s) = C + B s + A s^2 surely keeps the sign of C over [0,
 * length]: |B| length + |A| length^2 bounds how far it moves from C there,
 * and a margin of 64 square roots of epsilon of that (2^-20) covers the
 * roots' rounding, which reaches about a square root of epsilon where the two
 * roots nearly meet, so that CubicExtrema finds none inside either way. Most
 * cells' fields are monotone along the ray; they skip the square root and
 * the divisions. The twin of hrcMonotoneOver.
 */
inline bool MonotoneOver(double A, double B, double C, double length)
{
  constexpr double margin = 0x1p-20; // 64 sqrt(2^-52)
  const double reach = (std::abs(B) + std::abs(A) * length) * length;
  return std::abs(C) > reach + reach * margin;
}

/**
 * Roots of f'(s) strictly inside (0, length), sorted; returns how many (0..2).
 * Uses the cancellation-free form of the quadratic formula, so a tiny leading
 * coefficient gives one huge root (discarded) and one accurate one.
 */
inline int CubicExtrema(const Cubic& c, double length, double roots[2])
{
  const double A = 3.0 * c.w, B = 2.0 * c.z, C = c.y;
  int n = 0;
  if (MonotoneOver(A, B, C, length))
  {
    return 0;
  }
  auto keep = [&](double r) {
    if (r > 0.0 && r < length && std::isfinite(r))
    {
      roots[n++] = r;
    }
  };
  if (A == 0.0)
  {
    if (B != 0.0)
    {
      keep(-C / B);
    }
    return n;
  }
  const double disc = B * B - 4.0 * A * C;
  if (disc < 0.0)
  {
    return 0;
  }
  const double q = -0.5 * (B + std::copysign(std::sqrt(disc), B));
  if (q == 0.0)
  {
    keep(0.0); // B == C == 0: a double root at 0, never inside
    return n;
  }
  keep(q / A);
  keep(C / q);
  if (n == 2 && roots[0] > roots[1])
  {
    std::swap(roots[0], roots[1]);
  }
  return n;
}

/**
 * The s in [s0, s1] where the monotone cubic takes `value`, given f(s0) = f0
 * and f(s1) = f1 on either side of it. Newton's method from the secant guess;
 * a step that leaves the bracket, or does not shrink the residual, is replaced
 * by bisection, so it converges whatever the cubic. `maxIterations` bounds the
 * work; it returns the best point of the final bracket.
 */
inline double FindCrossing(
  const Cubic& c, double value, double s0, double s1, double f0, double f1, int maxIterations = 64)
{
  // Orient the bracket so that g = f - value goes from negative to positive.
  double lo = s0, hi = s1;
  double glo = f0 - value, ghi = f1 - value;
  if (glo > 0.0)
  {
    std::swap(lo, hi);
    std::swap(glo, ghi);
  }
  if (glo == 0.0)
  {
    return lo;
  }
  if (ghi == 0.0)
  {
    return hi;
  }
  double s = lo + (hi - lo) * (glo / (glo - ghi));
  for (int i = 0; i < maxIterations; ++i)
  {
    const double g = EvaluateCubic(c, s) - value;
    if (g == 0.0)
    {
      return s;
    }
    if (g < 0.0)
    {
      lo = s;
      glo = g;
    }
    else
    {
      hi = s;
      ghi = g;
    }
    const double d = EvaluateCubicDerivative(c, s);
    double next = (d != 0.0) ? s - g / d : lo; // lo forces the bisection below
    const double a = std::min(lo, hi), b = std::max(lo, hi);
    if (!(next > a && next < b))
    {
      next = 0.5 * (lo + hi);
    }
    if (next == s || std::abs(hi - lo) <= 4.0 * std::numeric_limits<double>::epsilon() *
          std::max(std::abs(lo), std::abs(hi)))
    {
      return next;
    }
    s = next;
  }
  return s;
}

/// Gauss-Legendre nodes on [-1, 1] and their weights, for any n >= 1.
struct GaussLegendreRule
{
  std::vector<double> Nodes;
  std::vector<double> Weights;
};

VTKRENDERINGHEXRAYCAST_EXPORT GaussLegendreRule MakeGaussLegendreRule(int n);

/**
 * The same rule as GLSL for the kernels: HRC_GAUSS_POINTS and the constant
 * arrays hrcGaussNodes and hrcGaussWeights, in hrc_real, printed to the
 * precision of the shader (double literals with the lf suffix).
 */
VTKRENDERINGHEXRAYCAST_EXPORT std::string GaussLegendreGLSL(int n, bool fp64);

/// Lights the GPU path's shader takes (its uniform arrays' size).
constexpr int MaximumShaderLights = 8;

/**
 * The constants the C++ kernels share with the GLSL ones, as GLSL
 * (HRC_ISO_ROUNDING, HRC_ISO_NEAR, HRC_MAX_LIGHTS), written from the
 * constexpr values above so that both read one source.
 */
VTKRENDERINGHEXRAYCAST_EXPORT std::string SharedConstantsGLSL();

/**
 * Transfer function as a table of its nodes, sorted by scalar. Between two
 * nodes colour and extinction are linear in the scalar; below the first and
 * above the last they are constant (VTK's clamping).
 */
struct TransferFunctionTable
{
  std::vector<double> Scalar;
  std::vector<dvec3> Color;
  std::vector<double> Extinction;
  double UnitDistance = 1.0; ///< the scalar opacity unit distance: opacity = extinction x this

  int Size() const { return static_cast<int>(this->Scalar.size()); }
};

/**
 * The table of a volume property's first component: the union of the colour
 * and scalar-opacity nodes, colour from the colour (or gray) function and
 * extinction = opacity / scalar opacity unit distance at each.
 */
VTKRENDERINGHEXRAYCAST_EXPORT TransferFunctionTable MakeTransferFunctionTable(vtkVolumeProperty* property);

/// Colour and extinction on one span, as affine functions of the scalar.
struct SpanOptics
{
  double ScalarBase = 0.0;
  dvec3 ColorBase = dvec3(0.0);
  dvec3 ColorSlope = dvec3(0.0);
  double ExtinctionBase = 0.0;
  double ExtinctionSlope = 0.0;
  dvec3 ColorLow = dvec3(0.0);  ///< the colour's range on this piece of the table
  dvec3 ColorHigh = dvec3(0.0);
};

/// The linear piece of the table that holds `scalar`: PieceOptics(tf, PieceIndex(tf, scalar)).
VTKRENDERINGHEXRAYCAST_EXPORT SpanOptics OpticsAt(const TransferFunctionTable& tf, double scalar);

/**
 * The extreme of the field over a segment, for maximum (`maximum`) or
 * minimum intensity projection: the cubic's largest or smallest value over
 * [0, length], which lies at an end or at one of its extrema inside
 * (CubicExtrema), and where (s). The first of equal values is kept.
 */
struct SegmentExtreme
{
  double Value = 0.0;
  double S = 0.0;
};

inline SegmentExtreme CubicExtreme(const Cubic& f, double length, bool maximum)
{
  SegmentExtreme e;
  e.Value = EvaluateCubic(f, 0.0);
  double roots[2];
  const int n = CubicExtrema(f, length, roots);
  const auto consider = [&](double s) {
    const double v = EvaluateCubic(f, s);
    if (maximum ? v > e.Value : v < e.Value)
    {
      e.Value = v;
      e.S = s;
    }
  };
  for (int i = 0; i < n; ++i)
  {
    consider(roots[i]);
  }
  consider(length);
  return e;
}

/**
 * The premultiplied colour and opacity of a projected value, as VTK's GPU
 * ray caster maps maximum and minimum intensity: the colour transfer
 * function's colour at the value, times the scalar opacity function's value
 * there (not corrected for any distance); `o` is the table's piece that holds
 * the value (OpticsAt).
 */
inline void ProjectedColor(const SpanOptics& o, double unitDistance, double value, dvec3& color,
  double& alpha)
{
  alpha = (o.ExtinctionBase + o.ExtinctionSlope * (value - o.ScalarBase)) * unitDistance;
  color = (o.ColorBase + o.ColorSlope * (value - o.ScalarBase)) * alpha;
}

/**
 * Which linear piece of the table holds `scalar`: k + 1 for the piece from
 * node k to node k + 1 (ends included as std::upper_bound places them), 0
 * below the first node and Size() above the last.
 */
VTKRENDERINGHEXRAYCAST_EXPORT int PieceIndex(const TransferFunctionTable& tf, double scalar);

/// The optics of piece `piece` (PieceIndex) of the table; a renderer may keep all Size() + 1.
VTKRENDERINGHEXRAYCAST_EXPORT SpanOptics PieceOptics(const TransferFunctionTable& tf, int piece);

/**
 * Whether the table's extinction is zero for every scalar in [low, high]:
 * it is linear between nodes and constant beyond them, so its largest value
 * there is at an end or at a node inside. A cell whose field stays in such a
 * range adds nothing to a ray's emission or absorption.
 */
inline bool IsInvisible(const TransferFunctionTable& tf, double low, double high)
{
  const int n = tf.Size();
  if (n == 0)
  {
    return true;
  }
  auto extinction = [&](double s) {
    const SpanOptics o = OpticsAt(tf, s);
    return o.ExtinctionBase + o.ExtinctionSlope * (s - o.ScalarBase);
  };
  if (extinction(low) > 0.0 || extinction(high) > 0.0)
  {
    return false;
  }
  for (int i = 0; i < n; ++i)
  {
    if (tf.Scalar[i] >= low && tf.Scalar[i] <= high && tf.Extinction[i] > 0.0)
    {
      return false;
    }
  }
  return true;
}

/**
 * Split [0, length] of the cubic at its extrema and at every crossing of a
 * transfer-function node; `breaks` receives the sorted split points, from 0
 * to `length` inclusive.
 */
VTKRENDERINGHEXRAYCAST_EXPORT void SplitSegment(
  const Cubic& f, double length, const TransferFunctionTable& tf, std::vector<double>& breaks);

/**
 * The iso-surfaces of a volume property's first component: its iso-surface
 * values (vtkVolumeProperty::GetIsoSurfaceValues), sorted, each with the
 * colour of the colour (or gray) transfer function and the opacity of the
 * scalar opacity function at that value.
 */
struct IsoSurfaceTable
{
  std::vector<double> Value;
  std::vector<dvec3> Color;
  std::vector<double> Opacity;
  int Size() const { return static_cast<int>(this->Value.size()); }
};

VTKRENDERINGHEXRAYCAST_EXPORT IsoSurfaceTable MakeIsoSurfaceTable(vtkVolumeProperty* property);

/**
 * The field at the last point a ray passed (the end of the previous cell or
 * piece), with its rounding band; Band < 0 until the ray has entered a cell.
 * A surface is crossed where the field goes from one side of its value to
 * the other, or reaches it (comes within the band): a root at a face or a
 * vertex, shared by two cells, or a tangent (double) root at an extremum of
 * the field, is then counted once, and rounding between two cells' fields
 * at their face neither hides nor doubles a crossing (see IsoSurfaceNear).
 */
struct IsoSurfaceTrack
{
  double Value = 0.0;
  double Band = -1.0;
  int Surface = -1;  ///< the surface counted last
  bool Near = false; ///< the field has stayed within IsoSurfaceNear bands of it since
};

/// Rounding, in units of the cubic's terms, within which f counts as equal to a value.
constexpr double IsoSurfaceRounding = 16.0;

/**
 * Bands within which the field must stay of the surface counted last for a
 * new crossing of it not to count: two cells' fields disagree at their face
 * by rounding, and a crossing counted just before a face must not count
 * again just after it. Two crossings of one surface closer in value than this
 * (a ray nearly tangent to it) count as one.
 */
constexpr double IsoSurfaceNear = 4.0;

/// The band |f - value| <= band of one segment's cubic, in precision `epsilon`.
inline double IsoSurfaceBand(const Cubic& f, double length, double epsilon)
{
  const double l = std::abs(length);
  return IsoSurfaceRounding * epsilon *
    (std::abs(f.x) + l * (std::abs(f.y) + l * (std::abs(f.z) + l * std::abs(f.w))));
}

/// A split point of a segment; Surface is the iso-surface crossed there, or -1.
struct SegmentBreak
{
  double S = 0.0;
  int Surface = -1;
};

/**
 * Split [0, length] of the cubic as SplitSegment does (at the crossings of
 * the nodes of `tf`, if given), and also at every crossing of an iso value
 * (sorted `isoValues`), in order along the ray. `track` carries the field
 * from the previous cell and is updated to this segment's end. `breaks`
 * receives the split points after 0, the last one at `length`.
 */
VTKRENDERINGHEXRAYCAST_EXPORT void SplitSegment(const Cubic& f, double length,
  const TransferFunctionTable* tf, const std::vector<double>& isoValues, IsoSurfaceTrack& track,
  std::vector<SegmentBreak>& breaks);

/**
 * Whether a cell whose field stays in [low, high] adds nothing to a ray: the
 * emission is not shown (`volume` false) or invisible there (IsInvisible),
 * and no iso value shown lies in the range, with a margin of 1e-9 of it (far
 * more than the crossings' rounding band).
 */
inline bool IsInvisibleCell(double low, double high, const TransferFunctionTable& tf, bool volume,
  const std::vector<double>& isoValues)
{
  if (volume && !IsInvisible(tf, low, high))
  {
    return false;
  }
  const double near = 1e-9 * (std::abs(low) + std::abs(high));
  for (double v : isoValues)
  {
    if (v >= low - near && v <= high + near)
    {
      return false;
    }
  }
  return true;
}

/**
 * A segment of a cell whose field range holds no iso value, crossed without
 * splitting: false, with `track` unchanged, if the field jumps over or
 * reaches a surface at the segment's start (a face, where two cells' fields
 * may differ); otherwise true, with `track` moved to the segment's end as
 * SplitSegment would move it.
 */
VTKRENDERINGHEXRAYCAST_EXPORT bool PassSegment(
  const Cubic& f, double length, const std::vector<double>& isoValues, IsoSurfaceTrack& track);

/// One of the renderer's lights, in world coordinates, as the shading sees it.
struct SurfaceLight
{
  dvec3 Position = dvec3(0.0); ///< positional lights: where it is
  dvec3 Direction = dvec3(0.0, 0.0, 1.0); ///< towards the light (directional), or its axis (positional)
  bool Positional = false;
  dvec3 Diffuse = dvec3(1.0);  ///< colour times intensity
  dvec3 Specular = dvec3(1.0);
  dvec3 Attenuation = dvec3(1.0, 0.0, 0.0); ///< constant, linear, quadratic
  double ConeCosine = -1.0; ///< cosine of the cone angle; -1: no cone
  double Exponent = 0.0;
};

/// Blinn-Phong material and lights of iso-surfaces (vtkVolumeProperty's).
struct SurfaceLighting
{
  bool Shade = false; ///< off: the surface takes its colour unlit
  double Ambient = 0.1;
  double Diffuse = 0.7;
  double Specular = 0.2;
  double SpecularPower = 10.0;
  std::vector<SurfaceLight> Lights;
};

/**
 * The renderer's switched-on lights in world coordinates (headlights and
 * camera lights where they are this frame). With no renderer, or none on,
 * a white headlight shining along `viewDirection`.
 */
VTKRENDERINGHEXRAYCAST_EXPORT std::vector<SurfaceLight> CollectLights(
  vtkRenderer* renderer, const double viewDirection[3]);

/// The property's shading, ambient, diffuse, specular and power, with `lights`.
VTKRENDERINGHEXRAYCAST_EXPORT SurfaceLighting MakeSurfaceLighting(
  vtkVolumeProperty* property, std::vector<SurfaceLight> lights);

/**
 * The colour of a surface point at `position` with unit `normal` (towards
 * the eye) seen along unit `toEye`, Blinn-Phong: ambient + diffuse times the
 * colour, plus a white specular highlight, summed over the lights.
 */
inline dvec3 ShadeSurface(const dvec3& color, const dvec3& normal, const dvec3& toEye,
  const dvec3& position, const SurfaceLighting& lighting)
{
  if (!lighting.Shade)
  {
    return color;
  }
  dvec3 diffuse(0.0), specular(0.0);
  for (const SurfaceLight& light : lighting.Lights)
  {
    dvec3 toLight = light.Direction;
    double strength = 1.0;
    if (light.Positional)
    {
      const dvec3 offset = light.Position - position;
      const double distance = glm::length(offset);
      toLight = distance > 0.0 ? offset / distance : normal;
      strength /= std::max(light.Attenuation.x +
          distance * (light.Attenuation.y + distance * light.Attenuation.z),
        1e-300);
      if (light.ConeCosine > -1.0)
      {
        const double axis = -glm::dot(toLight, light.Direction);
        strength *= axis < light.ConeCosine ? 0.0 : std::pow(std::max(axis, 0.0), light.Exponent);
      }
    }
    const double lambert = std::max(glm::dot(normal, toLight), 0.0);
    const dvec3 sum = toLight + toEye;
    const double sumLength = glm::length(sum);
    const dvec3 half = sumLength > 0.0 ? sum / sumLength : normal;
    const double highlight =
      lambert > 0.0 ? std::pow(std::max(glm::dot(normal, half), 0.0), lighting.SpecularPower) : 0.0;
    diffuse += strength * lambert * light.Diffuse;
    specular += strength * highlight * light.Specular;
  }
  return lighting.Ambient * color + lighting.Diffuse * diffuse * color +
    lighting.Specular * specular;
}

/**
 * Where to read the scalar that picks a span's piece of the transfer
 * function: the middle of the span, or, if the span holds an extremum of f,
 * the middle of its longer side. At an extremum f can touch a node without
 * crossing it (a double root): there the scalar is within rounding of the
 * node and could pick the piece on its other side.
 */
inline double SpanSample(const Cubic& f, double length, double a, double b)
{
  double extrema[2];
  const int n = CubicExtrema(f, length, extrema);
  double lo = a, hi = b;
  for (int i = 0; i < n; ++i)
  {
    if (extrema[i] > lo && extrema[i] < hi)
    {
      if (extrema[i] - lo > hi - extrema[i])
      {
        hi = extrema[i];
      }
      else
      {
        lo = extrema[i];
      }
    }
  }
  return 0.5 * (lo + hi);
}

/// Optical depth from the start of a span to h, with f written about the span start.
inline double OpticalDepth(const Cubic& fLocal, const SpanOptics& o, double h)
{
  const double sigma0 = o.ExtinctionBase + o.ExtinctionSlope * (fLocal.x - o.ScalarBase);
  const double tau = sigma0 * h +
    o.ExtinctionSlope * h * h * (fLocal.y / 2.0 + h * (fLocal.z / 3.0 + h * fLocal.w / 4.0));
  return std::max(tau, 0.0);
}

/**
 * 1 - exp(-tau) without cancellation for small tau, in hrcOpacity's form (a
 * series for small tau, else from exp), with a double's reach: below 1/16
 * its series to tau^10 (the rest is below 3e-20 of the result), else from
 * exp (exp's rounding, about 1e-16, over a result of at least 0.06: within
 * 4e-15 of it). hrcOpacity switches at 1e-3 with 4 terms, enough for float.
 * Cheaper than std::expm1, which cost a twentieth of a cell step.
 */
inline double Opacity(double tau)
{
  if (tau < 0.0625)
  {
    // tau (1/1! - tau (1/2! - tau (1/3! - ... - tau / 10!))), by Horner
    constexpr double c[10] = { 1.0, 1.0 / 2, 1.0 / 6, 1.0 / 24, 1.0 / 120, 1.0 / 720, 1.0 / 5040,
      1.0 / 40320, 1.0 / 362880, 1.0 / 3628800 };
    double series = c[9];
    for (int k = 8; k >= 0; --k)
    {
      series = c[k] - tau * series;
    }
    return tau * series;
  }
  return 1.0 - std::exp(-tau);
}

/**
 * The part of the emission integrand that the quadrature sees, C'(h) E(h),
 * over the piece's colour slope (C' = ColorSlope f', a constant vector
 * times f'): f'(h) E(h). The quadrature sums it and scales the sum once.
 */
inline double EmissionRemainder(const Cubic& fLocal, const SpanOptics& o, double h)
{
  const double df = EvaluateCubicDerivative(fLocal, h);
  return df * Opacity(OpticalDepth(fLocal, o, h));
}

/// Premultiplied colour and opacity of one span, seen from its front.
struct SpanResult
{
  dvec3 Color = dvec3(0.0);
  double OpticalDepth = 0.0;
  double Opacity = 0.0; ///< Opacity(OpticalDepth), which the span's colour needed too
};

/**
 * Emission and optical depth of the span [0, length] of `fLocal` (already
 * written about the span start) with the Gauss-Legendre rule.
 */
VTKRENDERINGHEXRAYCAST_EXPORT SpanResult IntegrateSpanGauss(
  const Cubic& fLocal, const SpanOptics& o, double length, const GaussLegendreRule& rule);

/**
 * The same, integrated adaptively until the absolute error of the colour is
 * below `tolerance` (recursive bisection with a 16-point rule, compared to its
 * two halves). `maxDepth` bounds the work.
 */
VTKRENDERINGHEXRAYCAST_EXPORT SpanResult IntegrateSpanAdaptive(
  const Cubic& fLocal, const SpanOptics& o, double length, double tolerance, int maxDepth = 48);

/**
 * Bound on the error of IntegrateSpanGauss's colour (per channel). With g
 * analytic inside the Bernstein ellipse E_rho around the span and |g| <= M
 * there, g's Chebyshev coefficients obey |a_k| <= 2 M rho^-k; the n-point rule
 * is exact up to T_(2n-1) and gives 0 for odd k, and |I(T_k) - I_n(T_k)| <=
 * 2 + 2/(k^2 - 1) <= 8/3 for even k >= 2n, so
 *   |I - I_n| <= (H / 2) (16 / 3) M rho^(2 - 2n) / (rho^2 - 1).
 * The integrand C'(h) E(h) is entire; M is the largest |g| sampled at 256
 * points of the ellipse's boundary (maximum modulus) and rho the best of a
 * fixed set.
 */
VTKRENDERINGHEXRAYCAST_EXPORT dvec3 GaussErrorBound(const Cubic& fLocal, const SpanOptics& o, double length, int n);

/**
 * Front-to-back accumulation of premultiplied colour and opacity along one
 * ray. It accumulates the opacity, not the transmittance, so that a ray
 * through optical depths far below the precision of 1 keeps them.
 */
struct RayAccumulator
{
  dvec3 Color = dvec3(0.0);
  double Opacity = 0.0;

  /// An iso-surface of premultiplied `color` and opacity `alpha` at the current point.
  void AddSurface(const dvec3& color, double alpha)
  {
    const double transmittance = 1.0 - this->Opacity;
    this->Color += transmittance * color;
    this->Opacity += transmittance * alpha;
  }
  void Add(const SpanResult& span)
  {
    const double transmittance = 1.0 - this->Opacity;
    this->Color += transmittance * span.Color;
    this->Opacity += transmittance * span.Opacity;
  }
  double Alpha() const { return this->Opacity; }
  double Transmittance() const { return 1.0 - this->Opacity; }
};

} // namespace vtkHexahedralRayIntegration

#endif
// VTK-HeaderTest-Exclude: vtkHexahedralRayIntegration.h
