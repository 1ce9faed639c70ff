// SPDX-License-Identifier: BSD-3-Clause
// The GAUSS mode (the method the GPU runs) against the ADAPTIVE mode (the
// ground truth) on random rays through real meshes, for 1 to 5 Gauss points.
// Every ray's difference must stay under the a priori bound of Gauss-Legendre
// quadrature (ComputeGaussErrorBound) plus the adaptive tolerance.
#include "HexRayCastTestUtilities.h"

#include "vtkHexahedralMesh.h"
#include "vtkHexahedralReferenceMapper.h"
#include "vtkMinimalStandardRandomSequence.h"

#include <algorithm>
#include <vector>

using namespace hexraycast_test;

namespace
{
void CompareModes(vtkUnstructuredGrid* grid, const char* name, int rays)
{
  double gridBounds[6];
  grid->GetBounds(gridBounds);
  vtkSmartPointer<vtkVolume> volume = RampVolume(grid, 0.1 * (gridBounds[1] - gridBounds[0]));
  vtkNew<vtkHexahedralReferenceMapper> exact, gauss;
  exact->SetInputData(grid);
  exact->SetIntegrationModeToAdaptive();
  exact->SetTolerance(1e-11);
  gauss->SetInputData(grid);
  gauss->SetEarlyTerminationOpacity(1.0);
  double bounds[6], centre[3], radius = 0.0;
  grid->GetBounds(bounds);
  for (int i = 0; i < 3; ++i)
  {
    centre[i] = 0.5 * (bounds[2 * i] + bounds[2 * i + 1]);
    radius += 0.25 * (bounds[2 * i + 1] - bounds[2 * i]) * (bounds[2 * i + 1] - bounds[2 * i]);
  }
  radius = std::sqrt(radius);

  vtkNew<vtkMinimalStandardRandomSequence> random;
  random->SetSeed(12345);
  struct RaySample
  {
    double Origin[3], Direction[3], Exact[4];
  };
  std::vector<RaySample> samples;
  int hits = 0;
  for (int r = 0; r < rays; ++r)
  {
    RaySample s;
    double norm = 0.0, target[3];
    for (int i = 0; i < 3; ++i)
    {
      s.Origin[i] = 2.0 * random->GetNextValue() - 1.0;
      norm += s.Origin[i] * s.Origin[i];
      target[i] = bounds[2 * i] + (bounds[2 * i + 1] - bounds[2 * i]) * random->GetNextValue();
    }
    norm = std::sqrt(norm);
    for (int i = 0; i < 3; ++i)
    {
      s.Origin[i] = centre[i] + 1.5 * radius * s.Origin[i] / norm;
      s.Direction[i] = target[i] - s.Origin[i];
    }
    exact->IntegrateRay(volume, s.Origin, s.Direction, 0.0, 4.0 * radius, s.Exact);
    hits += s.Exact[3] > 1e-3 ? 1 : 0;
    samples.push_back(s);
  }
  HRC_CHECK(hits > rays / 2, name << ": only " << hits << " of " << rays << " rays see the volume");

  double previousMax = 1.0;
  for (int n = 1; n <= 5; ++n)
  {
    gauss->SetNumberOfGaussPoints(n);
    double maxError = 0.0, sumSquares = 0.0, maxBound = 0.0, worstRatio = 0.0;
    int violations = 0;
    for (const RaySample& s : samples)
    {
      double rgba[4];
      gauss->IntegrateRay(volume, s.Origin, s.Direction, 0.0, 4.0 * radius, rgba);
      const double bound =
        gauss->ComputeGaussErrorBound(volume, s.Origin, s.Direction, 0.0, 4.0 * radius);
      double error = 0.0;
      for (int i = 0; i < 3; ++i)
      {
        error = std::max(error, std::abs(rgba[i] - s.Exact[i]));
        sumSquares += (rgba[i] - s.Exact[i]) * (rgba[i] - s.Exact[i]);
      }
      // Gauss and adaptive share the exact optical depth: alpha agrees to rounding.
      HRC_CHECK(std::abs(rgba[3] - s.Exact[3]) < 1e-12, name << ": alpha differs");
      violations += error > bound + 2e-11 ? 1 : 0;
      maxError = std::max(maxError, error);
      maxBound = std::max(maxBound, bound);
      worstRatio = std::max(worstRatio, error / (bound + 2e-11));
    }
    std::cout << name << ", " << n << " Gauss points: max error " << maxError << ", RMS "
              << std::sqrt(sumSquares / (3.0 * samples.size())) << ", max bound " << maxBound
              << ", largest error/bound " << worstRatio << std::endl;
    HRC_CHECK(violations == 0, name << ", n = " << n << ": " << violations << " rays over the bound");
    HRC_CHECK(n == 1 || maxError < previousMax || maxError < 1e-12,
      name << ": the error did not shrink from " << n - 1 << " to " << n << " points");
    previousMax = maxError;
  }
}
} // namespace

int TestHexahedralReferenceData(int argc, char* argv[])
{
  CompareModes(ReadHexa(argc, argv), "hexa.vtk", 150);
  CompareModes(ReadPlot3D(argc, argv, "bluntfin"), "blunt fin", 150);
  return Result("TestHexahedralReferenceData");
}
