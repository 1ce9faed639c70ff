#!/usr/bin/env python3
"""Frame time and error of this mapper's paths next to VTK's own
unstructured-grid volume mappers, measured side by side in one run, on one
mesh, camera and transfer function.

    /usr/bin/python3 Utilities/Benchmarks/MapperBenchmark.py [--mesh bluntfin] [--size 256] \\
        [--modes default cpu gpu] [--points 2 3] [--lod] [--output report.md]

Rows "default" are what a user gets (vtkHexahedralRayCastMapper as created,
which picks its path); "cpu" and "gpu" force a path. The CPU path counts its
cell steps: the table gives nanoseconds per cell step per core (median frame
x cores / steps). The GPU path counts none: its rows (forced, or Default
where it took the GPU) get the steps the CPU path counted for the same view
(same Gauss points, precision, early termination and sample distance), per
core of this CPU where OpenGL is a software rasterizer (llvmpipe: the "GPU"
is these cores), else per step for the whole device. --lod adds interactive
frames with automatic sample distances at a desired update rate of 10 frames
per second, then the still frame.

When the modes run include default, cpu and gpu, the report ends with one
verdict line per configuration ("Verdict (...): ..."): the path Default took
(GetLastUsedRenderMode), the median frame of each forced path, the faster one,
and whether Default picked it. The verdict and the OpenGL renderer are also
printed as soon as this mapper's rows are measured, and the report is written
then too (marked as stopped before the peers), so that a run stopped during
the peers (gpu-check.sh's time guard) still leaves them.

Needs an X display (or Xvfb). Every mapper renders into the same 8-bit window
over black; the error is measured on that window against the exact
reference (the CPU reference, adaptive, tolerance 1e-10), as RGB RMSE and
maximum. The GPU mapper's own float capture is measured as well. Peers that
need tetrahedra get the vtkDataSetTriangleFilter output; the resampling peer
gets vtkResampleToImage and an opacity table converted so that it integrates
the same extinction (VTK's image mappers read opacity as a per-unit-distance
alpha, 1 - exp(-sigma d), where the unstructured-grid model reads sigma d).
Times are medians after one warm-up frame; the first frame is reported apart.
"""

import argparse
import os
import platform
import statistics
import subprocess
import sys
import time

import numpy as np

import hexraycast
from hexraycast import scenes
from hexraycast.numpy_support import image_to_rgba
from vtkmodules.vtkCommonDataModel import vtkImageData, vtkPiecewiseFunction
from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter
from vtkmodules.vtkRenderingCore import vtkVolume, vtkVolumeProperty
from vtkmodules.vtkRenderingVolume import (vtkProjectedTetrahedraMapper,
                                           vtkUnstructuredGridVolumeRayCastMapper,
                                           vtkUnstructuredGridVolumeZSweepMapper)
from vtkmodules.vtkRenderingVolumeOpenGL2 import vtkOpenGLGPUVolumeRayCastMapper
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Testing", "Python"))
import shared_data  # noqa: E402  (the sample meshes, with the tests)
from report import CREATED_STOP, path_name, print_and_write, ray_cast_mapper, resample_to_image  # noqa: E402


def format_ns(ns):
    """Nanoseconds: whole ones from 100 up, else three significant digits (a GPU's step)."""
    return f"{ns:.0f}" if ns >= 100 else f"{ns:.3g}"


def configuration_name(n, double, stop, distance):
    name = f"{'fp64' if double else 'fp32'}, {n} Gauss points"
    if stop != CREATED_STOP:
        name += f", early termination {stop:g}"
    if distance != 1.0:
        name += f", image sample distance {distance:g}"
    return name


def gpu_step_notes(measured, software, cores):
    """{row index: note}: ns per cell step of each row drawn by the GPU path,
    from the steps the CPU path counted for the same configuration."""
    cpu_steps = {}
    for m in measured:  # the forced CPU row first, else a Default row on the CPU
        if m["used"] == "CPU" and m["steps"] > 0:
            if m["key"] not in cpu_steps or m["mode"] == "cpu":
                cpu_steps[m["key"]] = m["steps"]
    notes = {}
    for m in measured:
        if m["used"] != "GPU":
            continue
        steps = cpu_steps.get(m["key"])
        if not steps:
            notes[m["row"]] = "no CPU row of this view to count its cell steps"
        elif software:
            notes[m["row"]] = (f"{format_ns(m['median'] * cores / steps * 1e9)} ns per step per core "
                               f"({cores} cores of this CPU: the OpenGL renderer is a software "
                               f"rasterizer), from the {steps} steps counted by the CPU path of "
                               "the same view")
        else:
            notes[m["row"]] = (f"{format_ns(m['median'] / steps * 1e9)} ns per step for the whole "
                               f"device, from the {steps} steps counted by the CPU path of the "
                               "same view")
    return notes


def verdicts(measured, case):
    """One line per configuration measured in the modes default, cpu and gpu:
    the path Default took, both forced paths' median frames, and whether
    Default picked the faster one."""
    lines = []
    keys = list(dict.fromkeys(m["key"] for m in measured))
    for key in keys:
        by_mode = {m["mode"]: m for m in measured if m["key"] == key}
        if not {"default", "cpu", "gpu"} <= by_mode.keys():
            continue
        default, cpu, gpu = by_mode["default"], by_mode["cpu"], by_mode["gpu"]
        head = (f"Verdict ({case}, {configuration_name(*key)}): Default used the "
                f"{default['used']} path ({default['median']:.3f} s median frame); forced CPU path "
                f"{cpu['median']:.3f} s, forced GPU path {gpu['median']:.3f} s")
        if cpu["used"] != "CPU" or gpu["used"] != "GPU":
            lines.append(f"{head}; no verdict: a forced path drew on another path "
                         f"(cpu: {cpu['used']}, gpu: {gpu['used']}).")
            continue
        if gpu["passes"] == 0:
            lines.append(f"{head}; no verdict: the forced GPU path drew nothing (0 passes; "
                         "see the log for its error).")
            continue
        if default["used"] not in ("CPU", "GPU"):
            lines.append(f"{head}; no verdict: Default drew no frame.")
            continue
        if cpu["median"] == gpu["median"]:
            lines.append(f"{head}; the two forced paths tie; Default picked the faster path.")
            continue
        faster, slower = (cpu, gpu) if cpu["median"] < gpu["median"] else (gpu, cpu)
        ratio = slower["median"] / faster["median"]
        head += f"; the {faster['used']} path is faster ({ratio:.2f} times)"
        if default["used"] == faster["used"]:
            lines.append(f"{head}; Default picked the faster path.")
        else:
            lines.append(f"{head}; Default picked the slower path ({ratio:.2f} times slower "
                         "than the other).")
    return lines


def window_rgb(window, size):
    """The window's RGB as floats in [0, 1] (rows bottom to top, as the float images)."""
    from hexraycast.numpy_support import window_to_rgb

    return window_to_rgb(window).astype(np.float64) / 255.0


def run(window, renderer, volume, size, frames):
    renderer.RemoveAllViewProps()
    renderer.AddVolume(volume)
    times = [scenes.timed_render(window) for _ in range(frames)]
    return times[0], statistics.median(times[1:]), window_rgb(window, size)


def image_property(prop):
    """The same extinction for a mapper that reads opacity as per-unit-distance alpha."""
    converted = vtkVolumeProperty()
    converted.DeepCopy(prop)
    opacity = vtkPiecewiseFunction()
    source = prop.GetScalarOpacity()
    node = [0.0] * 4
    for i in range(source.GetSize()):
        source.GetNodeValue(i, node)
        opacity.AddPoint(node[0], 1.0 - np.exp(-node[1]))
    converted.SetScalarOpacity(opacity)
    converted.SetScalarOpacityUnitDistance(prop.GetScalarOpacityUnitDistance())
    return converted


def errors(image, truth):
    difference = image - truth[..., :3]
    return np.sqrt(np.mean(difference ** 2)), np.abs(difference).max()


def lod_rows(window, renderer, volume, mapper, truth, rows, rate=10.0, frames=8):
    """Interactive frames at `rate` frames per second with automatic sample
    distances (the camera turning a little each frame), then the still frame."""
    mapper.AutoAdjustSampleDistancesOn()
    camera = renderer.GetActiveCamera()
    window.SetDesiredUpdateRate(rate)
    times, distances = [], []
    for _ in range(frames):
        camera.Azimuth(1.0)
        times.append(scenes.timed_render(window))
        distances.append(mapper.GetLastImageSampleDistance())
    camera.Azimuth(-frames)
    window.SetDesiredUpdateRate(0.0001)
    still = scenes.timed_render(window)
    rms, worst = errors(window_rgb(window, None), truth)
    rows.append((f"  interactive, {rate:g} fps asked", times[0], statistics.median(times[2:]),
                 float("nan"), float("nan"),
                 f"frames {', '.join(f'{t:.3f}' for t in times)} s; sample distances "
                 f"{', '.join(f'{d:.2f}' for d in distances)}"))
    rows.append(("  then the still frame", still, still, rms, worst,
                 f"sample distance {mapper.GetLastImageSampleDistance():.2f}, "
                 f"{mapper.GetLastNumberOfRays()} rays"))
    mapper.AutoAdjustSampleDistancesOff()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", default="bluntfin",
                        help="a shared mesh (shared_data.load), or latticeN / mixedN: an N^3 box of "
                             "hexahedra, or of hexahedra, wedges, pyramids and tetrahedra "
                             "(vtkHexahedralLatticeSource, MixedCells)")
    parser.add_argument("--size", default="256", help="N (N x N) or WxH, e.g. 1920x1080")
    parser.add_argument("--frames", type=int, default=6)
    parser.add_argument("--resample", type=int, nargs="*", default=[128, 256])
    parser.add_argument("--modes", nargs="*", default=["default", "cpu", "gpu"])
    parser.add_argument("--points", type=int, nargs="*", default=[1, 2, 3, 4, 5])
    parser.add_argument("--double", action="store_true",
                        help="also fp64 rows (UseDoublePrecision) at the same Gauss points")
    parser.add_argument("--distances", type=float, nargs="*", default=[1.0],
                        help="image sample distances (level of detail) of this mapper's rows")
    parser.add_argument("--stop", type=float, nargs="*", default=[CREATED_STOP],
                        help="early termination opacities (default: the mapper's)")
    parser.add_argument("--no-peers", action="store_true")
    parser.add_argument("--no-zsweep", action="store_true", help="leave out the Z-sweep peer (slow)")
    parser.add_argument("--lod", action="store_true")
    parser.add_argument("--output", default=None, help="also write the table here (Markdown)")
    parser.add_argument("--cell-data", default=None, metavar="ARRAY",
                        help="colour every mapper by this cell array (a field constant in each cell)")
    args = parser.parse_args()

    grid = shared_data.load(args.mesh)
    volume = scenes.data_volume(grid)
    prop = volume.GetProperty()
    if args.cell_data:
        bounds = grid.GetBounds()
        prop = scenes.make_property(grid.GetCellData().GetArray(args.cell_data).GetRange(),
                                    0.05 * (bounds[1] - bounds[0]))
        volume.SetProperty(prop)

    def select(mapper):
        """The benchmark's scalars: the cell array asked for, or the point scalars."""
        if args.cell_data:
            mapper.SetScalarModeToUseCellFieldData()
            mapper.SelectScalarArray(args.cell_data)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    width, height = (int(v) for v in (args.size.split("x") if "x" in args.size else (args.size,) * 2))
    size = (width, height)

    exact = hexraycast.vtkHexahedralReferenceMapper()
    exact.SetInputData(grid)
    select(exact)
    exact.SetIntegrationModeToAdaptive()
    image = vtkImageData()
    start = time.perf_counter()
    exact.RenderImage(volume, camera, width, height, image)
    exact_time = time.perf_counter() - start
    truth = image_to_rgba(image)

    window, renderer = scenes.offscreen_window(None, camera, width, height)
    rows = []
    measured = []  # this mapper's rows (not the level-of-detail ones), for the verdict

    cores = os.cpu_count()
    configurations = [(m, n, False, stop, d) for m in args.modes for n in args.points
                      for stop in args.stop for d in args.distances]
    if args.double:
        configurations += [(m, n, True, stop, 1.0) for m in args.modes for n in args.points
                           for stop in args.stop]
    for mode, n, double, stop, distance in configurations:
        mapper = ray_cast_mapper(grid, mode, n, double, stop)
        select(mapper)
        mapper.SetImageSampleDistance(distance)
        v = vtkVolume()
        v.SetProperty(prop)
        v.SetMapper(mapper)
        first, median, rgb = run(window, renderer, v, size, args.frames)
        captured = image_to_rgba(mapper.GetFloatImage())
        rms, worst = errors(rgb, truth)
        # The capture has one value per ray: compared where it has the window's size.
        frms, fworst = (errors(captured[..., :3], truth) if captured.shape[:2] == truth.shape[:2]
                        else (float("nan"), float("nan")))
        used = path_name(mapper)
        label = f"this mapper, {mode} ({used}), {configuration_name(n, double, stop, distance)}"
        notes = f"float capture: {frms:.1e} / {fworst:.1e}"
        steps = mapper.GetLastNumberOfCellSteps() if used == "CPU" else 0
        measured.append(dict(row=len(rows), mode=mode, key=(n, double, stop, distance), used=used,
                             median=median, steps=steps, passes=mapper.GetLastNumberOfPasses()))
        if used == "CPU":
            notes += (f"; {steps} cell steps, {median * cores / steps * 1e9:.0f} ns per step per "
                      f"core ({cores} cores); {mapper.GetLastNumberOfSkippedCells()} not integrated; "
                      f"{mapper.GetLastBytesPerCell():.0f} B per cell")
        else:
            notes += f"; {mapper.GetLastNumberOfPasses()} passes"
        rows.append((label, first, median, rms, worst, notes))
        if args.lod and mode == args.modes[0] and n == args.points[0] and not double:
            lod_rows(window, renderer, v, mapper, truth, rows)

    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip()
    if not measured:
        window.Render()  # a context to report (nothing drawn yet)
    renderer_name = window.ReportCapabilities().split("OpenGL renderer string:")[-1].split("\n")[0]
    software = hexraycast.vtkHexahedralRayCastMapper.IsSoftwareRenderer(window)
    print(f"OpenGL renderer: {renderer_name.strip()} "
          f"({'a software rasterizer' if software else 'not a software rasterizer'})", flush=True)
    for row, note in gpu_step_notes(measured, software, cores).items():
        name, first, median, rms, worst, notes = rows[row]
        rows[row] = (name, first, median, rms, worst, f"{notes}; {note}")
    verdict_lines = verdicts(measured, f"{args.mesh} {width}x{height}")
    for line in verdict_lines:
        print(line, flush=True)

    def write_report(stopped_before_peers):
        lines = [
            f"{args.mesh}, {grid.GetNumberOfCells()} cells, {width}x{height}"
            f"{', cell array ' + args.cell_data if args.cell_data else ''}; exact reference "
            f"(CPU, adaptive 1e-10) {exact_time:.2f} s; {platform.node()}, "
            f"OpenGL renderer{renderer_name.rstrip()}, commit {commit}. Errors on the 8-bit window "
            "over black against the exact float image (8-bit rounding alone gives an RMSE of "
            "about 1.1e-3).",
            "",
            "| mapper | first frame s | median frame s | RGB RMSE | RGB max | notes |",
            "|---|---|---|---|---|---|",
        ]
        for name, first, median, rms, worst, notes in rows:
            lines.append(f"| {name} | {first:.3f} | {median:.3f} | {rms:.2e} | {worst:.2e} | {notes} |")
        if stopped_before_peers:
            lines += ["", "(The run stopped here, before the peers: the table has this mapper's "
                          "rows only.)"]
        if verdict_lines:
            lines += [""] + verdict_lines
        return lines

    if args.output:  # this mapper's rows and the verdict, should the run be stopped in the peers
        with open(args.output, "w") as out:
            out.write("\n".join(write_report(True)) + "\n")

    if args.no_peers:
        args.resample = []
        peers = []
    tets = vtkDataSetTriangleFilter()
    tets.SetInputData(grid)
    tets.Update()
    peers = [] if args.no_peers else [("vtkProjectedTetrahedraMapper", vtkProjectedTetrahedraMapper()),
             ("vtkUnstructuredGridVolumeRayCastMapper (Bunyk)",
              vtkUnstructuredGridVolumeRayCastMapper()),
             ("vtkUnstructuredGridVolumeZSweepMapper", vtkUnstructuredGridVolumeZSweepMapper())]
    if args.no_zsweep:
        peers = [p for p in peers if "ZSweep" not in p[0]]
    for name, mapper in peers:
        mapper.SetInputConnection(tets.GetOutputPort())
        select(mapper)
        v = vtkVolume()
        v.SetProperty(prop)
        v.SetMapper(mapper)
        first, median, rgb = run(window, renderer, v, size, max(3, args.frames // 2))
        rms, worst = errors(rgb, truth)
        rows.append((name, first, median, rms, worst,
                     f"{tets.GetOutput().GetNumberOfCells()} tetrahedra"))

    for resolution in args.resample:
        resample, resample_time = resample_to_image(grid, resolution)
        mapper = vtkOpenGLGPUVolumeRayCastMapper()
        mapper.SetInputConnection(resample.GetOutputPort())
        mapper.SetScalarModeToUsePointFieldData()  # resampling makes cell data point data
        mapper.SelectScalarArray(args.cell_data or grid.GetPointData().GetScalars().GetName())
        v = vtkVolume()
        v.SetProperty(image_property(prop))
        v.SetMapper(mapper)
        first, median, rgb = run(window, renderer, v, size, args.frames)
        rms, worst = errors(rgb, truth)
        rows.append((f"vtkResampleToImage {resolution}^3 + vtkGPUVolumeRayCastMapper",
                     first + resample_time, median, rms, worst,
                     f"resampling {resample_time:.2f} s (in first frame)"))

    print_and_write(write_report(False), args.output)


if __name__ == "__main__":
    main()
