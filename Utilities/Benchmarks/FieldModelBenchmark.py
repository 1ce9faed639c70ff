#!/usr/bin/env python3
"""The two field models side by side: how far the fitted field's image is
from VTK's interpolation, and what the isoparametric model costs.

For each case, the CPU path's images (vtkHexahedralReferenceMapper, the
benchmark's camera and transfer function, early termination off):

- the ground truth of each model (ADAPTIVE, double precision; the
  isoparametric one's field held within 1e-12 of the range);
- the mapper's settings as created (single precision, 3 Gauss points) in
  each model: median frame time of 3 after the first, and its RGB RMSE
  against each ground truth.

The isoparametric ground truth is the emission-absorption integral of VTK's
own interpolation (test_field_model.py checks it against a brute-force
integral of vtkProbeFilter's values), so "against VTK" is the RMSE against
it.

    /usr/bin/python3 Utilities/Benchmarks/FieldModelBenchmark.py [--size 128] [--output FILE]
"""

import argparse
import os
import statistics
import subprocess
import sys
import time

import numpy as np

import hexraycast
from hexraycast import scenes
from hexraycast.numpy_support import image_to_rgba
from vtkmodules.vtkCommonDataModel import vtkImageData
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Testing", "Python"))
import shared_data  # noqa: E402  (the sample meshes, with the tests)
from report import print_and_write  # noqa: E402

CASES = ["lattice:0", "lattice:0.1", "lattice:0.25", "mixed:0.25", "hexa", "notch", "can", "disk", "bluntfin",
         "structgrid", "comb"]


def load(case):
    kind, _, jitter = case.partition(":")
    if kind in ("lattice", "mixed"):
        source = hexraycast.vtkHexahedralLatticeSource()
        source.SetDimensions(16, 16, 16)
        source.SetJitter(float(jitter))
        source.SetMixedCells(kind == "mixed")
        source.Update()
        return source.GetOutput(), f"{kind} 16^3, jitter {float(jitter):g} of a cell"
    return shared_data.load(case), case


def render(grid, volume, camera, size, model, exact, tolerance=None):
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    mapper.SetFieldModel(model)
    if tolerance is not None:
        mapper.SetFieldTolerance(tolerance)
    mapper.SetEarlyTerminationOpacity(1.0)
    if exact:
        mapper.SetUseDoublePrecision(True)
        mapper.SetIntegrationModeToAdaptive()
    times = []
    for _ in range(1 if exact else 4):
        image = vtkImageData()
        start = time.perf_counter()
        mapper.RenderImage(volume, camera, size, size, image)
        times.append(time.perf_counter() - start)
    median = times[0] if exact else statistics.median(times[1:])
    return image_to_rgba(image)[..., :3].astype(np.float64), median, mapper


def rmse(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument("--cases", nargs="*", default=CASES)
    parser.add_argument("--output", default=None)
    parser.add_argument("--tolerance", type=float, default=None,
                        help="the isoparametric mapper's FieldTolerance (default: as created)")
    args = parser.parse_args()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    lines = [f"Field models at {args.size}x{args.size}, commit {commit}, {os.cpu_count()} cores, CPU path "
             "(`Utilities/Benchmarks/FieldModelBenchmark.py`). RGB RMSE of float images; *fitted* and "
             "*isoparametric* are the mapper's settings as created (fp32, 3 Gauss points) in each model"
             + (f", the isoparametric one's FieldTolerance {args.tolerance:g}" if args.tolerance else "") + ".", "",
             "| case | cells | cells where the models differ (by over half the tolerance) | "
             "fitted truth against VTK's | fitted: s | "
             "fitted against VTK's | isoparametric: s | isoparametric against VTK's | time ratio |",
             "|---|---|---|---|---|---|---|---|---|"]
    for case in args.cases:
        grid, title = load(case)
        volume = scenes.data_volume(grid)
        camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
        fitted_truth, _, mapper = render(grid, volume, camera, args.size, 0, True)
        vtk_truth, truth_time, _ = render(grid, volume, camera, args.size, 1, True)
        fitted, fitted_time, _ = render(grid, volume, camera, args.size, 0, False)
        iso, iso_time, iso_mapper = render(grid, volume, camera, args.size, 1, False, args.tolerance)
        mesh = mapper.GetMesh()
        low, high = mesh.GetScalarRange()
        beyond = mesh.GetNumberOfCellsWhereModelsDiffer(0.5 * iso_mapper.GetFieldTolerance() * (high - low))
        lines.append(f"| {title} | {mesh.GetNumberOfCells():,} | {mesh.GetNumberOfIsoparametricCells():,} "
                     f"({beyond:,}) | "
                     f"{rmse(fitted_truth, vtk_truth):.1e} | {fitted_time:.3f} | {rmse(fitted, vtk_truth):.1e} | "
                     f"{iso_time:.3f} | {rmse(iso, vtk_truth):.1e} | {iso_time / fitted_time:.1f}x |")
        print(lines[-1], f"(isoparametric truth {truth_time:.1f} s)", flush=True)
    print_and_write(lines, args.output)


if __name__ == "__main__":
    main()
