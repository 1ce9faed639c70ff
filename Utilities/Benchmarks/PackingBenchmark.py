#!/usr/bin/env python3
"""Packing time and size of the packed mesh, on synthetic lattices and the shared meshes.

    /usr/bin/python3 Utilities/Benchmarks/PackingBenchmark.py [--sizes 20 50 100] [--repeat 3] [--single]

Packs in double precision (the mesh's default), or with --single in single
precision, what the mappers pack by default. Prints one row per mesh: cells,
median packing time, time per million cells,
GPU bytes per cell in single and double precision and the boundary's share of
them (vtkHexahedralMeshBuffers), faces per cell, worst local-frame condition
number.
"""

import argparse
import os
import statistics
import sys
import time

import hexraycast
from hexraycast import scenes
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Testing", "Python"))
import shared_data  # noqa: E402  (the sample meshes, with the tests)


def lattice(n):
    source = hexraycast.vtkHexahedralLatticeSource()
    source.SetDimensions(n, n, n)
    source.Update()
    return source.GetOutput()


def measure(name, grid, repeat, single):
    times = []
    mesh = None
    for _ in range(repeat):
        mesh = hexraycast.vtkHexahedralMesh()  # a new one: no cached packing
        mesh.SetUseDoublePrecision(not single)
        start = time.perf_counter()
        mesh.Update(grid, grid.GetPointData().GetScalars(), 0)
        times.append(time.perf_counter() - start)
    median = statistics.median(times)
    cells = mesh.GetNumberOfCells()
    layout = hexraycast.vtkHexahedralMeshBuffers
    print(f"| {name} | {cells} | {median:.3f} | {median / cells * 1e6:.2f} | "
          f"{layout.GetBytesPerCell(mesh, False):.1f} | {layout.GetBytesPerCell(mesh, True):.1f} | "
          f"{layout.GetBoundaryBytesPerCell(mesh):.1f} | {mesh.GetNumberOfFaces() / cells:.2f} | "
          f"{mesh.GetWorstConditionNumber():.3g} |", flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="*", default=[20, 50, 100])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--no-data", action="store_true", help="skip the shared meshes")
    parser.add_argument("--single", action="store_true", help="pack in single precision")
    args = parser.parse_args()
    print("| mesh | cells | packing s (median) | s per million cells | GPU B/cell fp32 "
          "| fp64 | of which boundary | faces/cell | worst condition |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in args.sizes:
        measure(f"lattice {n}^3", lattice(n), args.repeat, args.single)
    if not args.no_data:
        for label, name in (("hexa.vtk", "hexa"), ("blunt fin", "bluntfin"), ("combustor", "comb"),
                            ("SampleStructGrid", "structgrid"), ("disk_out_ref.ex2", "disk"),
                            ("can.vtu", "can"), ("notch_stress.vtk", "notch")):
            measure(label, shared_data.load(name), args.repeat, args.single)


if __name__ == "__main__":
    main()
