#!/usr/bin/env python3
"""The GPU path against the exact image on rays across many cells: a 4 x 4 x
N lattice column seen end on, for each N, in both precisions.

    /usr/bin/python3 Utilities/Benchmarks/LongRayBenchmark.py [--cells 100 500 600 800]

Prints each precision's largest difference from the exact image (the
reference mapper in double precision, 2 Gauss points like the GPU), its
depth-peeling passes and truncated rays. On llvmpipe a pass walks at most 256
cells of a ray and the next goes on from there (Documentation/Method.md).
Needs an X display (or Xvfb).
"""

import argparse
import os
import sys

import numpy as np

import hexraycast
from hexraycast import scenes
from hexraycast.numpy_support import image_to_rgba
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkRenderingCore import vtkCamera
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Testing", "Python"))
import shared_data  # noqa: E402  (the sample meshes, with the tests)
from report import ray_cast_mapper  # noqa: E402

SIZE = 16


def exact(grid, volume, camera):
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    mapper.SetEarlyTerminationOpacity(1.0)
    mapper.SetUseDoublePrecision(True)
    mapper.SetNumberOfGaussPoints(2)
    image = vtkImageData()
    mapper.RenderImage(volume, camera, SIZE, SIZE, image)
    return image_to_rgba(image).astype(np.float64)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, nargs="*", default=[100, 500, 600, 800])
    args = parser.parse_args()
    window, renderer = scenes.offscreen_window(None, vtkCamera(), SIZE, SIZE)
    for cells in args.cells:
        grid, volume, camera = shared_data.column(cells)
        renderer.RemoveAllViewProps()
        renderer.AddVolume(volume)
        renderer.SetActiveCamera(camera)
        renderer.ResetCameraClippingRange()
        truth = exact(grid, volume, camera)
        line = [f"{cells} cells"]
        for double in (False, True):
            mapper = ray_cast_mapper(grid, "gpu", 2, double, 1.0)
            volume.SetMapper(mapper)
            window.Render()
            image = image_to_rgba(mapper.GetFloatImage()).astype(np.float64)
            line.append(f"{'fp64' if double else 'fp32'}: {np.abs(image - truth).max():.2e} from exact, "
                        f"{mapper.GetLastNumberOfPasses()} passes, "
                        f"{mapper.GetLastNumberOfTruncatedRays()} truncated")
        print("; ".join(line), flush=True)


if __name__ == "__main__":
    main()
