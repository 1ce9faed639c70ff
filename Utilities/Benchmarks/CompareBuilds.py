#!/usr/bin/env python3
"""Two builds of the module against each other: FrameTimes.py with each
build's library, both at once, each pinned to its own core with one thread,
the cores swapped every round.

This machine's speed drifts by up to 40 % within minutes, so that two builds
timed one after the other differ by more than most changes do. Run at the
same time, both see the same drift; swapping the cores cancels a difference
between them. A build is a folder holding libvtkRenderingHexRayCast.so*
(copy a build's `lib/libvtkRenderingHexRayCast.so*` there, links kept);
its folder goes first on LD_LIBRARY_PATH, and the Python package found is
the one on PYTHONPATH (the wrapping loads the library by its soname).

    /usr/bin/python3 Utilities/Benchmarks/CompareBuilds.py BEFORE AFTER \\
        [--mesh bluntfin] [--size 512] [--frames 5] [--rounds 4] [--transparent] \\
        [--isoparametric]

Needs an X display (or Xvfb) and at least two cores.
"""

import argparse
import os
import re
import statistics
import subprocess
import sys

FRAME_TIMES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "FrameTimes.py")


def start(build, core, args):
    """FrameTimes.py with `build`'s library, on `core` only."""
    env = dict(os.environ, VTK_SMP_MAX_THREADS="1",
               LD_LIBRARY_PATH=os.pathsep.join(filter(None, [os.path.abspath(build),
                                                             os.environ.get("LD_LIBRARY_PATH")])))
    command = [sys.executable, FRAME_TIMES, "--mesh", args.mesh, "--size", str(args.size),
               "--frames", str(args.frames)] + (["--transparent"] if args.transparent else []) + \
        (["--isoparametric"] if args.isoparametric else [])
    return subprocess.Popen(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                            text=True, preexec_fn=lambda: os.sched_setaffinity(0, {core}))


def median_of(process):
    """The median frame FrameTimes.py printed, in seconds."""
    out, _ = process.communicate()
    found = re.search(r"median ([0-9.]+) s", out)
    if process.returncode != 0 or not found:
        sys.exit(f"FrameTimes.py failed: {out.strip()}")
    return float(found.group(1))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", help="folder of the first build's library")
    parser.add_argument("after", help="folder of the second build's library")
    parser.add_argument("--mesh", default="bluntfin")
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--frames", type=int, default=5)
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--transparent", action="store_true")
    parser.add_argument("--isoparametric", action="store_true")
    args = parser.parse_args()
    cores = sorted(os.sched_getaffinity(0))
    if len(cores) < 2:
        sys.exit("needs two cores")
    options = (", transparent" if args.transparent else "") + (", isoparametric" if args.isoparametric else "")
    print(f"{args.mesh} {args.size}^2{options}: median of "
          f"{args.frames} frames, one thread each, both builds at once\n")
    print("| round | before s | after s | after / before |")
    print("|---|---|---|---|")
    ratios = []
    for r in range(args.rounds):
        first, second = (cores[0], cores[1]) if r % 2 == 0 else (cores[1], cores[0])
        running = [start(args.before, first, args), start(args.after, second, args)]
        before, after = (median_of(p) for p in running)
        ratios.append(after / before)
        print(f"| {r + 1} | {before:.4f} | {after:.4f} | {after / before:.3f} |")
    print(f"\nmedian after / before: {statistics.median(ratios):.3f} over {args.rounds} rounds")


if __name__ == "__main__":
    main()
