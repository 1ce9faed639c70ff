// SPDX-License-Identifier: BSD-3-Clause
// The GLSL integration kernels on their own, against their C++ twin.
//
// Compiles Rendering/shaders/vtkHexahedralRayIntegration.glsl (the file the
// GPU mapper uses) into a compute shader in an OSMesa 4.5 core context (no X
// server, no VTK window), runs hrcIntegrateSegment on random and adversarial
// segments (cubics, lengths, transfer-function tables), and compares the
// colour and transmittance of each with the C++ reference's (SplitSegment,
// OpticsAt, IntegrateSpanGauss), in single and in double precision. On the
// same segments it runs hrcCubicExtreme (maximum and minimum intensity
// projection) against CubicExtreme: the extreme's value within
// m u (|a0| + |a1| L + |a2| L^2 + |a3| L^3), the rounding of evaluating the
// cubic (a value picked from another candidate is within that of the same
// extreme; where it lies, s, is not compared: at a flat extremum it is
// ill-conditioned), and the field at the shader's s equal to its value
// within the same bound.
//
// Bound. The C++ side gets the inputs as the shader sees them (rounded to
// the shader's precision), so the two differ by the shader's arithmetic
// only. Every span's result comes out of a chain of at most m = 64 dependent
// roundings of relative size u (2^-24 or 2^-53), and accumulating S spans
// adds one chain per span. The optical depth is a sum of polynomial terms:
// its rounding error is at most m u times the sum of their absolute values,
// |tau| (the same quartic with every term taken positive), and exp(-tau)
// turns an absolute error of tau into the same relative error of the
// transmittance; colours are at most 1. So
//   |GLSL - C++| <= m u (1 + S) (1 + |tau|) max(1, |value|),
// with S and |tau| from the C++ side. A crossing found by Newton's method
// can sit off by ds = m u (1 + |f|) / |f'| (|f'| at the crossing, at least
// m u). Where colour and extinction are continuous in f this changes the
// result only at second order; at a step of the transfer function (two
// nodes at one scalar) it changes tau by the jump of extinction times ds and
// the colour by the jump of colour times the extinction times ds, which the
// bound adds. Early termination stops the ray at the end of a span, so where
// it stops, the whole extinction (and colour times extinction) at that
// crossing times its ds is added too.
//
// A case over its bound is accepted only if, channel by channel and within
// the bound, it lies between the twin's results with every node's scalar
// moved by m u (1 + |scalar|) up and down (or the stop opacity by m u (1 + S)):
// the kernel's result is then that of a table (or stop) within its
// rounding. That happens where an extremum of f touches a node (rounding
// decides which piece of the table the span reads, or whether the extremum
// crosses the node) and where the ray stops (rounding decides at which span).
//
// Where an extremum of f touches a node (f - node has a double root),
// rounding adds or removes a pair of crossings next to it. Both sides end a
// span at every extremum, so that only cuts the spans next to it
// differently, and the bound adds twice their quadrature error bounds
// (TouchedExtremumError). Before spans ended at extrema, a span holding the
// extremum was integrated whole on one side and in three pieces on the
// other, and single precision disagreed there by up to 0.14.
//
//   vtkRenderingHexRayCastOSMesaTests TestHexahedralKernels
//     [number of cases, default 100000] [random seed]
#include "vtkHexahedralRayIntegration.h"

#include <glm/glm.hpp>

#include "vtkHexahedralRayIntegrationGLSL.h"

#include "HexRayCastOSMesa.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <random>
#include <string>
#include <vector>

namespace hri = vtkHexahedralRayIntegration;
using hexraycast_osmesa::Compile;
using hexraycast_osmesa::Replace;

namespace
{
constexpr int CaseSize = 8;   // a0..a3, length, stop opacity, table offset, table size
constexpr int KindCount = 10; // kinds of segment, k % KindCount: see RunPrecision
const char* KindNames[KindCount] = { "random cubic", "quadratic (c7 = 0)",
  "leading coefficient 1e-9", "constant", "length under 1e-6", "early termination",
  "starts on a node", "extremum at an end", "extremum touching a node (double root)",
  "random cubic" };
constexpr int ResultSize = 8; // r, g, b, opacity; maximum and its s, minimum and its s

const char* ComputeMain = R"(
layout(std430, binding = 0) readonly buffer Nodes { hrc_real nodes[]; };
layout(std430, binding = 1) readonly buffer Cases { hrc_real cases[]; };
layout(std430, binding = 2) writeonly buffer Results { hrc_real results[]; };
uniform int caseCount;
int tableOffset;
int tableSize;
int hrcNodeCount() { return tableSize; }
hrc_real hrcNodeScalar(int i) { return nodes[5 * (tableOffset + i)]; }
hrc_vec3 hrcNodeColor(int i)
{
  int k = 5 * (tableOffset + i);
  return hrc_vec3(nodes[k + 1], nodes[k + 2], nodes[k + 3]);
}
hrc_real hrcNodeExtinction(int i) { return nodes[5 * (tableOffset + i) + 4]; }
//VTK::Kernels
void main()
{
  int id = int(gl_GlobalInvocationID.x);
  if (id >= caseCount)
  {
    return;
  }
  int c = 8 * id;
  hrc_vec4 f = hrc_vec4(cases[c], cases[c + 1], cases[c + 2], cases[c + 3]);
  tableOffset = int(cases[c + 6]);
  tableSize = int(cases[c + 7]);
  hrcRayAccumulator acc;
  acc.Color = hrc_vec3(0.0);
  acc.Opacity = 0.0;
  hrcIsoTrack track;
  track.Value = 0.0;
  track.Band = -1.0;
  track.Surface = -1;
  track.Near = false;
  hrcIntegrateSegment(f, cases[c + 4], cases[c + 5], acc, track);
  results[8 * id] = acc.Color.r;
  results[8 * id + 1] = acc.Color.g;
  results[8 * id + 2] = acc.Color.b;
  results[8 * id + 3] = acc.Opacity;
  hrc_vec2 highest = hrcCubicExtreme(f, cases[c + 4], true);
  hrc_vec2 lowest = hrcCubicExtreme(f, cases[c + 4], false);
  results[8 * id + 4] = highest.x;
  results[8 * id + 5] = highest.y;
  results[8 * id + 6] = lowest.x;
  results[8 * id + 7] = lowest.y;
}
)";

struct Table
{
  int Offset;
  hri::TransferFunctionTable Nodes;
};

// Transfer functions of every kind the kernels must take: few and many
// nodes, a step (two nodes at one scalar), zero extinction, steep ramps.
std::vector<Table> MakeTables(std::mt19937_64& random)
{
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Table> tables;
  int offset = 0;
  for (int t = 0; t < 24; ++t)
  {
    const int count = t < 4 ? 2 + t : (t < 20 ? 2 + static_cast<int>(unit(random) * 40) : 200);
    hri::TransferFunctionTable tf;
    for (int i = 0; i < count; ++i)
    {
      tf.Scalar.push_back(-2.0 + 4.0 * unit(random));
    }
    std::sort(tf.Scalar.begin(), tf.Scalar.end());
    if (t % 5 == 1 && count > 2)
    {
      tf.Scalar[1] = tf.Scalar[2]; // a step
    }
    for (int i = 0; i < count; ++i)
    {
      tf.Color.push_back(hri::dvec3(unit(random), unit(random), unit(random)));
      tf.Extinction.push_back(t % 7 == 3 ? 0.0 : (t % 3 == 0 ? 50.0 : 2.0) * unit(random));
    }
    tables.push_back({ offset, tf });
    offset += count;
  }
  return tables;
}

double RoundTo(double value, bool fp64)
{
  return fp64 ? value : static_cast<double>(static_cast<float>(value));
}

// A storage buffer of `values` rounded to the shader's precision.
template <class Real>
GLuint Buffer(int binding, const std::vector<double>& values)
{
  return hexraycast_osmesa::Buffer(binding, std::vector<Real>(values.begin(), values.end()));
}

// The C++ twin of one case: the segment's colour and opacity, and what its
// bound needs (spans, the optical depth with every term positive, the
// first-order effect of the crossings' rounding where the table steps or the
// ray stops).
struct TwinResult
{
  double Value[4] = { 0.0, 0.0, 0.0, 0.0 };
  int Spans = 0;
  double AbsoluteTau = 0.0;
  double StepError = 0.0;
};

// Where an extremum of f is within rounding of a node (f - node has a
// double root), rounding adds or removes a pair of crossings within
// delta = sqrt(2 r / |f''|) of it, r the rounding of the node. Both sides
// split the segment at the extremum, so the exact integral does not move,
// but the spans on either side, out to delta, are cut differently: each Gauss
// result is within its quadrature error bound (GaussErrorBound) of the exact
// integral, so the result can move by twice those bounds.
double TouchedExtremumError(const hri::Cubic& f, double length,
  const hri::TransferFunctionTable& nodes, const std::vector<double>& breaks,
  const hri::GaussLegendreRule& rule, double u)
{
  double extrema[2];
  const int count = hri::CubicExtrema(f, length, extrema);
  double error = 0.0;
  for (int k = 0; k < count; ++k)
  {
    const double e = extrema[k], fe = hri::EvaluateCubic(f, e);
    const double r = 64.0 * u * (1.0 + std::abs(fe));
    const bool touched = std::any_of(nodes.Scalar.begin(), nodes.Scalar.end(),
      [&](double n) { return std::abs(n - fe) <= r; });
    if (!touched)
    {
      continue;
    }
    const double curvature = std::abs(2.0 * f.z + 6.0 * f.w * e);
    const double delta = curvature > 0.0 ? std::sqrt(2.0 * r / curvature) : length;
    double lo = 0.0, hi = length;
    for (double b : breaks)
    {
      lo = b <= e - delta ? std::max(lo, b) : lo;
      hi = b >= e + delta ? std::min(hi, b) : hi;
    }
    for (const double* side : { &lo, &hi })
    {
      const double a = std::min(*side, e), b = std::max(*side, e);
      if (b > a)
      {
        const hri::SpanOptics o =
          hri::OpticsAt(nodes, hri::EvaluateCubic(f, hri::SpanSample(f, length, a, b)));
        const hri::dvec3 bound = hri::GaussErrorBound(
          hri::ShiftCubic(f, a), o, b - a, static_cast<int>(rule.Nodes.size()));
        error += 2.0 * std::max(bound.x, std::max(bound.y, bound.z));
      }
    }
  }
  return error;
}

TwinResult Twin(const hri::Cubic& f, double length, double stop,
  const hri::TransferFunctionTable& nodes, const hri::GaussLegendreRule& rule, double u)
{
  std::vector<double> breaks;
  hri::SplitSegment(f, length, nodes, breaks);
  hri::RayAccumulator acc;
  TwinResult r;
  bool previous = false;
  hri::SpanOptics before, lastOptics;
  double lastBreak = 0.0;
  for (size_t i = 0; i + 1 < breaks.size() && acc.Alpha() < stop; ++i)
  {
    const double h = breaks[i + 1] - breaks[i];
    if (!(h > 0.0))
    {
      continue;
    }
    const hri::SpanOptics o = hri::OpticsAt(
      nodes, hri::EvaluateCubic(f, hri::SpanSample(f, length, breaks[i], breaks[i + 1])));
    if (previous)
    {
      // The jumps of extinction and colour across this crossing.
      const double v = hri::EvaluateCubic(f, breaks[i]);
      auto sigma = [v](const hri::SpanOptics& x) {
        return x.ExtinctionBase + x.ExtinctionSlope * (v - x.ScalarBase);
      };
      auto color = [v](const hri::SpanOptics& x) {
        return x.ColorBase + x.ColorSlope * (v - x.ScalarBase);
      };
      const hri::dvec3 colorJump = glm::abs(color(o) - color(before));
      const double ds = std::min(h,
        64.0 * u * (1.0 + std::abs(v)) /
          std::max(std::abs(hri::EvaluateCubicDerivative(f, breaks[i])), 64.0 * u));
      r.StepError += ds *
        (std::abs(sigma(o) - sigma(before)) +
          std::max(colorJump.x, std::max(colorJump.y, colorJump.z)) *
            std::max(sigma(o), sigma(before)));
    }
    previous = true;
    before = o;
    lastBreak = breaks[i + 1];
    lastOptics = o;
    const hri::Cubic local = hri::ShiftCubic(f, breaks[i]);
    acc.Add(hri::IntegrateSpanGauss(local, o, h, rule));
    r.AbsoluteTau += h *
      (std::abs(o.ExtinctionBase) +
        std::abs(o.ExtinctionSlope) *
          (std::abs(local.x - o.ScalarBase) + std::abs(local.y) * h / 2 +
            std::abs(local.z) * h * h / 3 + std::abs(local.w) * h * h * h / 4));
    ++r.Spans;
  }
  if (acc.Alpha() >= stop && lastBreak < length)
  {
    // Stopped early at lastBreak: the result moves with that crossing.
    const double v = hri::EvaluateCubic(f, lastBreak);
    const double sigma =
      lastOptics.ExtinctionBase + lastOptics.ExtinctionSlope * (v - lastOptics.ScalarBase);
    const double ds = 64.0 * u * (1.0 + std::abs(v)) /
      std::max(std::abs(hri::EvaluateCubicDerivative(f, lastBreak)), 64.0 * u);
    r.StepError += 2.0 * std::abs(sigma) * std::min(ds, length);
  }
  r.StepError += TouchedExtremumError(f, length, nodes, breaks, rule, u);
  const double value[4] = { acc.Color.r, acc.Color.g, acc.Color.b, acc.Alpha() };
  std::copy(value, value + 4, r.Value);
  return r;
}

// The largest error of the four channels and of error / bound, with
//   |GLSL - C++| <= m u (1 + S) (1 + |tau|) max(1, |value|) + step error.
template <class Real>
void Compare(const Real* got, const TwinResult& twin, double u, double& error, double& ratio)
{
  error = ratio = 0.0;
  for (int i = 0; i < 4; ++i)
  {
    const double e = std::abs(got[i] - twin.Value[i]);
    const double bound = 64.0 * u * (1.0 + twin.Spans) * (1.0 + twin.AbsoluteTau) *
        std::max(1.0, std::abs(twin.Value[i])) +
      twin.StepError;
    error = std::max(error, e);
    ratio = std::max(ratio, std::isfinite(e) ? e / bound : HUGE_VAL);
  }
}

// Whether the GLSL result lies, channel by channel and within the bound,
// between the twin's results for the table's scalars all moved by the
// shader's rounding of them (m u (1 + |scalar|)) up and down, or for the stop
// opacity moved by the rounding of the accumulated opacity: the result of
// some table (or stop) within rounding of the given one.
template <class Real>
bool WithinRoundingOfTheInputs(const Real* got, const hri::Cubic& f, double length, double stop,
  const hri::TransferFunctionTable& nodes, const hri::GaussLegendreRule& rule, double u)
{
  const TwinResult given = Twin(f, length, stop, nodes, rule, u);
  std::vector<TwinResult> nodesMoved, stopMoved;
  for (double sign : { 1.0, -1.0 })
  {
    hri::TransferFunctionTable moved = nodes;
    for (double& x : moved.Scalar)
    {
      x += sign * 64.0 * u * (1.0 + std::abs(x));
    }
    nodesMoved.push_back(Twin(f, length, stop, moved, rule, u));
    stopMoved.push_back(Twin(f, length, stop + sign * 64.0 * u * (1.0 + given.Spans), nodes, rule, u));
  }
  for (const std::vector<TwinResult>* family : { &nodesMoved, &stopMoved })
  {
    bool inside = true;
    for (int i = 0; i < 4 && inside; ++i)
    {
      double lo = given.Value[i], hi = given.Value[i], bound = 0.0;
      for (const TwinResult& r : *family)
      {
        lo = std::min(lo, r.Value[i]);
        hi = std::max(hi, r.Value[i]);
        bound = std::max(bound,
          64.0 * u * (1.0 + r.Spans) * (1.0 + r.AbsoluteTau) * std::max(1.0, std::abs(r.Value[i])) +
            r.StepError);
      }
      inside = got[i] >= lo - bound && got[i] <= hi + bound;
    }
    if (inside)
    {
      return true;
    }
  }
  return false;
}

// Runs every case through the GLSL kernel in one precision and checks it.
template <class Real>
int RunPrecision(bool fp64, int gaussPoints, int caseCount, std::mt19937_64& random)
{
  std::string source = hexraycast_osmesa::ComputeHeader(fp64);
  source += hri::GaussLegendreGLSL(gaussPoints, fp64);
  source += hri::SharedConstantsGLSL();
  std::string main = ComputeMain;
  Replace(main, "//VTK::Kernels", vtkHexahedralRayIntegrationGLSL);
  source += main;
  const GLuint program = Compile(source);
  if (!program)
  {
    return 1;
  }

  // The tables and cases, rounded to the shader's precision for both sides.
  std::vector<Table> tables = MakeTables(random);
  std::vector<double> nodes;
  for (Table& table : tables)
  {
    hri::TransferFunctionTable& tf = table.Nodes;
    for (int i = 0; i < tf.Size(); ++i)
    {
      tf.Scalar[i] = RoundTo(tf.Scalar[i], fp64);
      for (int c = 0; c < 3; ++c)
      {
        tf.Color[i][c] = RoundTo(tf.Color[i][c], fp64);
      }
      tf.Extinction[i] = RoundTo(tf.Extinction[i], fp64);
      nodes.insert(nodes.end(),
        { tf.Scalar[i], tf.Color[i].r, tf.Color[i].g, tf.Color[i].b, tf.Extinction[i] });
    }
  }
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> cases(CaseSize * static_cast<size_t>(caseCount));
  for (int k = 0; k < caseCount; ++k)
  {
    double* c = cases.data() + CaseSize * k;
    const int kind = k % KindCount;
    for (int i = 0; i < 4; ++i)
    {
      c[i] = (4.0 * unit(random) - 2.0) / (i + 1);
    }
    if (kind == 1)
    {
      c[3] = 0.0; // a quadratic
    }
    else if (kind == 2)
    {
      c[3] = 1e-9 * c[3]; // a cubic that nearly degenerates
    }
    else if (kind == 3)
    {
      c[1] = c[2] = c[3] = 0.0; // constant
    }
    c[4] = kind == 4 ? 1e-6 * unit(random) : 3.0 * unit(random); // length
    c[5] = kind == 5 ? 0.5 : 2.0;                                   // early termination
    const Table& table = tables[static_cast<size_t>(unit(random) * tables.size()) % tables.size()];
    if (kind == 6)
    {
      c[0] = table.Nodes.Scalar[0]; // starts exactly on a node
    }
    else if (kind == 7)
    {
      // An extremum exactly at the segment's start or its end.
      c[1] = k % 20 < 10 ? 0.0 : -(2.0 * c[2] * c[4] + 3.0 * c[3] * c[4] * c[4]);
    }
    else if (kind == 8)
    {
      // f - node has a double root inside: the extremum at s = L / 2 touches
      // a node.
      const double s0 = 0.5 * c[4];
      c[1] = -(2.0 * c[2] * s0 + 3.0 * c[3] * s0 * s0);
      const double node = table.Nodes.Scalar[table.Nodes.Size() / 2];
      c[0] = node - (c[1] * s0 + c[2] * s0 * s0 + c[3] * s0 * s0 * s0);
    }
    c[6] = table.Offset;
    c[7] = table.Nodes.Size();
    for (int i = 0; i < 6; ++i)
    {
      c[i] = RoundTo(c[i], fp64);
    }
  }

  const GLuint nodeBuffer = Buffer<Real>(0, nodes);
  const GLuint caseBuffer = Buffer<Real>(1, cases);
  const GLuint resultBuffer =
    Buffer<Real>(2, std::vector<double>(ResultSize * static_cast<size_t>(caseCount), 0.0));
  glUseProgram(program);
  glUniform1i(glGetUniformLocation(program, "caseCount"), caseCount);
  glDispatchCompute((caseCount + 63) / 64, 1, 1);
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  std::vector<Real> results(ResultSize * static_cast<size_t>(caseCount));
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, resultBuffer);
  glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, results.size() * sizeof(Real), results.data());
  glDeleteBuffers(1, &nodeBuffer);
  glDeleteBuffers(1, &caseBuffer);
  glDeleteBuffers(1, &resultBuffer);
  glDeleteProgram(program);

  // The C++ twin on the same inputs; a case over its bound is accepted only
  // if it lies between the twin's results for the table's scalars, or the
  // stop opacity, moved within the shader's rounding (backward error): there
  // rounding decides which piece of the table a span reads (an extremum that
  // touches a node) or at which span the ray stops.
  const hri::GaussLegendreRule rule = hri::MakeGaussLegendreRule(gaussPoints);
  const double u = fp64 ? std::ldexp(1.0, -53) : std::ldexp(1.0, -24);
  int failures = 0, decided = 0;
  double worstRatio = 0.0, worstError = 0.0;
  double kindError[KindCount] = {}, kindRatio[KindCount] = {};
  int kindDecided[KindCount] = {};
  for (int k = 0; k < caseCount; ++k)
  {
    const double* c = cases.data() + CaseSize * k;
    const hri::Cubic f(c[0], c[1], c[2], c[3]);
    const Table* table = nullptr;
    for (const Table& t : tables)
    {
      table = t.Offset == static_cast<int>(c[6]) ? &t : table;
    }
    const Real* got = results.data() + ResultSize * k;
    const TwinResult twin = Twin(f, c[4], c[5], table->Nodes, rule, u);
    double error = 0.0, ratio = 0.0;
    Compare(got, twin, u, error, ratio);
    worstError = std::max(worstError, error);
    const int kind = k % KindCount;
    kindError[kind] = std::max(kindError[kind], error);
    if (ratio <= 1.0)
    {
      worstRatio = std::max(worstRatio, ratio);
      kindRatio[kind] = std::max(kindRatio[kind], ratio);
      continue;
    }
    if (WithinRoundingOfTheInputs(got, f, c[4], c[5], table->Nodes, rule, u))
    {
      ++decided;
      ++kindDecided[kind];
      continue;
    }
    kindRatio[kind] = std::max(kindRatio[kind], ratio);
    worstRatio = std::max(worstRatio, ratio);
    if (failures++ < 5)
    {
      std::cerr << (fp64 ? "fp64" : "fp32") << " case " << k << ": GLSL " << got[0] << " "
                << got[1] << " " << got[2] << " " << got[3] << ", C++ " << twin.Value[0] << " "
                << twin.Value[1] << " " << twin.Value[2] << " " << twin.Value[3] << " ("
                << twin.Spans << " spans), error / bound " << ratio << std::endl;

    }
  }
  // The projections' extremes (the same for every Gauss rule: checked once).
  int extremeFailures = 0;
  double extremeRatio = 0.0;
  for (int k = 0; gaussPoints == 1 && k < caseCount; ++k)
  {
    const double* c = cases.data() + CaseSize * k;
    const hri::Cubic f(c[0], c[1], c[2], c[3]);
    const double length = c[4];
    const double bound = 64.0 * u *
      (std::abs(c[0]) + std::abs(c[1]) * length + std::abs(c[2]) * length * length +
        std::abs(c[3]) * length * length * length);
    const Real* got = results.data() + ResultSize * k;
    for (int m = 0; m < 2; ++m)
    {
      const hri::SegmentExtreme twin = hri::CubicExtreme(f, length, m == 0);
      const double value = got[4 + 2 * m], at = got[5 + 2 * m];
      const double ratio = std::max(std::abs(value - twin.Value),
                             std::abs(hri::EvaluateCubic(f, at) - value)) /
        std::max(bound, 1e-300);
      extremeRatio = std::max(extremeRatio, ratio);
      if (ratio > 1.0 || !(at >= 0.0 && at <= length) || !std::isfinite(value))
      {
        if (extremeFailures++ < 5)
        {
          std::cerr << (fp64 ? "fp64" : "fp32") << " case " << k << ": "
                    << (m == 0 ? "maximum" : "minimum") << " GLSL " << value << " at " << at
                    << ", C++ " << twin.Value << " at " << twin.S << ", error / bound " << ratio
                    << std::endl;
        }
      }
    }
  }
  if (gaussPoints == 1)
  {
    std::cout << (fp64 ? "double" : "single") << " precision, " << caseCount
              << " segments, extremes (projections): largest error / bound " << extremeRatio
              << ", " << extremeFailures << " over" << std::endl;
  }
  failures += extremeFailures;
  std::cout << (fp64 ? "double" : "single") << " precision, " << gaussPoints
            << " Gauss points, " << caseCount << " segments: largest error " << worstError
            << ", largest error / bound " << worstRatio << ", " << decided
            << " decided by rounding, " << failures << " over" << std::endl;
  std::cout << "  | kind | precision | Gauss points | largest error | largest error / bound | "
               "decided by rounding |"
            << std::endl;
  for (int kind = 0; kind + 1 < KindCount; ++kind)
  {
    std::cout << "  | " << KindNames[kind] << " | " << (fp64 ? "fp64" : "fp32") << " | "
              << gaussPoints << " | " << kindError[kind] << " | " << kindRatio[kind] << " | "
              << kindDecided[kind] << " |" << std::endl;
  }
  return failures == 0 ? 0 : 1;
}
} // namespace

int TestHexahedralKernels(int argc, char* argv[])
{
  const int caseCount = argc > 1 ? std::max(1, std::atoi(argv[1])) : 100000;
  return hexraycast_osmesa::RunMain("kernel", [&] {
    std::mt19937_64 random(argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 20261213);
    int failed = 0;
    for (int n : { 1, 3, 5 })
    {
      failed += RunPrecision<float>(false, n, caseCount, random);
      failed += RunPrecision<double>(true, n, caseCount, random);
    }
    return failed;
  });
}
