// SPDX-License-Identifier: BSD-3-Clause
#include "vtkHexahedralRayIntegration.h"

#include "vtkColorTransferFunction.h"
#include "vtkContourValues.h"
#include "vtkLight.h"
#include "vtkLightCollection.h"
#include "vtkMath.h"
#include "vtkPiecewiseFunction.h"
#include "vtkRenderer.h"
#include "vtkVolumeProperty.h"

#include <complex>
#include <sstream>

namespace vtkHexahedralRayIntegration
{

GaussLegendreRule MakeGaussLegendreRule(int n)
{
  GaussLegendreRule rule;
  n = std::max(n, 1);
  rule.Nodes.resize(n);
  rule.Weights.resize(n);
  const double pi = 3.14159265358979323846;
  for (int i = 0; i < (n + 1) / 2; ++i)
  {
    // Newton's method on P_n from the asymptotic guess for its i-th root.
    double z = std::cos(pi * (i + 0.75) / (n + 0.5));
    double dp = 1.0;
    for (int iteration = 0; iteration < 100; ++iteration)
    {
      double p = 1.0, pPrevious = 0.0;
      for (int j = 1; j <= n; ++j)
      {
        const double pOlder = pPrevious;
        pPrevious = p;
        p = ((2.0 * j - 1.0) * z * pPrevious - (j - 1.0) * pOlder) / j;
      }
      dp = n * (z * p - pPrevious) / (z * z - 1.0);
      const double step = p / dp;
      z -= step;
      if (std::abs(step) < 1e-16)
      {
        break;
      }
    }
    const double w = 2.0 / ((1.0 - z * z) * dp * dp);
    rule.Nodes[i] = -z;
    rule.Nodes[n - 1 - i] = z;
    rule.Weights[i] = w;
    rule.Weights[n - 1 - i] = w;
  }
  return rule;
}

TransferFunctionTable MakeTransferFunctionTable(vtkVolumeProperty* property)
{
  TransferFunctionTable tf;
  if (!property)
  {
    return tf;
  }
  vtkPiecewiseFunction* opacity = property->GetScalarOpacity(0);
  vtkColorTransferFunction* color =
    property->GetColorChannels(0) == 3 ? property->GetRGBTransferFunction(0) : nullptr;
  vtkPiecewiseFunction* gray =
    property->GetColorChannels(0) == 1 ? property->GetGrayTransferFunction(0) : nullptr;
  std::vector<double> scalars;
  double node[6];
  for (int i = 0; opacity && i < opacity->GetSize(); ++i)
  {
    opacity->GetNodeValue(i, node);
    scalars.push_back(node[0]);
  }
  for (int i = 0; color && i < color->GetSize(); ++i)
  {
    color->GetNodeValue(i, node);
    scalars.push_back(node[0]);
  }
  for (int i = 0; gray && i < gray->GetSize(); ++i)
  {
    gray->GetNodeValue(i, node);
    scalars.push_back(node[0]);
  }
  std::sort(scalars.begin(), scalars.end());
  scalars.erase(std::unique(scalars.begin(), scalars.end()), scalars.end());
  const double unitDistance = property->GetScalarOpacityUnitDistance(0);
  tf.UnitDistance = std::max(unitDistance, 1e-300);
  for (double x : scalars)
  {
    dvec3 rgb(1.0);
    if (color)
    {
      // GetTable, not the virtual GetColor: a vtkDiscretizableColorTransferFunction
      // (ParaView's colour maps, Discretize on by default) answers GetColor from
      // its 8-bit lookup table, which shifts each node's colour by up to a bin
      // and rounds it to 1/255. VTK's own volume mappers read GetTable too
      // (vtkOpenGLVolumeRGBTable), so Discretize does not apply to volumes.
      color->GetTable(x, x, 1, &rgb.x);
    }
    else if (gray)
    {
      rgb = dvec3(gray->GetValue(x));
    }
    tf.Scalar.push_back(x);
    tf.Color.push_back(rgb);
    tf.Extinction.push_back(opacity ? std::max(opacity->GetValue(x), 0.0) / tf.UnitDistance : 0.0);
  }
  return tf;
}

std::string SharedConstantsGLSL()
{
  std::ostringstream out;
  out.precision(17);
  out << std::showpoint; // float literals
  out << "#define HRC_ISO_ROUNDING " << IsoSurfaceRounding << "\n";
  out << "#define HRC_ISO_NEAR " << IsoSurfaceNear << "\n";
  out << std::noshowpoint << "#define HRC_MAX_LIGHTS " << MaximumShaderLights << "\n";
  return out.str();
}

std::string GaussLegendreGLSL(int n, bool fp64)
{
  const GaussLegendreRule rule = MakeGaussLegendreRule(n);
  n = static_cast<int>(rule.Nodes.size());
  std::ostringstream out;
  out.precision(fp64 ? 17 : 9);
  out << "#define HRC_GAUSS_POINTS " << n << "\n";
  for (int table = 0; table < 2; ++table)
  {
    const std::vector<double>& values = table == 0 ? rule.Nodes : rule.Weights;
    out << "const hrc_real " << (table == 0 ? "hrcGaussNodes" : "hrcGaussWeights") << "[" << n
        << "] = hrc_real[" << n << "](";
    for (int j = 0; j < n; ++j)
    {
      out << std::showpoint << values[j] << (fp64 ? "lf" : "") << (j + 1 < n ? ", " : ");\n");
    }
  }
  return out.str();
}

int PieceIndex(const TransferFunctionTable& tf, double scalar)
{
  return static_cast<int>(std::upper_bound(tf.Scalar.begin(), tf.Scalar.end(), scalar) - tf.Scalar.begin());
}

SpanOptics PieceOptics(const TransferFunctionTable& tf, int piece)
{
  SpanOptics o;
  const int n = tf.Size();
  if (n == 0)
  {
    return o;
  }
  const int k = piece - 1;
  const int base = std::min(std::max(k, 0), n - 1);
  o.ScalarBase = tf.Scalar[base];
  o.ColorBase = tf.Color[base];
  o.ExtinctionBase = tf.Extinction[base];
  o.ColorLow = o.ColorHigh = o.ColorBase;
  if (k >= 0 && k < n - 1)
  {
    const double width = tf.Scalar[k + 1] - tf.Scalar[k];
    o.ColorSlope = (tf.Color[k + 1] - tf.Color[k]) / width;
    o.ExtinctionSlope = (tf.Extinction[k + 1] - tf.Extinction[k]) / width;
    o.ColorLow = glm::min(tf.Color[k], tf.Color[k + 1]);
    o.ColorHigh = glm::max(tf.Color[k], tf.Color[k + 1]);
  }
  return o;
}

SpanOptics OpticsAt(const TransferFunctionTable& tf, double scalar)
{
  return PieceOptics(tf, PieceIndex(tf, scalar));
}

IsoSurfaceTable MakeIsoSurfaceTable(vtkVolumeProperty* property)
{
  IsoSurfaceTable iso;
  if (!property)
  {
    return iso;
  }
  vtkContourValues* contours = property->GetIsoSurfaceValues();
  std::vector<double> values(contours->GetValues(), contours->GetValues() + contours->GetNumberOfContours());
  std::sort(values.begin(), values.end());
  values.erase(std::unique(values.begin(), values.end()), values.end());
  vtkPiecewiseFunction* opacity = property->GetScalarOpacity(0);
  for (double v : values)
  {
    if (!std::isfinite(v))
    {
      continue;
    }
    dvec3 rgb(1.0);
    if (property->GetColorChannels(0) == 3)
    {
      property->GetRGBTransferFunction(0)->GetTable(v, v, 1, &rgb.x); // see above
    }
    else
    {
      rgb = dvec3(property->GetGrayTransferFunction(0)->GetValue(v));
    }
    iso.Value.push_back(v);
    iso.Color.push_back(glm::clamp(rgb, 0.0, 1.0));
    iso.Opacity.push_back(opacity ? std::min(std::max(opacity->GetValue(v), 0.0), 1.0) : 1.0);
  }
  return iso;
}

namespace
{
// One of VTK's lights as the shading sees it.
SurfaceLight ToSurfaceLight(vtkLight* light)
{
  SurfaceLight l;
  double position[3], focal[3];
  light->GetTransformedPosition(position);
  light->GetTransformedFocalPoint(focal);
  const dvec3 p(position[0], position[1], position[2]), f(focal[0], focal[1], focal[2]);
  const double intensity = light->GetIntensity();
  const double* diffuse = light->GetDiffuseColor();
  const double* specular = light->GetSpecularColor();
  l.Diffuse = intensity * dvec3(diffuse[0], diffuse[1], diffuse[2]);
  l.Specular = intensity * dvec3(specular[0], specular[1], specular[2]);
  l.Positional = light->GetPositional() != 0;
  // VTK's lights shine from their position towards their focal point.
  const dvec3 axis = l.Positional ? f - p : p - f;
  l.Direction = glm::length(axis) > 0.0 ? glm::normalize(axis) : dvec3(0.0, 0.0, 1.0);
  l.Position = p;
  if (l.Positional)
  {
    const double* a = light->GetAttenuationValues();
    l.Attenuation = dvec3(a[0], a[1], a[2]);
    if (light->GetConeAngle() < 90.0)
    {
      l.ConeCosine = std::cos(vtkMath::RadiansFromDegrees(light->GetConeAngle()));
      l.Exponent = light->GetExponent();
    }
  }
  return l;
}
}

std::vector<SurfaceLight> CollectLights(
  vtkRenderer* renderer, const double viewDirection[3])
{
  std::vector<SurfaceLight> lights;
  vtkLightCollection* collection = renderer ? renderer->GetLights() : nullptr;
  if (collection && collection->GetNumberOfItems() > 0)
  {
    vtkCollectionSimpleIterator it;
    collection->InitTraversal(it);
    while (vtkLight* light = collection->GetNextLight(it))
    {
      if (light->GetSwitch() && light->GetIntensity() > 0.0)
      {
        lights.push_back(ToSurfaceLight(light));
      }
    }
    return lights;
  }
  SurfaceLight headlight;
  const dvec3 d(viewDirection[0], viewDirection[1], viewDirection[2]);
  if (glm::length(d) > 0.0)
  {
    headlight.Direction = -glm::normalize(d);
  }
  lights.push_back(headlight);
  return lights;
}

SurfaceLighting MakeSurfaceLighting(
  vtkVolumeProperty* property, std::vector<SurfaceLight> lights)
{
  SurfaceLighting lighting;
  lighting.Shade = property->GetShade(0) != 0;
  lighting.Ambient = property->GetAmbient(0);
  lighting.Diffuse = property->GetDiffuse(0);
  lighting.Specular = property->GetSpecular(0);
  lighting.SpecularPower = property->GetSpecularPower(0);
  lighting.Lights = std::move(lights);
  return lighting;
}

namespace
{
// Indices [first, last) of the sorted values strictly inside (lo, hi).
void ValuesInside(const std::vector<double>& values, double lo, double hi, int& first, int& last)
{
  first = static_cast<int>(std::upper_bound(values.begin(), values.end(), lo) - values.begin());
  last = std::max(first,
    static_cast<int>(std::lower_bound(values.begin(), values.end(), hi) - values.begin()));
}

// Indices [first, last) of the sorted values in [lo, hi].
void ValuesWithin(const std::vector<double>& values, double lo, double hi, int& first, int& last)
{
  first = static_cast<int>(std::lower_bound(values.begin(), values.end(), lo) - values.begin());
  last = std::max(first,
    static_cast<int>(std::upper_bound(values.begin(), values.end(), hi) - values.begin()));
}

// Appends a break, its fields stored in place: a temporary assembled from
// two stores and then copied whole stalls the copy's load (about a sixth of
// SplitSegment's time).
void AddBreak(std::vector<SegmentBreak>& breaks, double s, int surface)
{
  breaks.emplace_back();
  breaks.back().S = s;
  breaks.back().Surface = surface;
}

// Whether a crossing of surface i counts, and records it: not if the ray
// has stayed near that surface since it last counted it, where rounding
// between two cells' fields, or a near-tangent ray, would count it twice.
bool CountCrossing(IsoSurfaceTrack& track, int i)
{
  if (i == track.Surface && track.Near)
  {
    return false;
  }
  track.Surface = i;
  track.Near = true;
  return true;
}

// The ray arrives at the field value `f` (band `band`) at s: the surfaces it
// reaches there (comes within the band of) and had not reached, and, at a
// face (`atFace`, where the field may jump from one cell to the next), those
// it jumps over, in order along the ray; then `track` moves to this point.
void ArriveAt(const std::vector<double>& iso, IsoSurfaceTrack& track, double f, double band,
  double s, bool atFace, std::vector<SegmentBreak>& breaks)
{
  const bool known = track.Band >= 0.0;
  const bool rising = !known || f >= track.Value;
  const double previous = known ? track.Value : f;
  // Candidates with a margin of a band: each is then decided by the same
  // tests as in the pieces, so that rounding cannot drop it between the two.
  const double margin = 2.0 * std::max(band, track.Band);
  int first, last;
  ValuesWithin(iso, std::min(f, previous) - margin, std::max(f, previous) + margin, first, last);
  for (int k = 0; k < last - first; ++k)
  {
    const int i = rising ? first + k : last - 1 - k;
    const double v = iso[i];
    const bool wasReached = known && std::abs(v - track.Value) <= track.Band;
    const bool reached = std::abs(v - f) <= band;
    const bool jumped =
      atFace && known && !reached && !wasReached && (v - previous) * (v - f) < 0.0;
    if (((reached && !wasReached) || jumped) && CountCrossing(track, i))
    {
      AddBreak(breaks, s, i);
    }
  }
  track.Value = f;
  track.Band = band;
  if (track.Surface >= 0 && std::abs(f - iso[track.Surface]) > IsoSurfaceNear * band)
  {
    track.Near = false;
  }
}
} // namespace

void SplitSegment(const Cubic& f, double length, const TransferFunctionTable* tf,
  const std::vector<double>& iso, IsoSurfaceTrack& track, std::vector<SegmentBreak>& breaks)
{
  breaks.clear();
  // Without iso-surfaces the track has nothing to follow (the GLSL's
  // variant without HRC_ISOSURFACES).
  const bool surfaces = !iso.empty();
  const double band =
    surfaces ? IsoSurfaceBand(f, length, std::numeric_limits<double>::epsilon()) : 0.0;
  if (surfaces)
  {
    ArriveAt(iso, track, EvaluateCubic(f, 0.0), band, 0.0, true, breaks);
  }

  double ends[4] = { 0.0 };
  double extrema[2];
  const int nExtrema = CubicExtrema(f, length, extrema);
  int nEnds = 1;
  for (int i = 0; i < nExtrema; ++i)
  {
    ends[nEnds++] = extrema[i];
  }
  ends[nEnds++] = length;
  const std::vector<double> noNodes;
  const std::vector<double>& nodes = tf ? tf->Scalar : noNodes;
  double last = 0.0;
  for (int piece = 0; piece + 1 < nEnds; ++piece)
  {
    const double s0 = ends[piece], s1 = ends[piece + 1];
    const double f0 = EvaluateCubic(f, s0), f1 = EvaluateCubic(f, s1);
    const bool rising = f1 >= f0;
    const double lo = std::min(f0, f1), hi = std::max(f0, f1);
    // Nodes and iso values strictly inside (lo, hi); iso values within the
    // band of an end are reached there instead.
    int nodeFirst, nodeLast, isoFirst, isoLast;
    ValuesInside(nodes, lo, hi, nodeFirst, nodeLast);
    isoFirst = isoLast = 0;
    if (surfaces)
    {
      ValuesInside(iso, lo, hi, isoFirst, isoLast);
    }
    int i = 0, j = 0;
    while (i < nodeLast - nodeFirst || j < isoLast - isoFirst)
    {
      const int node = rising ? nodeFirst + i : nodeLast - 1 - i;
      const int surface = rising ? isoFirst + j : isoLast - 1 - j;
      if (j < isoLast - isoFirst &&
        (std::abs(iso[surface] - f0) <= track.Band || std::abs(iso[surface] - f1) <= band))
      {
        ++j;
        continue;
      }
      const bool takeNode = j >= isoLast - isoFirst ||
        (i < nodeLast - nodeFirst && (rising ? nodes[node] <= iso[surface] : nodes[node] >= iso[surface]));
      i += takeNode ? 1 : 0;
      j += takeNode ? 0 : 1;
      if (!takeNode && !CountCrossing(track, surface))
      {
        continue;
      }
      const double value = takeNode ? nodes[node] : iso[surface];
      double s = FindCrossing(f, value, s0, s1, f0, f1);
      s = std::min(std::max(s, std::max(s0, last)), s1);
      AddBreak(breaks, s, takeNode ? -1 : surface);
      last = s;
    }
    if (surfaces)
    {
      const size_t before = breaks.size();
      ArriveAt(iso, track, f1, band, s1, false, breaks);
      last = breaks.size() > before ? s1 : last;
    }
    if (piece + 2 < nEnds && s1 > last)
    {
      // An extremum ends a span: where it touches a node, rounding may add
      // or remove a pair of crossings next to it, and the spans then change
      // only by the pair's width, not by a span that holds the extremum.
      AddBreak(breaks, s1, -1);
      last = s1;
    }
  }
  AddBreak(breaks, std::max(length, last), -1);
}

namespace
{
// Whether the ray, arriving at the field value `f` (band `band`), reaches or
// (at a face) jumps over a surface that would count: ArriveAt's test,
// without counting or moving the track.
bool ReachesSurface(const std::vector<double>& iso, const IsoSurfaceTrack& track, double f,
  double band, bool atFace)
{
  const bool known = track.Band >= 0.0;
  const double previous = known ? track.Value : f;
  const double margin = 2.0 * std::max(band, track.Band);
  int first, last;
  ValuesWithin(iso, std::min(f, previous) - margin, std::max(f, previous) + margin, first, last);
  for (int i = first; i < last; ++i)
  {
    const double v = iso[i];
    const bool wasReached = known && std::abs(v - track.Value) <= track.Band;
    const bool reached = std::abs(v - f) <= band;
    const bool jumped =
      atFace && known && !reached && !wasReached && (v - previous) * (v - f) < 0.0;
    if (((reached && !wasReached) || jumped) && !(i == track.Surface && track.Near))
    {
      return true;
    }
  }
  return false;
}

// The track moved to `f` where nothing is crossed: ArriveAt's update.
void MoveTrack(const std::vector<double>& iso, IsoSurfaceTrack& track, double f, double band)
{
  track.Value = f;
  track.Band = band;
  if (track.Surface >= 0 && std::abs(f - iso[track.Surface]) > IsoSurfaceNear * band)
  {
    track.Near = false;
  }
}
} // namespace

bool PassSegment(
  const Cubic& f, double length, const std::vector<double>& iso, IsoSurfaceTrack& track)
{
  const double band = IsoSurfaceBand(f, length, std::numeric_limits<double>::epsilon());
  const double fStart = EvaluateCubic(f, 0.0), fEnd = EvaluateCubic(f, length);
  if (ReachesSurface(iso, track, fStart, band, true))
  {
    return false;
  }
  IsoSurfaceTrack moved = track;
  MoveTrack(iso, moved, fStart, band);
  if (ReachesSurface(iso, moved, fEnd, band, false))
  {
    return false;
  }
  MoveTrack(iso, moved, fEnd, band);
  track = moved;
  return true;
}

void SplitSegment(
  const Cubic& f, double length, const TransferFunctionTable& tf, std::vector<double>& breaks)
{
  IsoSurfaceTrack track;
  std::vector<SegmentBreak> all;
  SplitSegment(f, length, &tf, std::vector<double>(), track, all);
  breaks.assign(1, 0.0);
  for (const SegmentBreak& b : all)
  {
    breaks.push_back(b.S);
  }
}

namespace
{
dvec3 GaussRemainder(
  const Cubic& fLocal, const SpanOptics& o, double a, double b, const GaussLegendreRule& rule)
{
  const double half = 0.5 * (b - a), mid = 0.5 * (a + b);
  double sum = 0.0;
  for (size_t j = 0; j < rule.Nodes.size(); ++j)
  {
    sum += rule.Weights[j] * EmissionRemainder(fLocal, o, mid + half * rule.Nodes[j]);
  }
  return o.ColorSlope * (half * sum);
}

SpanResult FinishSpan(const Cubic& fLocal, const SpanOptics& o, double length, const dvec3& remainder)
{
  SpanResult r;
  r.OpticalDepth = OpticalDepth(fLocal, o, length);
  const dvec3 colorEnd = o.ColorBase + o.ColorSlope * (EvaluateCubic(fLocal, length) - o.ScalarBase);
  const double opacity = Opacity(r.OpticalDepth);
  r.Opacity = opacity;
  // The colour stays between the table's two nodes, so the emission stays
  // between their colours times the opacity; this holds the result there
  // where rounding or a tangled cell's field would leave it.
  r.Color = glm::clamp(colorEnd * opacity - remainder, o.ColorLow * opacity, o.ColorHigh * opacity);
  return r;
}

dvec3 AdaptiveRemainder(const Cubic& fLocal, const SpanOptics& o, double a, double b,
  const dvec3& whole, double tolerance, int depth, const GaussLegendreRule& rule)
{
  const double mid = 0.5 * (a + b);
  const dvec3 left = GaussRemainder(fLocal, o, a, mid, rule);
  const dvec3 right = GaussRemainder(fLocal, o, mid, b, rule);
  const dvec3 refined = left + right;
  const dvec3 change = glm::abs(refined - whole);
  if (depth <= 0 || std::max(change.x, std::max(change.y, change.z)) <= tolerance)
  {
    return refined;
  }
  return AdaptiveRemainder(fLocal, o, a, mid, left, 0.5 * tolerance, depth - 1, rule) +
    AdaptiveRemainder(fLocal, o, mid, b, right, 0.5 * tolerance, depth - 1, rule);
}
} // namespace

SpanResult IntegrateSpanGauss(
  const Cubic& fLocal, const SpanOptics& o, double length, const GaussLegendreRule& rule)
{
  const bool constantColor = o.ColorSlope == dvec3(0.0);
  const dvec3 remainder =
    constantColor ? dvec3(0.0) : GaussRemainder(fLocal, o, 0.0, length, rule);
  return FinishSpan(fLocal, o, length, remainder);
}

SpanResult IntegrateSpanAdaptive(
  const Cubic& fLocal, const SpanOptics& o, double length, double tolerance, int maxDepth)
{
  static const GaussLegendreRule rule16 = MakeGaussLegendreRule(16);
  dvec3 remainder(0.0);
  if (o.ColorSlope != dvec3(0.0) && length > 0.0)
  {
    const dvec3 whole = GaussRemainder(fLocal, o, 0.0, length, rule16);
    remainder = AdaptiveRemainder(fLocal, o, 0.0, length, whole, tolerance, maxDepth, rule16);
  }
  return FinishSpan(fLocal, o, length, remainder);
}

dvec3 GaussErrorBound(const Cubic& fLocal, const SpanOptics& o, double length, int n)
{
  using complex = std::complex<double>;
  if (o.ColorSlope == dvec3(0.0) || !(length > 0.0))
  {
    return dvec3(0.0);
  }
  const double half = 0.5 * length;
  const double sigma0 = o.ExtinctionBase + o.ExtinctionSlope * (fLocal.x - o.ScalarBase);
  // |C'(z) E(z)| / |ColorSlope| on the ellipse: |f'(z)| |1 - exp(-tau(z))|.
  auto modulus = [&](complex h) {
    const complex df = (3.0 * fLocal.w * h + 2.0 * fLocal.z) * h + fLocal.y;
    const complex tau = sigma0 * h +
      o.ExtinctionSlope * h * h * (fLocal.y / 2.0 + h * (fLocal.z / 3.0 + h * fLocal.w / 4.0));
    return std::abs(df) * std::abs(1.0 - std::exp(-tau));
  };
  const double pi = 3.14159265358979323846;
  double best = std::numeric_limits<double>::infinity();
  for (double rho : { 1.05, 1.1, 1.25, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 32.0, 64.0 })
  {
    double m = 0.0;
    for (int k = 0; k < 256; ++k)
    {
      const complex zeta = std::polar(rho, 2.0 * pi * k / 256.0);
      const complex x = 0.5 * (zeta + 1.0 / zeta); // Joukowski map onto the ellipse
      m = std::max(m, modulus(half * (x + 1.0)));
    }
    const double bound = half * (16.0 / 3.0) * m * std::pow(rho, 2.0 - 2.0 * n) / (rho * rho - 1.0);
    best = std::min(best, bound);
  }
  return glm::abs(o.ColorSlope) * best;
}

} // namespace vtkHexahedralRayIntegration
