// SPDX-License-Identifier: BSD-3-Clause
// The integration kernels on their own (Gauss-Legendre rules, extrema, the
// bracketed Newton), then whole rays through the reference mapper against
// closed forms: a constant field in a box, linear colour, linear extinction,
// a ray crossing one transfer-function node, a ray that starts inside the
// mesh, a mesh with a hole, and a scaled and turned vtkVolume; and the
// iso-surface crossings of SplitSegment on hard roots.
#include "HexRayCastTestUtilities.h"

#include "vtkColorTransferFunction.h"
#include "vtkHexahedralLatticeSource.h"
#include "vtkHexahedralMesh.h"
#include "vtkHexahedralRayIntegration.h"
#include "vtkHexahedralReferenceMapper.h"
#include "vtkMinimalStandardRandomSequence.h"
#include "vtkPiecewiseFunction.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <functional>
#include <limits>
#include <utility>
#include <vector>

using namespace hexraycast_test;
namespace hri = vtkHexahedralRayIntegration;

namespace
{
void TestGaussLegendreRules()
{
  for (int n = 1; n <= 16; ++n)
  {
    const hri::GaussLegendreRule rule = hri::MakeGaussLegendreRule(n);
    // Exact for x^k, k <= 2n - 1: int_{-1}^{1} x^k = 2/(k+1) for even k.
    double worst = 0.0;
    for (int k = 0; k <= 2 * n - 1; ++k)
    {
      double sum = 0.0;
      for (int j = 0; j < n; ++j)
      {
        sum += rule.Weights[j] * std::pow(rule.Nodes[j], k);
      }
      worst = std::max(worst, std::abs(sum - ((k % 2 == 0) ? 2.0 / (k + 1) : 0.0)));
    }
    HRC_CHECK(worst < 1e-14, n << "-point rule integrates monomials to " << worst);
    // ... and for x^(2n) it misses by the remainder 2^(2n+1) (n!)^4 / ((2n+1) ((2n)!)^2).
    double sum = 0.0;
    for (int j = 0; j < n; ++j)
    {
      sum += rule.Weights[j] * std::pow(rule.Nodes[j], 2 * n);
    }
    const double remainder = std::exp((2 * n + 1) * std::log(2.0) + 4.0 * std::lgamma(n + 1.0) -
      std::log(2.0 * n + 1.0) - 2.0 * std::lgamma(2.0 * n + 1.0));
    HRC_CHECK(std::abs((2.0 / (2 * n + 1) - sum) / remainder - 1.0) < 1e-6,
      n << "-point rule: x^2n misses by " << 2.0 / (2 * n + 1) - sum << ", not " << remainder);
  }
}

void TestCubicExtremaAndCrossings()
{
  // f = (s-1)(s-2)(s-4) expanded; f' = 3s^2 - 14s + 14, roots (7 +- sqrt(7))/3.
  const hri::Cubic f(-8.0, 14.0, -7.0, 1.0);
  double roots[2];
  HRC_CHECK(hri::CubicExtrema(f, 5.0, roots) == 2, "two extrema");
  HRC_CHECK(std::abs(roots[0] - (7.0 - std::sqrt(7.0)) / 3.0) < 1e-14 &&
      std::abs(roots[1] - (7.0 + std::sqrt(7.0)) / 3.0) < 1e-14,
    "extrema " << roots[0] << " " << roots[1]);
  HRC_CHECK(hri::CubicExtrema(f, 2.0, roots) == 1, "one extremum inside (0, 2)");
  // A tiny leading coefficient leaves the quadratic's root accurate.
  const hri::Cubic g(0.0, -1.0, 0.5, 1e-17); // f' ~ s - 1
  HRC_CHECK(hri::CubicExtrema(g, 3.0, roots) == 1 && std::abs(roots[0] - 1.0) < 1e-15,
    "tiny cubic term: extremum " << roots[0]);
  // Linear: no extremum.
  HRC_CHECK(hri::CubicExtrema(hri::Cubic(1.0, 2.0, 0.0, 0.0), 3.0, roots) == 0, "linear");

  // The shortcut for a monotone field: taken where f' stays away from 0,
  // never where f' has a root in [0, length], however near an end (down to
  // 1e-6 of the length, where the cubic's own rounding cannot move it out).
  HRC_CHECK(hri::MonotoneOver(0.3, 0.2, 1.0, 1.0), "f' = 1 + 0.2 s + 0.3 s^2 is monotone on [0, 1]");
  HRC_CHECK(!hri::MonotoneOver(0.3, 0.2, 1.0, 2.0), "but not surely on [0, 2]");
  vtkNew<vtkMinimalStandardRandomSequence> draws;
  int inside = 0;
  for (int i = 0; i < 20000; ++i)
  {
    const double length = 0.01 + 2.0 * draws->GetNextValue();
    const double end = std::pow(10.0, -6.0 * draws->GetNextValue()); // 1e-6 to 1
    const double r1 = length * (draws->GetNextValue() < 0.5 ? end : 1.0 - end);
    const double r2 = 6.0 * draws->GetNextValue() - 3.0;
    const double a = (draws->GetNextValue() < 0.5 ? -1.0 : 1.0) * (0.1 + draws->GetNextValue());
    // f' = a (s - r1) (s - r2) = 3 w s^2 + 2 z s + y
    const hri::Cubic c(0.0, a * r1 * r2, -0.5 * a * (r1 + r2), a / 3.0);
    HRC_CHECK(!hri::MonotoneOver(3.0 * c.w, 2.0 * c.z, c.y, length),
      "f' with a root at " << r1 << " in [0, " << length << "] taken as monotone");
    inside += hri::CubicExtrema(c, length, roots) > 0;
  }
  HRC_CHECK(inside > 19000, "extrema found inside for " << inside << " of 20000");

  // Crossings of random monotone cubics, against the value.
  vtkNew<vtkMinimalStandardRandomSequence> random;
  double worst = 0.0;
  for (int i = 0; i < 20000; ++i)
  {
    hri::Cubic c;
    for (int k = 0; k < 4; ++k)
    {
      c[k] = 4.0 * random->GetNextValue() - 2.0;
    }
    const double length = 0.01 + 2.0 * random->GetNextValue();
    double ext[2];
    const int n = hri::CubicExtrema(c, length, ext);
    const double s1 = n > 0 ? ext[0] : length;
    const double f0 = hri::EvaluateCubic(c, 0.0), f1 = hri::EvaluateCubic(c, s1);
    const double value = f0 + (f1 - f0) * random->GetNextValue();
    const double s = hri::FindCrossing(c, value, 0.0, s1, f0, f1);
    HRC_CHECK(s >= 0.0 && s <= s1, "crossing outside its bracket");
    worst = std::max(worst, std::abs(hri::EvaluateCubic(c, s) - value));
  }
  HRC_CHECK(worst < 1e-13, "crossings hit the node value to " << worst);
}

// A box of 4 x 3 x 3 cells, [0, 2] x [0, 1] x [0, 1], with `field`.
vtkSmartPointer<vtkUnstructuredGrid> Box(int field, double x0 = 0.0)
{
  vtkNew<vtkHexahedralLatticeSource> source;
  source->SetDimensions(4, 3, 3);
  source->SetLength(2.0, 1.0, 1.0);
  source->SetTranslation(x0, 0.0, 0.0);
  source->SetField(field);
  source->Update();
  return source->GetOutput();
}

struct Node
{
  double Scalar;
  double Rgb[3];
  double Opacity;
};

vtkSmartPointer<vtkVolume> MakeVolume(const std::vector<Node>& nodes, double unitDistance)
{
  vtkNew<vtkColorTransferFunction> color;
  vtkNew<vtkPiecewiseFunction> opacity;
  for (const Node& n : nodes)
  {
    color->AddRGBPoint(n.Scalar, n.Rgb[0], n.Rgb[1], n.Rgb[2]);
    opacity->AddPoint(n.Scalar, n.Opacity);
  }
  vtkNew<vtkVolumeProperty> property;
  property->SetColor(color);
  property->SetScalarOpacity(opacity);
  property->SetScalarOpacityUnitDistance(unitDistance);
  auto volume = vtkSmartPointer<vtkVolume>::New();
  volume->SetProperty(property);
  return volume;
}

// The largest difference between two RGBA colours, channel by channel.
double LargestError(const double rgba[4], const double expected[4])
{
  double error = 0.0;
  for (int i = 0; i < 4; ++i)
  {
    error = std::max(error, std::abs(rgba[i] - expected[i]));
  }
  return error;
}

// Integrates along +x at (y, z) = (0.37, 0.61) from x = start, in both modes.
void CheckRay(vtkUnstructuredGrid* grid, vtkVolume* volume, double start, const double expected[4],
  double tolerance, const char* what)
{
  vtkNew<vtkHexahedralReferenceMapper> mapper;
  mapper->SetInputData(grid);
  mapper->SetEarlyTerminationOpacity(1.0);
  const double origin[3] = { start, 0.37, 0.61 }, direction[3] = { 1.0, 0.0, 0.0 };
  for (int mode : { vtkHexahedralReferenceMapper::ADAPTIVE, vtkHexahedralReferenceMapper::GAUSS })
  {
    mapper->SetIntegrationMode(mode);
    mapper->SetNumberOfGaussPoints(5);
    double rgba[4];
    mapper->IntegrateRay(volume, origin, direction, 0.0, 100.0, rgba);
    const double error = LargestError(rgba, expected);
    // Gauss is exact only where the colour is constant along the span.
    const double bound = mode == vtkHexahedralReferenceMapper::ADAPTIVE
      ? tolerance
      : tolerance + mapper->ComputeGaussErrorBound(volume, origin, direction, 0.0, 100.0);
    HRC_CHECK(error <= bound,
      what << (mode ? " (adaptive)" : " (Gauss 5)") << ": error " << error << " > " << bound
           << "; got " << rgba[0] << " " << rgba[1] << " " << rgba[2] << " " << rgba[3]);
  }
}

void TestClosedForms()
{
  const double tol = 1e-12;
  const double c[3] = { 0.2, 0.5, 0.8 };
  // Constant field: colour c, sigma = 0.3 / 0.5 over L = 2: c (1 - exp(-sigma L)).
  {
    auto grid = Box(vtkHexahedralLatticeSource::CONSTANT);
    auto volume = MakeVolume({ { 0.0, { c[0], c[1], c[2] }, 0.3 }, { 2.0, { c[0], c[1], c[2] }, 0.3 } }, 0.5);
    const double alpha = 1.0 - std::exp(-0.6 * 2.0);
    const double expected[4] = { c[0] * alpha, c[1] * alpha, c[2] * alpha, alpha };
    CheckRay(grid, volume, -1.0, expected, tol, "constant field");
    // Starting inside the mesh at x = 0.7: the path is 1.3 long.
    const double inside = 1.0 - std::exp(-0.6 * 1.3);
    const double expectedInside[4] = { c[0] * inside, c[1] * inside, c[2] * inside, inside };
    CheckRay(grid, volume, 0.7, expectedInside, tol, "ray starting inside");
    // Two boxes with a gap ([0, 2] and [3, 5]): the ray leaves and re-enters.
    vtkNew<vtkAppendFilter> append;
    append->AddInputData(grid);
    append->AddInputData(Box(vtkHexahedralLatticeSource::CONSTANT, 3.0));
    append->MergePointsOff();
    append->Update();
    const double twice = 1.0 - std::exp(-0.6 * 4.0);
    const double expectedTwice[4] = { c[0] * twice, c[1] * twice, c[2] * twice, twice };
    CheckRay(append->GetOutput(), volume, -1.0, expectedTwice, tol, "mesh with a hole");

    // A vtkVolume scaled by 2 along x and turned 90 degrees about z: the box
    // spans 4 world units along y. Distances are world distances.
    volume->SetScale(2.0, 1.0, 1.0);
    volume->RotateZ(90.0);
    vtkNew<vtkHexahedralReferenceMapper> mapper;
    mapper->SetInputData(grid);
    mapper->SetIntegrationModeToAdaptive();
    // World (x, y) = (-y_data, 2 x_data): data (x, 0.37, 0.61) is world (-0.37, 2x, 0.61).
    const double origin[3] = { -0.37, -1.0, 0.61 }, direction[3] = { 0.0, 1.0, 0.0 };
    double rgba[4];
    mapper->IntegrateRay(volume, origin, direction, 0.0, 100.0, rgba);
    const double scaled = 1.0 - std::exp(-0.6 * 4.0);
    HRC_CHECK(std::abs(rgba[3] - scaled) < tol && std::abs(rgba[0] - c[0] * scaled) < tol,
      "scaled and turned volume: alpha " << rgba[3] << ", expected " << scaled);
  }
  // Linear field f = x/2 + 2.57 along the ray; nodes at 2 and 4.
  auto grid = Box(vtkHexahedralLatticeSource::LINEAR);
  const double f0 = 0.5 * 0.0 + 2.0 * 0.37 + 3.0 * 0.61, slope = 0.5, length = 2.0;
  {
    // Linear colour, constant sigma: C(s) = a + b s,
    // I = a (1 - e^{-sL}) + b (1 - e^{-sL} (1 + sL)) / s.
    const double ca[3] = { 0.1, 0.9, 0.3 }, cb[3] = { 0.8, 0.2, 0.6 };
    auto volume = MakeVolume({ { 2.0, { ca[0], ca[1], ca[2] }, 0.3 }, { 4.0, { cb[0], cb[1], cb[2] }, 0.3 } }, 0.5);
    const double sigma = 0.6, e = std::exp(-sigma * length);
    double expected[4];
    for (int i = 0; i < 3; ++i)
    {
      const double b = (cb[i] - ca[i]) / 2.0 * slope, a = ca[i] + (cb[i] - ca[i]) / 2.0 * (f0 - 2.0);
      expected[i] = a * (1.0 - e) + b * (1.0 - e * (1.0 + sigma * length)) / sigma;
    }
    expected[3] = 1.0 - e;
    CheckRay(grid, volume, -1.0, expected, 1e-10, "linear colour");
  }
  {
    // Constant colour, linear extinction sigma(s) = s0 + k s: tau = s0 L + k L^2 / 2.
    auto volume = MakeVolume({ { 2.0, { c[0], c[1], c[2] }, 0.1 }, { 4.0, { c[0], c[1], c[2] }, 0.5 } }, 1.0);
    const double s0 = 0.1 + 0.2 * (f0 - 2.0), k = 0.2 * slope;
    const double alpha = 1.0 - std::exp(-(s0 * length + 0.5 * k * length * length));
    const double expected[4] = { c[0] * alpha, c[1] * alpha, c[2] * alpha, alpha };
    CheckRay(grid, volume, -1.0, expected, tol, "linear extinction");
  }
  {
    // One node crossed at f = 3, s = (3 - f0) / slope: piecewise-linear extinction.
    auto volume = MakeVolume({ { 2.0, { c[0], c[1], c[2] }, 0.1 }, { 3.0, { c[0], c[1], c[2] }, 0.6 },
                                 { 4.0, { c[0], c[1], c[2] }, 0.2 } },
      1.0);
    const double sc = (3.0 - f0) / slope;
    auto sigma = [&](double s) {
      const double f = f0 + slope * s;
      return f < 3.0 ? 0.1 + 0.5 * (f - 2.0) : 0.6 - 0.4 * (f - 3.0);
    };
    // Each piece is linear in s: the trapezoid rule is exact.
    const double tau = 0.5 * sc * (sigma(0.0) + sigma(sc)) +
      0.5 * (length - sc) * (sigma(sc) + sigma(length));
    const double alpha = 1.0 - std::exp(-tau);
    const double expected[4] = { c[0] * alpha, c[1] * alpha, c[2] * alpha, alpha };
    CheckRay(grid, volume, -1.0, expected, tol, "one node crossing, extinction");
  }
  {
    // A cubic along the ray: the TRILINEAR field (1 + u)(2 - v)(1 + 2w) is one
    // polynomial over the whole box, so along a diagonal ray f(t) is one cubic
    // and, with extinction linear in f, tau is the integral of a cubic: the
    // 2-point Gauss rule over the whole chord gives it exactly.
    vtkNew<vtkHexahedralLatticeSource> source;
    source->SetDimensions(4, 3, 3);
    source->SetLength(2.0, 1.0, 1.0);
    source->SetField(vtkHexahedralLatticeSource::TRILINEAR);
    source->Update();
    auto volume = MakeVolume({ { 0.0, { c[0], c[1], c[2] }, 0.05 }, { 13.0, { c[0], c[1], c[2] }, 0.6 } }, 1.0);
    const double origin[3] = { -0.5, -0.2, -0.3 };
    double direction[3] = { 1.0, 0.45, 0.55 };
    const double norm = std::sqrt(1.0 + 0.45 * 0.45 + 0.55 * 0.55);
    double tIn = 0.0, tOut = 1e300;
    const double high[3] = { 2.0, 1.0, 1.0 };
    for (int i = 0; i < 3; ++i)
    {
      direction[i] /= norm;
      tIn = std::max(tIn, (0.0 - origin[i]) / direction[i]);
      tOut = std::min(tOut, (high[i] - origin[i]) / direction[i]);
    }
    auto sigma = [&](double t) {
      const double u = (origin[0] + t * direction[0]) / 2.0, v = origin[1] + t * direction[1],
                   w = origin[2] + t * direction[2];
      return 0.05 + (0.6 - 0.05) / 13.0 * source->EvaluateField(u, v, w);
    };
    const double half = 0.5 * (tOut - tIn), mid = 0.5 * (tIn + tOut), g = 1.0 / std::sqrt(3.0);
    const double tau = half * (sigma(mid - half * g) + sigma(mid + half * g));
    const double alpha = 1.0 - std::exp(-tau);
    const double expected[4] = { c[0] * alpha, c[1] * alpha, c[2] * alpha, alpha };
    vtkNew<vtkHexahedralReferenceMapper> mapper;
    mapper->SetInputConnection(source->GetOutputPort());
    mapper->SetEarlyTerminationOpacity(1.0);
    double rgba[4];
    mapper->IntegrateRay(volume, origin, direction, 0.0, 100.0, rgba);
    const double error = LargestError(rgba, expected);
    HRC_CHECK(error < tol, "cubic field, linear extinction: error " << error << ", alpha "
                                                                    << rgba[3] << " vs " << alpha);
  }
  {
    // One colour node crossed, constant sigma: piecewise-linear colour.
    const double c1[3] = { 0.9, 0.1, 0.1 }, c2[3] = { 0.1, 0.9, 0.2 }, c3[3] = { 0.2, 0.3, 1.0 };
    auto volume = MakeVolume({ { 2.0, { c1[0], c1[1], c1[2] }, 0.4 }, { 3.0, { c2[0], c2[1], c2[2] }, 0.4 },
                                 { 4.0, { c3[0], c3[1], c3[2] }, 0.4 } },
      1.0);
    const double sigma = 0.4, sc = (3.0 - f0) / slope;
    // int_a^b (alpha + beta (s - a)) sigma e^{-sigma s} ds.
    auto piece = [&](double a, double b, double alpha, double beta) {
      const double h = b - a, e = std::exp(-sigma * h);
      return std::exp(-sigma * a) * (alpha * (1.0 - e) + beta * (1.0 - e * (1.0 + sigma * h)) / sigma);
    };
    double expected[4];
    for (int i = 0; i < 3; ++i)
    {
      const double first = c1[i] + (c2[i] - c1[i]) * (f0 - 2.0);
      expected[i] = piece(0.0, sc, first, (c2[i] - c1[i]) * slope) +
        piece(sc, length, c2[i], (c3[i] - c2[i]) * slope);
    }
    expected[3] = 1.0 - std::exp(-sigma * length);
    CheckRay(grid, volume, -1.0, expected, 1e-10, "one node crossing, colour");
  }
}
// The iso-surface crossings of a sequence of segments (cells along a ray),
// as (t, surface) pairs, t from the start of the first.
std::vector<std::pair<double, int>> SurfaceCrossings(
  const std::vector<std::pair<hri::Cubic, double>>& segments, const std::vector<double>& values)
{
  std::vector<std::pair<double, int>> crossings;
  hri::IsoSurfaceTrack track;
  std::vector<hri::SegmentBreak> breaks;
  double t0 = 0.0;
  for (const auto& segment : segments)
  {
    hri::SplitSegment(segment.first, segment.second, nullptr, values, track, breaks);
    for (const hri::SegmentBreak& b : breaks)
    {
      if (b.Surface >= 0)
      {
        crossings.emplace_back(t0 + b.S, b.Surface);
      }
    }
    t0 += segment.second;
  }
  return crossings;
}

bool SameCrossings(const std::vector<std::pair<double, int>>& found,
  const std::vector<std::pair<double, int>>& expected, double tolerance)
{
  if (found.size() != expected.size())
  {
    return false;
  }
  for (size_t i = 0; i < found.size(); ++i)
  {
    if (found[i].second != expected[i].second ||
      std::abs(found[i].first - expected[i].first) > tolerance)
    {
      return false;
    }
  }
  return true;
}

void TestIsoSurfaceCrossings()
{
  const double eps = std::numeric_limits<double>::epsilon();
  // (s - 1)(s - 2)(s - 4): three roots of one cubic, in order.
  HRC_CHECK(SameCrossings(SurfaceCrossings({ { hri::Cubic(-8.0, 14.0, -7.0, 1.0), 5.0 } }, { 0.0 }),
              { { 1.0, 0 }, { 2.0, 0 }, { 4.0, 0 } }, 1e-14),
    "three roots in one segment");
  // 0.25 - (s - 0.5)^2 = s - s^2 touches 0.25 at its maximum: once.
  HRC_CHECK(SameCrossings(SurfaceCrossings({ { hri::Cubic(0.0, 1.0, -1.0, 0.0), 1.0 } }, { 0.25 }),
              { { 0.5, 0 } }, 1e-14),
    "tangent root counted once");
  // A value just above the maximum is not crossed; just below it, twice.
  HRC_CHECK(SurfaceCrossings({ { hri::Cubic(0.0, 1.0, -1.0, 0.0), 1.0 } }, { 0.25 + 1e-9 }).empty(),
    "value above the maximum");
  HRC_CHECK(SurfaceCrossings({ { hri::Cubic(0.0, 1.0, -1.0, 0.0), 1.0 } }, { 0.25 - 1e-6 }).size() == 2,
    "value below the maximum crossed twice");
  // f = s over two cells, the value on their shared face: once, at the face.
  const std::vector<std::pair<hri::Cubic, double>> linear = { { hri::Cubic(0.0, 1.0, 0.0, 0.0), 1.0 },
    { hri::Cubic(1.0, 1.0, 0.0, 0.0), 1.0 } };
  HRC_CHECK(SameCrossings(SurfaceCrossings(linear, { 1.0 }), { { 1.0, 0 } }, 0.0),
    "root on a shared face counted once");
  HRC_CHECK(SameCrossings(SurfaceCrossings(linear, { 0.0 }), { { 0.0, 0 } }, 0.0),
    "root at the entry");
  // The two cells disagree at their face by rounding, on either side of the
  // value: still once.
  for (double gap : { 3.0 * eps, -3.0 * eps, 20.0 * eps, -20.0 * eps })
  {
    const std::vector<std::pair<hri::Cubic, double>> split = {
      { hri::Cubic(0.0, 1.0, 0.0, 0.0), 1.0 }, { hri::Cubic(1.0 + gap, 1.0, 0.0, 0.0), 1.0 }
    };
    HRC_CHECK(SurfaceCrossings(split, { 1.0 }).size() == 1,
      "face value off by " << gap / eps << " epsilon: counted once");
    HRC_CHECK(SurfaceCrossings(split, { 1.0 - 1e-13 }).size() == 1 &&
        SurfaceCrossings(split, { 1.0 + 1e-13 }).size() == 1,
      "crossing next to a face off by " << gap / eps << " epsilon: counted once");
  }
  // A crossing just before a face, where the next cell's field starts back
  // within its rounding band of the value (they disagree by more than a
  // band): counted in the first cell only.
  const std::vector<std::pair<hri::Cubic, double>> behind = {
    { hri::Cubic(0.0, 1.0, 0.0, 0.0), 1.0 }, { hri::Cubic(1.0 - 45.0 * eps, 1.0, 0.0, 0.0), 1.0 }
  };
  HRC_CHECK(SurfaceCrossings(behind, { 1.0 - 40.0 * eps }).size() == 1,
    "crossing just before a face counted again after it");
  // A field that jumps over the value between two cells (a broken mesh): once.
  HRC_CHECK(SameCrossings(SurfaceCrossings({ { hri::Cubic(0.0, 0.0, 0.0, 0.0), 1.0 },
                                             { hri::Cubic(2.0, 0.0, 0.0, 0.0), 1.0 } },
                            { 1.0 }),
              { { 1.0, 0 } }, 0.0),
    "jump over the value at a face");
  // A constant field equal to the value: once, where the ray enters.
  HRC_CHECK(SameCrossings(SurfaceCrossings({ { hri::Cubic(0.5, 0.0, 0.0, 0.0), 1.0 },
                                             { hri::Cubic(0.5, 0.0, 0.0, 0.0), 1.0 } },
                            { 0.5 }),
              { { 0.0, 0 } }, 0.0),
    "constant field at the value");
  // Several values and transfer-function nodes, merged in order along the ray.
  hri::TransferFunctionTable tf;
  tf.Scalar = { 0.5, 1.5, 2.5 };
  tf.Color.assign(3, hri::dvec3(1.0));
  tf.Extinction.assign(3, 1.0);
  hri::IsoSurfaceTrack track;
  std::vector<hri::SegmentBreak> breaks;
  hri::SplitSegment(hri::Cubic(3.0, -1.0, 0.0, 0.0), 3.0, &tf, { 1.0, 2.0 }, track, breaks);
  const double expected[][2] = { { 0.5, -1 }, { 1.0, 1 }, { 1.5, -1 }, { 2.0, 0 }, { 2.5, -1 },
    { 3.0, -1 } };
  bool inOrder = breaks.size() == 6;
  for (size_t i = 0; inOrder && i < breaks.size(); ++i)
  {
    inOrder = std::abs(breaks[i].S - expected[i][0]) < 1e-14 &&
      breaks[i].Surface == static_cast<int>(expected[i][1]);
  }
  HRC_CHECK(inOrder, "nodes and surfaces merged in order on a falling field");
}
} // namespace

int TestHexahedralIntegration(int, char*[])
{
  TestGaussLegendreRules();
  TestCubicExtremaAndCrossings();
  TestIsoSurfaceCrossings();
  TestClosedForms();
  return Result("TestHexahedralIntegration");
}
