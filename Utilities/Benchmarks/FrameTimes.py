#!/usr/bin/env python3
"""The default mapper's frame times on one mesh: the fastest and the median
of many frames, and the CPU path's cost per cell step; small enough to run
two builds against each other in turn (each build's library first on
LD_LIBRARY_PATH) and to profile (perf record).

    VTK_SMP_MAX_THREADS=1 /usr/bin/python3 Utilities/Benchmarks/FrameTimes.py \\
        [--mesh bluntfin] [--size 256] [--frames 15] [--transparent] [--isoparametric]

Needs an X display (or Xvfb). The camera and transfer function are
MapperBenchmark.py's; 2 Gauss points. Besides the shared meshes, --mesh takes
FieldModelBenchmark.py's lattices (lattice:0.25, mixed:0.25: 16^3, jittered
by that fraction of a cell).
"""

import argparse
import os
import statistics
import sys

import hexraycast
from hexraycast import scenes
from vtkmodules.vtkRenderingCore import vtkVolume
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Testing", "Python"))
from report import make_transparent, path_name  # noqa: E402
from FieldModelBenchmark import load  # noqa: E402  (the sample meshes and the jittered lattices)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", default="bluntfin", help="a shared mesh (shared_data.load) or lattice:J, mixed:J")
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--frames", type=int, default=15)
    parser.add_argument("--transparent", action="store_true",
                        help="no extinction anywhere: every cell is crossed without integrating, so "
                             "the frame is the walk's and the boundary searches' cost alone")
    parser.add_argument("--isoparametric", action="store_true",
                        help="the field VTK interpolates (SetFieldModelToIsoparametric)")
    args = parser.parse_args()
    grid, _ = load(args.mesh)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    window, renderer = scenes.offscreen_window(None, camera, args.size, args.size)
    mapper = hexraycast.vtkHexahedralRayCastMapper()
    mapper.SetInputData(grid)
    mapper.SetNumberOfGaussPoints(2)
    if args.isoparametric:
        mapper.SetFieldModelToIsoparametric()
    volume = vtkVolume()
    volume.SetProperty(scenes.data_volume(grid).GetProperty())
    if args.transparent:
        make_transparent(volume.GetProperty(), grid)
    volume.SetMapper(mapper)
    renderer.AddVolume(volume)
    window.Render()  # packing, uploads, shaders
    times = [scenes.timed_render(window) for _ in range(args.frames)]
    steps = mapper.GetLastNumberOfCellSteps()
    threads = int(os.environ.get("VTK_SMP_MAX_THREADS", os.cpu_count()))
    path = path_name(mapper)
    options = (", transparent" if args.transparent else "") + (", isoparametric" if args.isoparametric else "")
    line = (f"{args.mesh} {args.size}^2{options}, {path} path: fastest {min(times):.4f} s, "
            f"median {statistics.median(times):.4f} s of {args.frames}")
    if steps:
        line += (f"; {steps} cell steps, {statistics.median(times) * threads / steps * 1e9:.0f} ns "
                 f"per step per core ({threads} thread{'s' if threads > 1 else ''})")
    print(line)


if __name__ == "__main__":
    main()
