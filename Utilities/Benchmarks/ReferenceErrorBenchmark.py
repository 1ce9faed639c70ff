#!/usr/bin/env python3
"""Error of the GAUSS mode (the method the GPU runs) against the ADAPTIVE mode
(the ground truth), on whole images of a mesh, for 1 to 5 Gauss points, in the
local frame and in the original method's global frame.

    VTK_SMP_BACKEND_IN_USE=STDThread /usr/bin/python3 \\
        Utilities/Benchmarks/ReferenceErrorBenchmark.py [--mesh bluntfin] [--size 256]

Prints a Markdown table: frame time of the CPU reference (packing excluded),
RGB RMSE and maximum, alpha RMSE, over all pixels, in double precision.
"""

import argparse
import os
import sys
import time

import numpy as np

import hexraycast
from hexraycast import scenes
from hexraycast.numpy_support import image_to_rgba
from vtkmodules.vtkCommonDataModel import vtkImageData
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Testing", "Python"))
import shared_data  # noqa: E402  (the sample meshes, with the tests)


def load(name):
    if name == "hexa":
        return shared_data.load_hexa()
    return shared_data.load_plot3d(name)


def render(mapper, volume, camera, size):
    image = vtkImageData()
    start = time.perf_counter()
    mapper.RenderImage(volume, camera, size, size, image)
    return time.perf_counter() - start, image_to_rgba(image).astype(np.float64)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", default="bluntfin", choices=["bluntfin", "comb", "hexa"])
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--tolerance", type=float, default=1e-10)
    parser.add_argument("--unit-distance", type=float, default=0.02,
                        help="scalar opacity unit distance, as a fraction of the x extent")
    args = parser.parse_args()

    grid = load(args.mesh)
    bounds = grid.GetBounds()
    volume = scenes.vtkVolume()
    volume.SetProperty(scenes.make_property(
        grid.GetPointData().GetScalars().GetRange(), args.unit_distance * (bounds[1] - bounds[0])))
    camera = scenes.make_camera(bounds, azimuth=40.0, elevation=25.0, zoom=1.2)

    exact = hexraycast.vtkHexahedralReferenceMapper()
    exact.SetInputData(grid)
    exact.SetIntegrationModeToAdaptive()
    exact.SetTolerance(args.tolerance)
    exact.UpdateMesh()
    exact_time, truth = render(exact, volume, camera, args.size)
    covered = (truth[..., 3] > 0).mean()
    print(f"{args.mesh}, {args.size}x{args.size}, {grid.GetNumberOfCells()} cells, "
          f"{covered:.0%} of pixels covered; adaptive reference ({args.tolerance:g}): "
          f"{exact_time:.2f} s")
    print()
    print("| frame | Gauss points | early termination | time s | RGB RMSE | RGB max | alpha RMSE |")
    print("|---|---|---|---|---|---|---|")
    for frame, frame_name in ((hexraycast.vtkHexahedralMesh.LOCAL_FRAME, "local"),
                              (hexraycast.vtkHexahedralMesh.GLOBAL_FRAME, "global (original)")):
        mapper = hexraycast.vtkHexahedralReferenceMapper()
        mapper.SetInputData(grid)
        mapper.GetMesh().SetCoefficientFrame(frame)
        mapper.UpdateMesh()  # packing is not part of the frame time
        for stop in (1.0, 0.99):
            for n in range(1, 6):
                mapper.SetNumberOfGaussPoints(n)
                mapper.SetEarlyTerminationOpacity(stop)
                seconds, image = render(mapper, volume, camera, args.size)
                rgb = image[..., :3] - truth[..., :3]
                alpha = image[..., 3] - truth[..., 3]
                print(f"| {frame_name} | {n} | {'off' if stop >= 1 else stop} | {seconds:.2f} | "
                      f"{np.sqrt(np.mean(rgb ** 2)):.2e} | {np.abs(rgb).max():.2e} | "
                      f"{np.sqrt(np.mean(alpha ** 2)):.2e} |")


if __name__ == "__main__":
    main()
