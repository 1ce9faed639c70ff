// SPDX-License-Identifier: BSD-3-Clause
// The isoparametric field model's GLSL cell functions against their C++
// twin (vtkHexahedralIsoparametric.h), in an OSMesa compute shader.
//
// Random twisted hexahedra, wedges and pyramids (a jittered unit cube, its
// edges or top collapsed as the packing lays those cells out, 100 away from
// the origin), a random parametric point u* inside each (within [0.1, 0.9]
// along each direction, away from a pyramid's apex) and its position x: the
// shader's hrcIsoInvert from the centre against Cell::Invert, then
// hrcIsoSample (the value and the slope along a random direction) at its u
// against Cell::Sample at the C++'s, and hrcFaceBeyond against FaceBeyond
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
constexpr int CaseSize = 24 + 8 + 3 + 3 + 3 + 3; // points, values, upper, x, direction, outside
constexpr int ResultSize = 7;                   // converged, u, value, slope, face beyond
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
hrc_real hrcEvaluateCubic(hrc_vec4 c, hrc_real s) { return c.x; }
hrc_real hrcEvaluateCubicDerivative(hrc_vec4 c, hrc_real s) { return c.y; }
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
  bool converged = hrcIsoInvert(cell, hrcCaseVector(c, 35), u);
  hrc_vec2 field = hrcIsoSample(cell, u, hrcCaseVector(c, 38));
  int r = )" + std::to_string(ResultSize) + R"( * id;
  results[r] = converged ? 1.0 : 0.0;
  results[r + 1] = u.x;
  results[r + 2] = u.y;
  results[r + 3] = u.z;
  results[r + 4] = field.x;
  results[r + 5] = field.y;
  results[r + 6] = hrc_real(hrcFaceBeyond(hrcCaseVector(c, 41)));
}
)";
}

struct Case
{
  int Kind = 0;
  iso::Cell Cell;
  dvec3 X, Direction, Outside;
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
  c.Outside = dvec3(around(random), around(random), around(random));
  for (int i = 0; i < 3; ++i)
  {
    c.X[i] = round(c.X[i]);
    c.Direction[i] = round(d[i]);
    c.Outside[i] = round(c.Outside[i]);
  }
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
  hexraycast_osmesa::Replace(main, "//VTK::Isoparametric", vtkHexahedralIsoparametricGLSL);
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
  const double tol = std::max(1e-13, m * e);
  int failed = 0;
  for (int kind = 0; kind < 3; ++kind)
  {
    int cells = 0, unconverged = 0, cppUnconverged = 0, ties = 0, faceMismatches = 0;
    double worstU = 0.0, worstValue = 0.0, worstSlope = 0.0; // as shares of their bounds
    for (int k = 0; k < count; ++k)
    {
      const Case& c = cases[k];
      if (c.Kind != kind)
      {
        continue;
      }
      ++cells;
      const Real* r = results.data() + static_cast<size_t>(ResultSize) * k;
      dvec3 u(0.5);
      const bool converged = c.Cell.Invert(c.X, u);
      cppUnconverged += converged ? 0 : 1;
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
    }
    const bool ok = cells > 0 && unconverged == 0 && faceMismatches == 0 && worstU <= 1.0 &&
      worstValue <= 1.0 && worstSlope <= 1.0 && cppUnconverged < cells / 100 + 1;
    failed += ok ? 0 : 1;
    std::cout << "| " << KindNames[kind] << " | " << name << " | " << cells << " | "
              << cppUnconverged << " | " << unconverged << " | " << worstU << " | " << worstValue
              << " | " << worstSlope << " | " << faceMismatches << " (" << ties << " ties) | "
              << (ok ? "ok" : "FAILED") << " |" << std::endl;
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
  const double e = std::numeric_limits<double>::epsilon(), m = 64.0, tol = 1e-13;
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
                 "did | worst u / bound | worst value / bound | worst slope / bound | face beyond "
                 "differs | |"
              << std::endl;
    int failed = RunPrecision<float>(count);
    failed += RunPrecision<double>(count);
    failed += CheckPatchCrossings(count);
    return failed;
  });
}
