// SPDX-License-Identifier: BSD-3-Clause
//
// The ray integral through one trilinear cell: the GLSL twin of
// vtkHexahedralRayIntegration.h, function for function. It is shared by the
// mapper's fragment shader and the kernel tests, which define before it:
//
//   hrc_real, hrc_vec3, hrc_vec4       float, vec3, vec4 or double, dvec3, dvec4
//   HRC_EPSILON, hrcExp(x)             machine epsilon and exp in that precision
//   HRC_GAUSS_POINTS                   the rule's size, and the arrays
//   hrcGaussNodes[], hrcGaussWeights[] of its nodes on [-1, 1] and weights
//   hrcNodeCount(), hrcNodeScalar(i), hrcNodeColor(i), hrcNodeExtinction(i)
//                                      the transfer-function table, sorted
//   HRC_LOOP_TICK                      a statement each loop iteration runs
//                                      (the ray-cast shader's loop budget)
//
// and, for iso-surfaces (HRC_ISOSURFACES defined),
//
//   hrcIsoCount(), hrcIsoValue(i)      the iso values, sorted
//   hrcSurfaceHit(i, s, acc)           composites surface i where the
//                                      segment crosses it, at s (declared
//                                      here, defined after this file)
//
// With HRC_SURFACES_ONLY the emission is left out (surfaces alone).

// f(s) = c.x + c.y s + c.z s^2 + c.w s^3
hrc_real hrcEvaluateCubic(hrc_vec4 c, hrc_real s)
{
  return ((c.w * s + c.z) * s + c.y) * s + c.x;
}

hrc_real hrcEvaluateCubicDerivative(hrc_vec4 c, hrc_real s)
{
  return (3.0 * c.w * s + 2.0 * c.z) * s + c.y;
}

// The same cubic written about s0.
hrc_vec4 hrcShiftCubic(hrc_vec4 c, hrc_real s0)
{
  return hrc_vec4(hrcEvaluateCubic(c, s0), hrcEvaluateCubicDerivative(c, s0),
    c.z + 3.0 * c.w * s0, c.w);
}

// The field along a ray inside one cell, from its local-frame coefficients
// (k0 = c0..c3, k1 = c4..c7), entry point q0 and direction dq in that frame.
hrc_vec4 hrcRayCubic(hrc_vec4 k0, hrc_vec4 k1, hrc_vec3 q0, hrc_vec3 dq)
{
  hrc_real u = q0.x, v = q0.y, w = q0.z;
  hrc_real du = dq.x, dv = dq.y, dw = dq.z;
  hrc_vec4 a;
  a.x = k0.x + k0.y * u + k0.z * v + k0.w * w + k1.x * u * v + k1.y * v * w + k1.z * u * w +
    k1.w * u * v * w;
  a.y = k0.y * du + k0.z * dv + k0.w * dw + k1.x * (u * dv + v * du) + k1.y * (v * dw + w * dv) +
    k1.z * (u * dw + w * du) + k1.w * (du * v * w + u * dv * w + u * v * dw);
  a.z = k1.x * du * dv + k1.y * dv * dw + k1.z * du * dw +
    k1.w * (du * dv * w + du * v * dw + u * dv * dw);
  a.w = k1.w * du * dv * dw;
  return a;
}

// Gradient of the trilinear field (k0 = c0..c3, k1 = c4..c7) at q, in the
// cell's local frame (the seed's eq. 3-10).
hrc_vec3 hrcTrilinearGradient(hrc_vec4 k0, hrc_vec4 k1, hrc_vec3 q)
{
  return hrc_vec3(k0.y + k1.x * q.y + k1.z * q.z + k1.w * q.y * q.z,
    k0.z + k1.x * q.x + k1.y * q.z + k1.w * q.x * q.z,
    k0.w + k1.y * q.y + k1.z * q.x + k1.w * q.x * q.y);
}

// Whether f'(s) = C + B s + A s^2 surely keeps the sign of C over [0,
// length], with a margin of 64 square roots of epsilon for the roots'
// rounding (MonotoneOver): then hrcCubicExtrema finds no root inside.
bool hrcMonotoneOver(hrc_real A, hrc_real B, hrc_real C, hrc_real length)
{
  hrc_real margin = 64.0 * sqrt(HRC_EPSILON);
  hrc_real reach = (abs(B) + abs(A) * length) * length;
  return abs(C) > reach + reach * margin;
}

// Roots of f'(s) strictly inside (0, length), sorted; returns how many.
int hrcCubicExtrema(hrc_vec4 c, hrc_real length, out hrc_real roots[2])
{
  hrc_real A = 3.0 * c.w, B = 2.0 * c.z, C = c.y;
  int n = 0;
  roots[0] = length;
  roots[1] = length;
  hrc_real candidates[2];
  int nCandidates = 0;
  if (hrcMonotoneOver(A, B, C, length))
  {
    return 0;
  }
  if (A == 0.0)
  {
    if (B != 0.0)
    {
      candidates[nCandidates++] = -C / B;
    }
  }
  else
  {
    hrc_real disc = B * B - 4.0 * A * C;
    if (disc >= 0.0)
    {
      hrc_real q = -0.5 * (B + (B < 0.0 ? -sqrt(disc) : sqrt(disc)));
      if (q != 0.0)
      {
        candidates[nCandidates++] = q / A;
        candidates[nCandidates++] = C / q;
      }
    }
  }
  for (int i = 0; i < nCandidates; ++i)
  {
    HRC_LOOP_TICK
    hrc_real r = candidates[i];
    if (r > 0.0 && r < length)
    {
      roots[n++] = r;
    }
  }
  if (n == 2 && roots[0] > roots[1])
  {
    hrc_real t = roots[0];
    roots[0] = roots[1];
    roots[1] = t;
  }
  return n;
}

// Where the monotone cubic takes `value` in [s0, s1] (f0, f1 at the ends):
// Newton's method kept in its bracket, bisection when a step leaves it.
hrc_real hrcFindCrossing(hrc_vec4 c, hrc_real value, hrc_real s0, hrc_real s1, hrc_real f0,
  hrc_real f1)
{
  hrc_real lo = s0, hi = s1;
  hrc_real glo = f0 - value, ghi = f1 - value;
  if (glo > 0.0)
  {
    lo = s1;
    hi = s0;
    glo = f1 - value;
    ghi = f0 - value;
  }
  if (glo == 0.0)
  {
    return lo;
  }
  if (ghi == 0.0)
  {
    return hi;
  }
  hrc_real s = lo + (hi - lo) * (glo / (glo - ghi));
  for (int i = 0; i < 64; ++i)
  {
    HRC_LOOP_TICK // early exits: not unrolled
    hrc_real g = hrcEvaluateCubic(c, s) - value;
    if (g == 0.0)
    {
      return s;
    }
    if (g < 0.0)
    {
      lo = s;
    }
    else
    {
      hi = s;
    }
    hrc_real d = hrcEvaluateCubicDerivative(c, s);
    hrc_real next = (d != 0.0) ? s - g / d : lo;
    if (!(next > min(lo, hi) && next < max(lo, hi)))
    {
      next = 0.5 * (lo + hi);
    }
    if (next == s || abs(hi - lo) <= 4.0 * HRC_EPSILON * max(abs(lo), abs(hi)))
    {
      return next;
    }
    s = next;
  }
  return s;
}

// Colour and extinction on one span, affine in the scalar.
struct hrcSpanOptics
{
  hrc_real ScalarBase;
  hrc_vec3 ColorBase;
  hrc_vec3 ColorSlope;
  hrc_real ExtinctionBase;
  hrc_real ExtinctionSlope;
  hrc_vec3 ColorLow; // the colour's range on this piece of the table
  hrc_vec3 ColorHigh;
};

// HRC_BISECTION(NAME, COUNT, AT, BEFORE) defines int NAME(hrc_real value):
// the index of the first entry i of a sorted table (COUNT() entries AT(i))
// that is not AT(i) BEFORE value, by bisection. BEFORE <= gives the first
// entry above `value` (std::upper_bound), < the first at or above it
// (std::lower_bound). A macro, as GLSL passes no functions and passes arrays
// only by copy.
#define HRC_BISECTION(NAME, COUNT, AT, BEFORE)                                                     \
  int NAME(hrc_real value)                                                                         \
  {                                                                                                \
    int lo = 0, hi = COUNT();                                                                      \
    while (lo < hi)                                                                                \
    {                                                                                              \
      HRC_LOOP_TICK                                                                                \
      int mid = (lo + hi) / 2;                                                                     \
      if (AT(mid) BEFORE value)                                                                    \
      {                                                                                            \
        lo = mid + 1;                                                                              \
      }                                                                                            \
      else                                                                                         \
      {                                                                                            \
        hi = mid;                                                                                  \
      }                                                                                            \
    }                                                                                              \
    return lo;                                                                                     \
  }

// Index of the first node above `value` (upper bound).
HRC_BISECTION(hrcUpperBound, hrcNodeCount, hrcNodeScalar, <=)

// Index of the first node at or above `value` (lower bound).
HRC_BISECTION(hrcLowerBound, hrcNodeCount, hrcNodeScalar, <)

// The optics of piece `piece` of the table: between nodes piece - 1 and
// piece (PieceOptics).
hrcSpanOptics hrcPieceOptics(int piece)
{
  hrcSpanOptics o;
  int n = hrcNodeCount();
  int k = piece - 1;
  int base = clamp(k, 0, n - 1);
  o.ScalarBase = hrcNodeScalar(base);
  o.ColorBase = hrcNodeColor(base);
  o.ExtinctionBase = hrcNodeExtinction(base);
  o.ColorSlope = hrc_vec3(0.0);
  o.ExtinctionSlope = 0.0;
  o.ColorLow = o.ColorBase;
  o.ColorHigh = o.ColorBase;
  if (k >= 0 && k < n - 1)
  {
    hrc_real width = hrcNodeScalar(k + 1) - o.ScalarBase;
    hrc_vec3 next = hrcNodeColor(k + 1);
    o.ColorSlope = (next - o.ColorBase) / width;
    o.ExtinctionSlope = (hrcNodeExtinction(k + 1) - o.ExtinctionBase) / width;
    o.ColorLow = min(o.ColorBase, next);
    o.ColorHigh = max(o.ColorBase, next);
  }
  return o;
}

hrcSpanOptics hrcOpticsAt(hrc_real scalar)
{
  return hrcPieceOptics(hrcUpperBound(scalar));
}

// Optical depth from the start of a span to h, f written about the span start.
// Trilinear weights of a cell's 8 vertices at the frame point q, clamped to
// [-1, 1]^3 (vtkHexahedralRayIntegration::SmoothWeights): smooth normals.
void hrcSmoothWeights(hrc_vec3 q, out hrc_real w[8])
{
  hrc_vec3 u = clamp(q, hrc_vec3(-1.0), hrc_vec3(1.0));
  for (int v = 0; v < 8; ++v)
  {
    hrc_real su = (v == 1 || v == 2 || v == 5 || v == 6) ? 1.0 : -1.0;
    hrc_real sv = (v == 2 || v == 3 || v == 6 || v == 7) ? 1.0 : -1.0;
    hrc_real sw = v >= 4 ? 1.0 : -1.0;
    w[v] = 0.125 * (1.0 + su * u.x) * (1.0 + sv * u.y) * (1.0 + sw * u.z);
  }
}

// The extreme of the field over a segment (maximum intensity projection
// with `maximum`, else minimum): the cubic's largest or smallest value over
// [0, length], at an end or an extremum inside, as (value, s); the first of
// equal values is kept (vtkHexahedralRayIntegration::CubicExtreme).
hrc_vec2 hrcCubicExtreme(hrc_vec4 f, hrc_real length, bool maximum)
{
  hrc_vec2 e = hrc_vec2(hrcEvaluateCubic(f, 0.0), 0.0);
  hrc_real roots[2];
  int n = hrcCubicExtrema(f, length, roots);
  for (int i = 0; i <= n; ++i)
  {
    HRC_LOOP_TICK
    hrc_real s = i < n ? roots[i] : length;
    hrc_real v = hrcEvaluateCubic(f, s);
    if (maximum ? v > e.x : v < e.x)
    {
      e = hrc_vec2(v, s);
    }
  }
  return e;
}

// A projected value's premultiplied colour and opacity, as VTK's GPU ray
// caster maps maximum and minimum intensity: the colour at the value times
// the scalar opacity there (ProjectedColor; opacity = extinction x unit distance).
hrc_vec4 hrcProjectedColor(hrc_real value, hrc_real unitDistance)
{
  hrcSpanOptics o = hrcOpticsAt(value);
  hrc_real alpha = (o.ExtinctionBase + o.ExtinctionSlope * (value - o.ScalarBase)) * unitDistance;
  return hrc_vec4((o.ColorBase + o.ColorSlope * (value - o.ScalarBase)) * alpha, alpha);
}

hrc_real hrcOpticalDepth(hrc_vec4 fLocal, hrcSpanOptics o, hrc_real h)
{
  hrc_real sigma0 = o.ExtinctionBase + o.ExtinctionSlope * (fLocal.x - o.ScalarBase);
  hrc_real tau = sigma0 * h +
    o.ExtinctionSlope * h * h * (fLocal.y / 2.0 + h * (fLocal.z / 3.0 + h * fLocal.w / 4.0));
  return max(tau, hrc_real(0.0));
}

// 1 - exp(-tau) without cancellation for small tau.
hrc_real hrcOpacity(hrc_real tau)
{
  if (tau < 1.0e-3)
  {
    return tau * (1.0 - tau * (0.5 - tau * (1.0 / 6.0 - tau / 24.0)));
  }
  return 1.0 - hrcExp(-tau);
}

// C'(h) E(h), what the quadrature integrates, over the colour slope:
// f'(h) E(h). The quadrature sums it and scales the sum once.
hrc_real hrcEmissionRemainder(hrc_vec4 fLocal, hrcSpanOptics o, hrc_real h)
{
  hrc_real df = hrcEvaluateCubicDerivative(fLocal, h);
  return df * hrcOpacity(hrcOpticalDepth(fLocal, o, h));
}

struct hrcSpanResult
{
  hrc_vec3 Color;
  hrc_real OpticalDepth;
};

// Emission and optical depth of the span [0, length] with the Gauss rule:
// C(H) E(H) - int_0^H C'(h) E(h) dh.
hrcSpanResult hrcIntegrateSpanGauss(hrc_vec4 fLocal, hrcSpanOptics o, hrc_real length)
{
  hrc_vec3 remainder = hrc_vec3(0.0);
  if (o.ColorSlope != hrc_vec3(0.0))
  {
    hrc_real halfLength = 0.5 * length;
    hrc_real sum = 0.0;
    for (int j = 0; j < HRC_GAUSS_POINTS; ++j)
    {
      sum += hrcGaussWeights[j] *
        hrcEmissionRemainder(fLocal, o, halfLength + halfLength * hrcGaussNodes[j]);
    }
    remainder = o.ColorSlope * (halfLength * sum);
  }
  hrcSpanResult r;
  r.OpticalDepth = hrcOpticalDepth(fLocal, o, length);
  hrc_vec3 colorEnd =
    o.ColorBase + o.ColorSlope * (hrcEvaluateCubic(fLocal, length) - o.ScalarBase);
  hrc_real opacity = hrcOpacity(r.OpticalDepth);
  // The colour stays between the table's two nodes, so the emission stays
  // between their colours times the opacity; this holds the result there
  // where rounding or a tangled cell's field would leave it.
  r.Color = clamp(colorEnd * opacity - remainder, o.ColorLow * opacity, o.ColorHigh * opacity);
  return r;
}

// Front-to-back accumulation along a ray, of the opacity rather than the
// transmittance, so that optical depths far below the precision of 1 count.
struct hrcRayAccumulator
{
  hrc_vec3 Color;
  hrc_real Opacity;
};

#ifdef HRC_ISOSURFACES
void hrcSurfaceHit(int iso, hrc_real s, inout hrcRayAccumulator acc);
#endif

// An iso-surface of premultiplied `color` and opacity `alpha` at the current point.
void hrcAccumulateSurface(inout hrcRayAccumulator acc, hrc_vec3 color, hrc_real alpha)
{
  hrc_real transmittance = 1.0 - acc.Opacity;
  acc.Color += transmittance * color;
  acc.Opacity += transmittance * alpha;
}

void hrcAccumulate(inout hrcRayAccumulator acc, hrcSpanResult span)
{
  hrc_real transmittance = 1.0 - acc.Opacity;
  acc.Color += transmittance * span.Color;
  acc.Opacity += transmittance * hrcOpacity(span.OpticalDepth);
}

// Where to read the scalar that picks a span's piece of the transfer
// function: the middle of the span, or, if the span holds an extremum of f,
// the middle of its longer side (at an extremum f can touch a node without
// crossing it, and there the scalar could pick the piece beyond the node).
hrc_real hrcSpanSample(hrc_vec4 f, hrc_real length, hrc_real a, hrc_real b)
{
  hrc_real extrema[2];
  int n = hrcCubicExtrema(f, length, extrema);
  hrc_real lo = a, hi = b;
  for (int i = 0; i < n; ++i)
  {
    HRC_LOOP_TICK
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

void hrcIntegrateSpan(
  hrc_vec4 f, hrc_real length, hrc_real a, hrc_real b, inout hrcRayAccumulator acc)
{
#ifndef HRC_SURFACES_ONLY
  if (b > a)
  {
    hrcSpanOptics o = hrcOpticsAt(hrcEvaluateCubic(f, hrcSpanSample(f, length, a, b)));
    hrcAccumulate(acc, hrcIntegrateSpanGauss(hrcShiftCubic(f, a), o, b - a));
  }
#endif
}

// The field at the last point a ray passed, with its rounding band (Band < 0
// until the ray has entered a cell); see vtkHexahedralRayIntegration.h,
// IsoSurfaceTrack: a surface counts where the field crosses its value or
// reaches it (comes within the band), so a root at a face, a vertex or an
// extremum counts once.
struct hrcIsoTrack
{
  hrc_real Value;
  hrc_real Band;
  int Surface; // the surface counted last
  bool Near;   // the field has stayed within HRC_ISO_NEAR bands of it since
};

#ifdef HRC_ISOSURFACES
// HRC_ISO_ROUNDING: rounding, in units of the cubic's terms, within which f
// equals a value; HRC_ISO_NEAR: bands the field must leave the surface
// counted last by before a new crossing of it counts. Both are written from
// vtkHexahedralRayIntegration's IsoSurfaceRounding and IsoSurfaceNear
// (SharedConstantsGLSL).

hrc_real hrcIsoBand(hrc_vec4 f, hrc_real length)
{
  hrc_real l = abs(length);
  return HRC_ISO_ROUNDING * HRC_EPSILON *
    (abs(f.x) + l * (abs(f.y) + l * (abs(f.z) + l * abs(f.w))));
}

// Index of the first iso value above `value`.
HRC_BISECTION(hrcIsoUpperBound, hrcIsoCount, hrcIsoValue, <=)

// Index of the first iso value at or above `value`.
HRC_BISECTION(hrcIsoLowerBound, hrcIsoCount, hrcIsoValue, <)

// Whether a crossing of surface i counts, and records it: not if the ray
// has stayed near that surface since it last counted it, where rounding
// between two cells' fields, or a near-tangent ray, would count it twice.
bool hrcCountCrossing(inout hrcIsoTrack track, int i)
{
  if (i == track.Surface && track.Near)
  {
    return false;
  }
  track.Surface = i;
  track.Near = true;
  return true;
}

// The ray arrives at the field value `value` (band `band`) at s: the
// surfaces it reaches there and had not reached and, at a face (where the
// field may jump from one cell to the next), those it jumps over, in order
// along the ray, each after the span in front of it; then `track` moves to
// this point. Returns true if the ray is then opaque enough to stop.
bool hrcArriveAt(hrc_vec4 f, hrc_real length, inout hrcIsoTrack track, hrc_real value,
  hrc_real band, hrc_real s, bool atFace, hrc_real stopOpacity, inout hrc_real spanStart,
  inout hrcRayAccumulator acc)
{
  bool known = track.Band >= 0.0;
  bool rising = !known || value >= track.Value;
  hrc_real previous = known ? track.Value : value;
  hrc_real previousBand = track.Band;
  // Candidates with a margin of a band: each is then decided by the same
  // tests as in the pieces, so that rounding cannot drop it between the two.
  hrc_real margin = 2.0 * max(band, track.Band);
  int first = hrcIsoLowerBound(min(value, previous) - margin);
  int last = max(first, hrcIsoUpperBound(max(value, previous) + margin));
  for (int k = 0; k < last - first; ++k)
  {
    HRC_LOOP_TICK
    int i = rising ? first + k : last - 1 - k;
    hrc_real v = hrcIsoValue(i);
    bool wasReached = known && abs(v - previous) <= previousBand;
    bool reached = abs(v - value) <= band;
    bool jumped = atFace && known && !reached && !wasReached && (v - previous) * (v - value) < 0.0;
    if (((reached && !wasReached) || jumped) && hrcCountCrossing(track, i))
    {
      hrcIntegrateSpan(f, length, spanStart, s, acc);
      spanStart = max(spanStart, s);
      hrcSurfaceHit(i, s, acc);
      if (acc.Opacity >= stopOpacity)
      {
        return true;
      }
    }
  }
  track.Value = value;
  track.Band = band;
  if (track.Surface >= 0 && abs(value - hrcIsoValue(track.Surface)) > HRC_ISO_NEAR * band)
  {
    track.Near = false;
  }
  return false;
}

// Whether the ray, arriving at `value` (band `band`), reaches or (at a face)
// jumps over a surface that would count: hrcArriveAt's test, without
// counting, integrating or moving the track.
bool hrcReachesSurface(hrcIsoTrack track, hrc_real value, hrc_real band, bool atFace)
{
  bool known = track.Band >= 0.0;
  hrc_real previous = known ? track.Value : value;
  hrc_real margin = 2.0 * max(band, track.Band);
  int first = hrcIsoLowerBound(min(value, previous) - margin);
  int last = max(first, hrcIsoUpperBound(max(value, previous) + margin));
  for (int i = first; i < last; ++i)
  {
    HRC_LOOP_TICK
    hrc_real v = hrcIsoValue(i);
    bool wasReached = known && abs(v - previous) <= track.Band;
    bool reached = abs(v - value) <= band;
    bool jumped = atFace && known && !reached && !wasReached && (v - previous) * (v - value) < 0.0;
    if (((reached && !wasReached) || jumped) && !(i == track.Surface && track.Near))
    {
      return true;
    }
  }
  return false;
}

// The track moved to `value` where nothing is crossed: hrcArriveAt's update.
void hrcMoveTrack(inout hrcIsoTrack track, hrc_real value, hrc_real band)
{
  track.Value = value;
  track.Band = band;
  if (track.Surface >= 0 && abs(value - hrcIsoValue(track.Surface)) > HRC_ISO_NEAR * band)
  {
    track.Near = false;
  }
}

// A segment of a cell whose field range holds no iso value, crossed without
// splitting (vtkHexahedralRayIntegration::PassSegment): false, with `track`
// unchanged, if the field jumps over or reaches a surface at the segment's
// start (a face); otherwise true, with `track` moved to the segment's end.
bool hrcPassSegment(hrc_vec4 f, hrc_real length, inout hrcIsoTrack track)
{
  hrc_real band = hrcIsoBand(f, length);
  hrc_real fStart = hrcEvaluateCubic(f, 0.0), fEnd = hrcEvaluateCubic(f, length);
  if (hrcReachesSurface(track, fStart, band, true))
  {
    return false;
  }
  hrcIsoTrack moved = track;
  hrcMoveTrack(moved, fStart, band);
  if (hrcReachesSurface(moved, fEnd, band, false))
  {
    return false;
  }
  hrcMoveTrack(moved, fEnd, band);
  track = moved;
  return true;
}
#endif

#if !defined(HRC_ISOSURFACES) && !defined(HRC_SURFACES_ONLY)
// Whether f(s) lies strictly inside piece `piece` of the table's n nodes
// (between nodes piece - 1 and piece; unbounded below the first and above
// the last).
bool hrcInsidePiece(hrc_vec4 f, hrc_real s, int piece, int n, hrc_real low, hrc_real high)
{
  hrc_real v = hrcEvaluateCubic(f, s);
  return (piece == 0 || v > low) && (piece == n || v < high);
}

// The segment's spans between its `ends` (0, its extrema, its length) where
// the field stays strictly inside one piece of the transfer function at
// them and at the spans' middles: no node is crossed, and each span takes
// that piece (vtkHexahedralReferenceMapper's IntegrateWithinPiece). Returns
// false, having done nothing, where the field leaves the piece.
bool hrcIntegrateWithinPiece(hrc_vec4 f, hrc_real ends[4], int nEnds, hrc_real stopOpacity,
  inout hrcRayAccumulator acc)
{
  int n = hrcNodeCount();
  int piece = hrcUpperBound(f.x);
  hrc_real low = piece > 0 ? hrcNodeScalar(piece - 1) : hrc_real(0.0);
  hrc_real high = piece < n ? hrcNodeScalar(piece) : hrc_real(0.0);
  for (int i = 0; i + 1 < nEnds; ++i)
  {
    HRC_LOOP_TICK
    hrc_real a = ends[i], b = ends[i + 1];
    if (!hrcInsidePiece(f, a, piece, n, low, high) || !hrcInsidePiece(f, b, piece, n, low, high) ||
      (b > a && !hrcInsidePiece(f, 0.5 * (a + b), piece, n, low, high)))
    {
      return false;
    }
  }
  hrcSpanOptics o = hrcPieceOptics(piece);
  for (int i = 0; i + 1 < nEnds; ++i)
  {
    HRC_LOOP_TICK
    hrc_real a = ends[i], b = ends[i + 1];
    if (b > a)
    {
      hrcAccumulate(acc, hrcIntegrateSpanGauss(hrcShiftCubic(f, a), o, b - a));
    }
    if (acc.Opacity >= stopOpacity)
    {
      break;
    }
  }
  return true;
}
#endif

// The spans of the monotone piece [s0, s1] of f (f0, f1 at its ends) up to
// each node crossing and iso-surface crossing inside it, in order, from
// spanStart on (hrcIntegrateSegment); each surface is composited where it
// is crossed. True once the opacity reaches stopOpacity.
bool hrcIntegrateMonotonePiece(hrc_vec4 f, hrc_real length, hrc_real s0, hrc_real s1,
  hrc_real f0, hrc_real f1, hrc_real band, hrc_real stopOpacity, inout hrc_real spanStart,
  inout hrcRayAccumulator acc, inout hrcIsoTrack track)
{
  bool rising = f1 >= f0;
#ifdef HRC_SURFACES_ONLY
  int first = 0, nNodes = 0;
#else
  int first = hrcUpperBound(min(f0, f1));
  int nNodes = max(hrcLowerBound(max(f0, f1)) - first, 0);
#endif
#ifdef HRC_ISOSURFACES
  // Iso values strictly inside; those within the band of an end are
  // reached there instead.
  int isoFirst = hrcIsoUpperBound(min(f0, f1));
  int nIso = max(hrcIsoLowerBound(max(f0, f1)) - isoFirst, 0);
#else
  int isoFirst = 0, nIso = 0;
#endif
  int i = 0, j = 0;
  while (i < nNodes || j < nIso)
  {
    HRC_LOOP_TICK
    int node = rising ? first + i : first + nNodes - 1 - i;
    int surface = rising ? isoFirst + j : isoFirst + nIso - 1 - j;
    bool takeNode = j >= nIso;
    hrc_real value = 0.0;
#ifdef HRC_ISOSURFACES
    if (!takeNode)
    {
      value = hrcIsoValue(surface);
      if (abs(value - f0) <= track.Band || abs(value - f1) <= band)
      {
        ++j;
        continue;
      }
      if (i < nNodes)
      {
        hrc_real nodeValue = hrcNodeScalar(node);
        takeNode = rising ? nodeValue <= value : nodeValue >= value;
      }
    }
#endif
    i += takeNode ? 1 : 0;
    j += takeNode ? 0 : 1;
#ifdef HRC_ISOSURFACES
    if (!takeNode && !hrcCountCrossing(track, surface))
    {
      continue;
    }
#endif
    value = takeNode ? hrcNodeScalar(node) : value;
    hrc_real s = hrcFindCrossing(f, value, s0, s1, f0, f1);
    s = min(max(s, max(s0, spanStart)), s1);
    hrcIntegrateSpan(f, length, spanStart, s, acc);
    spanStart = s;
#ifdef HRC_ISOSURFACES
    if (!takeNode)
    {
      hrcSurfaceHit(surface, s, acc);
    }
#endif
    if (acc.Opacity >= stopOpacity)
    {
      return true;
    }
  }
  return false;
}

// The segment [0, length] of one cell: split at the extrema of f into
// monotone pieces, and at every node crossing (and iso-surface crossing)
// inside them, in order; each span between crossings and extrema is
// integrated as soon as it is known, each surface composited where it is crossed. `track`
// carries the field from the previous cell to this one's end. Stops early
// once the opacity reaches stopOpacity.
void hrcIntegrateSegment(hrc_vec4 f, hrc_real length, hrc_real stopOpacity,
  inout hrcRayAccumulator acc, inout hrcIsoTrack track)
{
  hrc_real ends[4];
  hrc_real extrema[2];
  int nExtrema = hrcCubicExtrema(f, length, extrema);
  ends[0] = 0.0;
  ends[1] = extrema[0];
  ends[2] = extrema[1];
  int nEnds = nExtrema + 1;
  ends[nEnds++] = length;
#if !defined(HRC_ISOSURFACES) && !defined(HRC_SURFACES_ONLY)
  if (hrcIntegrateWithinPiece(f, ends, nEnds, stopOpacity, acc))
  {
    return;
  }
#endif
  hrc_real spanStart = 0.0;
  hrc_real band = 0.0; // iso values within it of an end are reached there
#ifdef HRC_ISOSURFACES
  band = hrcIsoBand(f, length);
  hrc_real fStart = hrcEvaluateCubic(f, 0.0);
  if (hrcArriveAt(f, length, track, fStart, band, 0.0, true, stopOpacity, spanStart, acc))
  {
    return;
  }
#endif
  for (int piece = 0; piece + 1 < nEnds; ++piece)
  {
    HRC_LOOP_TICK
    hrc_real s0 = ends[piece], s1 = ends[piece + 1];
    hrc_real f0 = hrcEvaluateCubic(f, s0), f1 = hrcEvaluateCubic(f, s1);
    if (hrcIntegrateMonotonePiece(
          f, length, s0, s1, f0, f1, band, stopOpacity, spanStart, acc, track))
    {
      return;
    }
#ifdef HRC_ISOSURFACES
    if (hrcArriveAt(f, length, track, f1, band, s1, false, stopOpacity, spanStart, acc))
    {
      return;
    }
#endif
    if (piece + 2 < nEnds && s1 > spanStart)
    {
      // An extremum ends a span (see SplitSegment): a pair of crossings
      // that rounding adds or removes next to it then changes the spans
      // only by its width.
      hrcIntegrateSpan(f, length, spanStart, s1, acc);
      spanStart = s1;
      if (acc.Opacity >= stopOpacity)
      {
        return;
      }
    }
  }
  hrcIntegrateSpan(f, length, spanStart, length, acc);
}
