#!/usr/bin/env python3
"""A lattice larger than the layout that stored frames could hold, through the
GPU path: packing, upload and frames, checked against the CPU path.

    /usr/bin/python3 Utilities/Benchmarks/LargeMeshBenchmark.py [--dimensions 300 300 300] [--size 256] [--top]

The layout with stored frames took 5 texels of one buffer per cell, so at most
GL_MAX_TEXTURE_BUFFER_SIZE / 5 cells (26.8 million on Mesa's 134,217,728; 6
texels and 22.4 million when the watertight-walk issue was filed). 300^3 is
27 million cells, and so is 1000 x 1000 x 27, whose rays cross only its 27
layers seen from the top (--top). Prints the sizes, times, the peak resident memory, and how far the GPU
and CPU float images are apart. On llvmpipe, which stops a shader invocation
after 65,535 loop iterations, the GPU path walks at most 256 cells of a ray a
pass (see the README's limits), so rays across 300^3 take passes. Needs an X display
(or Xvfb) and, at 27 million cells, about 15 GB of memory.
"""

import argparse
import resource
import time

import numpy as np

import hexraycast
from hexraycast import scenes
from hexraycast.numpy_support import image_to_rgba


def peak_gb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0 ** 2


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dimensions", type=int, nargs=3, default=[300, 300, 300])
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--top", action="store_true",
                        help="look down the z axis (rays across the lattice's z cells only)")
    args = parser.parse_args()
    n = "x".join(str(d) for d in args.dimensions)
    start = time.perf_counter()
    source = hexraycast.vtkHexahedralLatticeSource()
    source.SetDimensions(*args.dimensions)
    source.Update()
    grid = source.GetOutput()
    print(f"lattice {n}: {grid.GetNumberOfCells():,} cells, made in "
          f"{time.perf_counter() - start:.1f} s, peak {peak_gb():.1f} GB", flush=True)
    volume = scenes.data_volume(grid)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    if args.top:
        b = grid.GetBounds()
        centre = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2]
        camera.SetFocalPoint(*centre)
        camera.SetPosition(centre[0], centre[1], b[5] + 2.0 * (b[1] - b[0]))
        camera.SetViewUp(0.0, 1.0, 0.0)
        radius = 0.5 * sum((b[2 * i + 1] - b[2 * i]) ** 2 for i in range(3)) ** 0.5
        distance = b[5] + 2.0 * (b[1] - b[0]) - centre[2]
        camera.SetClippingRange(max(distance - 1.01 * radius, 1e-3 * distance), distance + 1.01 * radius)
    window, renderer = scenes.offscreen_window(volume, camera, args.size, args.size)
    mapper = hexraycast.vtkHexahedralRayCastMapper()
    mapper.SetInputData(grid)
    mapper.SetNumberOfGaussPoints(2)
    mapper.CaptureFloatImageOn()
    volume.SetMapper(mapper)
    images = {}
    for mode in ("GPU", "CPU"):
        getattr(mapper, "SetRequestedRenderModeTo" + mode)()
        times = [scenes.timed_render(window) for _ in range(2)]
        images[mode] = image_to_rgba(mapper.GetFloatImage()).astype(np.float64)
        mesh = mapper.GetMesh()
        layout = hexraycast.vtkHexahedralMeshBuffers
        line = (f"{mode} path: first frame {times[0]:.1f} s (packing and upload included), "
                f"second {times[1]:.1f} s, {mapper.GetLastBytesPerCell():.1f} B per cell, "
                f"peak {peak_gb():.1f} GB")
        if mode == "GPU":
            line += (f"; largest buffer {layout.GetLargestTextureBuffer(mesh, False):,} texels "
                     f"(stored frames: {5 * mesh.GetNumberOfCells():,}), "
                     f"{mapper.GetLastNumberOfPasses()} passes, "
                     f"{int((images[mode][..., 3] > 0).sum())} pixels covered")
        else:
            line += f", {mapper.GetLastNumberOfCellSteps():,} cell steps"
        print(line, flush=True)
    difference = np.abs(images["GPU"] - images["CPU"]).max(axis=-1)
    covered = int((images["CPU"][..., 3] > 0).sum())
    print(f"max |GPU - CPU| over the float images: {difference.max():.2e}; "
          f"{int((difference > 1e-3).sum())} of {covered} pixels over 1e-3, "
          f"{int((difference > 1e-5).sum())} over 1e-5")


if __name__ == "__main__":
    main()
