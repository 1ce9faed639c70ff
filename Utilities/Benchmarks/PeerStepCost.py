#!/usr/bin/env python3
"""What projected tetrahedra spend per cell a pixel crosses, next to this
mapper's cell step: the default mapper's frame and counted cell steps on the
mesh, the same on vtkDataSetTriangleFilter's tetrahedra (so that its steps
count the tetrahedra the rays cross), and vtkProjectedTetrahedraMapper's frame
on those tetrahedra, per counted tetrahedron and per counted cell step.

    /usr/bin/python3 Utilities/Benchmarks/PeerStepCost.py [--mesh hexa] [--sizes 512 1024] [--frames 3]

Needs an X display (or Xvfb). The camera and transfer function are
MapperBenchmark.py's; 2 Gauss points; medians of the frames after the first;
per core = frame x the machine's cores / steps.
"""

import argparse
import os
import statistics
import sys

import hexraycast
from hexraycast import scenes
from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter
from vtkmodules.vtkRenderingCore import vtkVolume
from vtkmodules.vtkRenderingVolume import vtkProjectedTetrahedraMapper
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Testing", "Python"))
from FieldModelBenchmark import load  # noqa: E402  (the sample meshes and the lattices)


def median_frame(window, renderer, prop, mapper, data, frames):
    """The median frame after the first of `mapper` drawing `data`."""
    mapper.SetInputData(data)
    volume = vtkVolume()
    volume.SetProperty(prop)
    volume.SetMapper(mapper)
    renderer.AddVolume(volume)
    window.Render()
    median = statistics.median(scenes.timed_render(window) for _ in range(frames))
    renderer.RemoveAllViewProps()
    return median


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", default="hexa", help="a shared mesh (shared_data.load) or lattice:J, mixed:J")
    parser.add_argument("--sizes", type=int, nargs="*", default=[512, 1024])
    parser.add_argument("--frames", type=int, default=3)
    args = parser.parse_args()
    grid, _ = load(args.mesh)
    tets = vtkDataSetTriangleFilter()
    tets.SetInputData(grid)
    tets.Update()
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    prop = scenes.data_volume(grid).GetProperty()
    cores = os.cpu_count()
    print(f"| mesh | size | cells | this mapper s | steps | ns/step | on the tetrahedra s | tetrahedron steps "
          f"| ns/step | tetrahedra a cell step | projected tetrahedra s | ns per tetrahedron crossed "
          f"| ns per cell step |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    window, renderer = scenes.offscreen_window(None, camera, args.sizes[0], args.sizes[0])
    for size in args.sizes:  # one window, resized (VTK 9.2 and many windows in one process: README)
        window.SetSize(size, size)
        counted = []
        for data in (grid, tets.GetOutput()):
            mapper = hexraycast.vtkHexahedralRayCastMapper()
            mapper.SetNumberOfGaussPoints(2)
            t = median_frame(window, renderer, prop, mapper, data, args.frames)
            counted.append((t, mapper.GetLastNumberOfCellSteps()))
        pt = median_frame(window, renderer, prop, vtkProjectedTetrahedraMapper(), tets.GetOutput(), args.frames)
        (t_hex, s_hex), (t_tet, s_tet) = counted
        print(f"| {args.mesh} | {size} | {grid.GetNumberOfCells():,} | {t_hex:.3f} | {s_hex:,} | "
              f"{t_hex * cores / s_hex * 1e9:.0f} | {t_tet:.3f} | {s_tet:,} | {t_tet * cores / s_tet * 1e9:.0f} | "
              f"{s_tet / s_hex:.2f} | {pt:.3f} | {pt * cores / s_tet * 1e9:.1f} | {pt * cores / s_hex * 1e9:.1f} |",
              flush=True)


if __name__ == "__main__":
    main()
