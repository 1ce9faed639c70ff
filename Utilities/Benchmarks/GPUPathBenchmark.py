#!/usr/bin/env python3
"""The GPU path forced, per mesh: frame time, nanoseconds per cell step, bytes
per cell, depth-peeling passes, and how far its float image is from the CPU
path's.

    /usr/bin/python3 Utilities/Benchmarks/GPUPathBenchmark.py [--size 256] \\
        [--meshes bluntfin comb structgrid can] [--frames 2] [--double] \\
        [--transparent] [--passes N]

--transparent sets no extinction anywhere (as FrameTimes.py's): every cell
is then crossed without integrating, on both paths, and the frame is the
walk's and the passes' cost alone. --passes bounds the GPU path's
depth-peeling passes (SetMaximumNumberOfPasses), to time the first ones.

The GPU path counts no cell steps; the CPU path walks the same cells for the
same rays (the walk is a twin, TestHexahedralWalk), so its count of the same
view is used: ns per step per core = median GPU frame x cores / CPU steps (on
llvmpipe the "GPU" is these cores). Times are medians after one warm-up frame.
Each mesh runs in its own process (VTK 9.2 under Xvfb aborts when one process
creates and destroys many windows). Needs an X display (or Xvfb).
"""

import argparse
import os
import statistics
import subprocess
import sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Testing", "Python"))
import shared_data  # noqa: E402  (the sample meshes, with the tests)


def measure(name, size, frames, double, transparent, passes):
    import numpy as np
    from hexraycast import scenes
    from hexraycast.numpy_support import image_to_rgba
    from report import make_transparent, ray_cast_mapper

    grid = shared_data.load(name)
    volume = scenes.data_volume(grid)
    if transparent:
        make_transparent(volume.GetProperty(), grid)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    window, renderer = scenes.offscreen_window(volume, camera, size, size)
    out = {}
    for mode in ("gpu", "cpu"):
        mapper = ray_cast_mapper(grid, mode, 2, double)
        if passes and mode == "gpu":
            mapper.SetMaximumNumberOfPasses(passes)
        volume.SetMapper(mapper)
        times = [scenes.timed_render(window) for _ in range(frames + 1)]
        out[mode] = dict(time=statistics.median(times[1:]),
                         image=image_to_rgba(mapper.GetFloatImage()).astype(np.float64),
                         steps=mapper.GetLastNumberOfCellSteps(), bytes=mapper.GetLastBytesPerCell(),
                         passes=mapper.GetLastNumberOfPasses())
    gpu, cpu = out["gpu"], out["cpu"]
    difference = np.abs(gpu["image"] - cpu["image"]).max(axis=-1)
    covered = int((cpu["image"][..., 3] > 0).sum())
    ns = gpu["time"] * os.cpu_count() / cpu["steps"] * 1e9
    print(f"| {name} | {size}^2 | {gpu['time']:.3f} | {ns:.0f} | {cpu['steps']} | {gpu['passes']} | "
          f"{gpu['bytes']:.1f} | {cpu['time']:.3f} | {difference.max():.2e} | "
          f"{int((difference > 1e-3).sum())} of {covered} |", flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--meshes", nargs="*", default=["bluntfin", "comb", "structgrid", "can"])
    parser.add_argument("--frames", type=int, default=2)
    parser.add_argument("--double", action="store_true")
    parser.add_argument("--transparent", action="store_true",
                        help="no extinction anywhere: the walk's and the passes' cost alone")
    parser.add_argument("--passes", type=int, default=0,
                        help="at most this many depth-peeling passes on the GPU path (0: the mapper's)")
    parser.add_argument("--one", help=argparse.SUPPRESS)  # the per-mesh subprocess
    args = parser.parse_args()
    if args.one:
        measure(args.one, args.size, args.frames, args.double, args.transparent, args.passes)
        return
    print(f"GPU path forced, {'fp64' if args.double else 'fp32'}, 2 Gauss points, "
          f"{os.cpu_count()} cores{', transparent' if args.transparent else ''}"
          f"{f', at most {args.passes} passes' if args.passes else ''}")
    print()
    print("| mesh | size | GPU s (median) | GPU ns/step/core | cell steps (CPU path) | passes "
          "| GPU B/cell | CPU path s | max abs GPU - CPU | pixels over 1e-3 |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in args.meshes:
        command = [sys.executable, __file__, "--one", name, "--size", str(args.size),
                   "--frames", str(args.frames), "--passes", str(args.passes)]
        command += (["--double"] if args.double else []) + (["--transparent"] if args.transparent else [])
        subprocess.run(command, check=True, stderr=subprocess.DEVNULL)


if __name__ == "__main__":
    main()
