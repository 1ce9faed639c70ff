#!/usr/bin/env python3
"""Speed against error: this mapper next to VTK's unstructured-grid volume
mappers, on every hexahedral mesh of ../shared/data and a synthetic scale
series, written as a Markdown report with plots.

    DISPLAY=:92 VTK_SMP_BACKEND_IN_USE=STDThread \\
    PYTHONPATH=build/lib/python3.11/dist-packages /usr/bin/python3 \\
        Utilities/Benchmarks/SpeedErrorReport.py [--output Documentation/SpeedErrorReport]
    ... SpeedErrorReport.py --smoke --output build/SpeedErrorReportSmoke   (CI: one small jittered lattice, 64^2)

Method
- One case = one mesh, one image size (256^2, 512^2 and 1024^2 unless
  --sizes says otherwise; fewer configurations at the larger sizes), one
  camera (scenes.make_camera, 40/25 degrees, zoom 1.2) and one transfer
  function (scenes.data_volume).
- The walk: the mapper as created with a transparent transfer function, its
  frame per counted cell step (the walk and the boundary searches alone);
  the Targets section splits the default row's step with it.
- The exact image is the CPU reference in ADAPTIVE mode (tolerance 1e-10),
  computed once per case and size and cached under the cache folder.
- Field models (at 256^2 and below): a second exact image, the same in the
  isoparametric field model (VTK's interpolation, Documentation/FieldModels.md),
  cached alike; and the mapper as created in each field model, in one job so
  that their frame times are measured side by side, against both exact images.
  These rows stay out of the fronts and the other tables: they are measured
  against a second field.
- Each method runs in its own subprocess (a "job"), so that the peak resident
  memory it reports (ru_maxrss of the child) belongs to that method alone.
  A job that crashes or passes its time limit is recorded as such.
- Times: the first frame (a new mapper: packing, tetrahedralisation or
  resampling included) and the median of the frames after it; nanoseconds
  per cell step per core from the cell steps the CPU path counts (for a
  GPU-path row, those the CPU path counted in the same view).
- Errors on float images against the exact image, over all pixels: RGB RMSE,
  RGB maximum, alpha RMSE. This mapper: its float capture (premultiplied RGBA
  of the volume). CPU reference: its double image. Peers only draw into the
  8-bit window: each is drawn over black (premultiplied colour) and once over
  white, alpha = 1 - (white - black) averaged over the three channels. The
  8-bit window of this mapper is measured as well, for a like-for-like view.
- Peers that need tetrahedra get vtkDataSetTriangleFilter's output. Z-sweep
  and Bunyk use vtkUnstructuredGridPartialPreIntegration, whose control
  points are the colour nodes plus only the first opacity node: they run as
  they are and with the workaround (every opacity node repeated in the colour
  function, with the colour it already has there, so the transfer function is
  unchanged). The resampling peer gets the opacity converted to VTK's image
  convention (MapperBenchmark.image_property) so that all integrate the same
  extinction.
"""

import argparse
import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import time

import numpy as np
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Testing", "Python"))
import shared_data  # noqa: E402  (the sample meshes, with the tests)
from report import CREATED_STOP, make_transparent, path_name, ray_cast_mapper, resample_to_image  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))

SEED_BYTES_PER_CELL = 248.0  # the original method's GPU layout
# This mapper's layout (vtkHexahedralMeshBuffers) applied to a tetrahedron: a
# linear field (4 f32), 4 neighbours and 4 point indices (i32), a flag byte.
TET_CELL_BYTES = 4 * 4 + 4 * 4 + 4 * 4 + 1

# Smallest first: a slow job on a small case predicts (and skips) it on the larger ones.
DATA_CASES = ["notch", "can", "disk", "hexa", "structgrid", "bluntfin", "comb", "hydrogen"]
SCALE_CASES = ["lattice22", "lattice46", "lattice100"]
MIXED_CASES = ["mixed24"]  # 30,528 cells: 13,824 cubes as hexahedra, wedges, pyramids, tetrahedra
RESAMPLE_256_CASES = ["bluntfin", "comb", "hydrogen"]  # 256^3 resampling takes about a minute a case  # 10,648 / 97,336 / 1,000,000 cells
CASE_TITLES = {
    "hexa": "hexa.vtk", "bluntfin": "blunt fin (PLOT3D)", "comb": "combustor (PLOT3D)",
    "disk": "disk_out_ref.ex2", "can": "can.vtu (|DISPL|)", "structgrid": "SampleStructGrid.vtk",
    "hydrogen": "hydrogen.vti as voxels", "notch": "notch_stress.vtk (2,188 hexahedra, 4 wedges)",
}

GPU = "this mapper"
CPU = "CPU reference"
FIELDS = "field models"  # the rows of the "Field models" section, apart from METHOD_ORDER's
METHOD_ORDER = [GPU, CPU, "projected tetrahedra", "Bunyk", "Bunyk + workaround",
                "Z-sweep", "Z-sweep + workaround", "resample + GPU ray cast"]
# Configurations whose images are kept for the difference plots.
KEEP = ["gpu-fp32-local-3", "gpu-fp32-global-3", "pt", "bunyk", "bunyk-fix", "zsweep-fix",
        "resample-128", "resample-64"]

# The field models (vtkHexahedralVolumeMapper::SetFieldModel) by the names the rows use.
FITTED = "fitted"
ISOPARAMETRIC = "isoparametric"
# The exact-image jobs and the field model each draws in.
TRUTH_MODELS = {"truth": FITTED, "truth-iso": ISOPARAMETRIC}
FIELD_MODEL_SIZE = 256  # the largest image size the field models run at (REDUCED_TEXT)


# ---------------------------------------------------------------------------
# Cases (run in the workers)

def case_title(name):
    if name.startswith("lattice"):
        n = int(name[len("lattice"):])
        return f"lattice {n}^3 ({n ** 3:,} cells)"
    if name.startswith("mixed"):
        n = int(name[len("mixed"):])
        return f"mixed lattice {n}^3 (hexahedra, wedges, pyramids, tetrahedra)"
    if name.startswith("jittered"):
        n = int(name[len("jittered"):])
        return f"lattice {n}^3 jittered by a quarter of a cell ({n ** 3:,} cells)"
    return CASE_TITLES.get(name, name)


def load_case(name):
    """The grid of a case with one single-component point array active (the
    magnitude of a vector array), so that every mapper reads the same scalar."""
    from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy

    grid = shared_data.load(name)
    scalars = grid.GetPointData().GetScalars()
    if scalars.GetNumberOfComponents() > 1:
        magnitude = np.linalg.norm(vtk_to_numpy(scalars).astype(np.float64), axis=1)
        array = numpy_to_vtk(magnitude, deep=True)
        array.SetName(scalars.GetName() + "_magnitude")
        grid.GetPointData().AddArray(array)
        grid.GetPointData().SetActiveScalars(array.GetName())
    return grid


def scene(grid):
    """(volume, camera) of a case: the same for every mapper."""
    from hexraycast import scenes

    volume = scenes.data_volume(grid)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    return volume, camera


def workaround_property(prop):
    """A copy of `prop` whose colour function has a node at every opacity node
    (with the colour it has there): vtkUnstructuredGridPartialPreIntegration
    then sees every opacity node as a control point."""
    from vtkmodules.vtkRenderingCore import vtkColorTransferFunction, vtkVolumeProperty

    fixed = vtkVolumeProperty()
    fixed.DeepCopy(prop)
    color = vtkColorTransferFunction()
    color.DeepCopy(prop.GetRGBTransferFunction())
    opacity = prop.GetScalarOpacity()
    node = [0.0] * 4
    for i in range(opacity.GetSize()):
        opacity.GetNodeValue(i, node)
        color.AddRGBPoint(node[0], *prop.GetRGBTransferFunction().GetColor(node[0]))
    fixed.SetColor(color)
    return fixed


# ---------------------------------------------------------------------------
# Measurement helpers (run in the workers)

def window_rgb(window, size):
    """The window's RGB as floats in [0, 1] (rows bottom to top, as the float images)."""
    from hexraycast.numpy_support import window_to_rgb

    return window_to_rgb(window).astype(np.float64) / 255.0


def more_frames(window, first, max_frames, budget):
    """Frame times after the first: up to max_frames, fewer (at least one)
    once they have taken `budget` seconds; slow configurations get fewer."""
    from hexraycast import scenes

    times = []
    while len(times) < max_frames:
        times.append(scenes.timed_render(window))
        if sum(times) > budget and len(times) >= 1:
            break
    return times


def errors(image, truth):
    """RGB RMSE, RGB maximum and alpha RMSE (None without alpha) of an RGB(A) image."""
    rgb = image[..., :3] - truth[..., :3]
    out = {"rmse": float(np.sqrt(np.mean(rgb ** 2))), "max": float(np.abs(rgb).max())}
    out["alpha_rmse"] = (float(np.sqrt(np.mean((image[..., 3] - truth[..., 3]) ** 2)))
                         if image.shape[-1] > 3 else None)
    return out


def emit(rows, row):
    """Keeps a measured configuration and prints it at once, so that a job
    stopped at its time limit still reports the configurations it finished."""
    rows.append(row)
    print("ROW " + json.dumps(row), flush=True)


def keep_image(job, key, image):
    if key in KEEP or job.get("keep_all"):
        path = os.path.join(job["cache"], "images", f"{job['case']}-{job['size']}-{key}.npy")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        np.save(path, image.astype(np.float32))


def field_model(model):
    """The mapper's FieldModels value of a field model (FITTED, ISOPARAMETRIC)."""
    import hexraycast

    return {FITTED: hexraycast.vtkHexahedralVolumeMapper.FITTED_FIELD,
            ISOPARAMETRIC: hexraycast.vtkHexahedralVolumeMapper.ISOPARAMETRIC_FIELD}[model]


def truth_path(job, model=FITTED):
    """The cached exact image of the job's case and size in a field model."""
    stem = "truth" if model == FITTED else "truth-iso"
    return os.path.join(job["cache"], f"{stem}-{job['case']}-{job['size']}.npy")


# ---------------------------------------------------------------------------
# Jobs (one subprocess each)

def job_truth(job, grid, volume, camera, model):
    """The exact image in a field model: CPU reference, adaptive, tolerance
    1e-10 (in the isoparametric model its cubics within 1e-12 of the range of
    VTK's field, which the mapper takes in ADAPTIVE mode)."""
    import hexraycast
    from hexraycast.numpy_support import image_to_rgba
    from vtkmodules.vtkCommonDataModel import vtkImageData

    size = job["size"]
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    mapper.SetFieldModel(field_model(model))
    mapper.SetIntegrationModeToAdaptive()
    mapper.SetTolerance(1e-10)
    mapper.SetEarlyTerminationOpacity(1.0)
    image = vtkImageData()
    start = time.perf_counter()
    mapper.RenderImage(volume, camera, size, size, image)
    seconds = time.perf_counter() - start
    truth = image_to_rgba(image).astype(np.float64)
    np.save(truth_path(job, model), truth)
    return {"seconds": seconds, "covered": float((truth[..., 3] > 0).mean()),
            "reference_bytes_per_cell": mapper.GetMesh().GetArrayBytes() / grid.GetNumberOfCells()}


def job_cpu(job, grid, volume, camera, truth):
    """The CPU reference as a renderer: adaptive (against the cached exact
    image, so ~0 measures only its repeatability) and Gauss-Legendre."""
    import hexraycast
    from hexraycast.numpy_support import image_to_rgba
    from vtkmodules.vtkCommonDataModel import vtkImageData

    size = job["size"]
    rows = []
    for key, mode, n in job["configs"]:
        mapper = hexraycast.vtkHexahedralReferenceMapper()
        mapper.SetInputData(grid)
        if mode == "adaptive":
            mapper.SetIntegrationModeToAdaptive()
            mapper.SetTolerance(1e-10)
            label = "CPU reference, adaptive 1e-10"
        else:
            mapper.SetIntegrationModeToGauss()
            mapper.SetNumberOfGaussPoints(n)
            label = f"CPU reference, Gauss {n}, local frame"
        mapper.SetEarlyTerminationOpacity(1.0)  # as the exact image (adaptive mode runs to the end)
        times, image = [], None
        for _ in range(1 + job["max_frames"]):
            picture = vtkImageData()
            start = time.perf_counter()
            mapper.RenderImage(volume, camera, size, size, picture)  # packs on the first
            times.append(time.perf_counter() - start)
            image = image_to_rgba(picture).astype(np.float64)
            if sum(times[1:]) > job["budget"] or (len(times) > 1 and times[0] > job["budget"]):
                break
        keep_image(job, key, image)
        emit(rows, dict(key=key, method=CPU, label=label, first=times[0],
                         median=statistics.median(times[1:]), frames=len(times) - 1,
                         bytes_per_cell=mapper.GetMesh().GetArrayBytes() / grid.GetNumberOfCells(),
                         bytes_note="CPU, double", **errors(image, truth)))
    return rows


def job_window(size, camera):
    """The process's shared size x size window and renderer, with `camera`,
    over black."""
    window, renderer = shared_data.shared_offscreen_window(size, size)
    renderer.SetActiveCamera(camera)
    renderer.SetBackground(0, 0, 0)
    return window, renderer


def timed_frames(window, renderer, volume, mapper, job):
    """`mapper` alone in the window with the volume's property: its first
    frame's seconds, the seconds of the frames after it (more_frames), and
    its float image."""
    from hexraycast import scenes
    from hexraycast.numpy_support import image_to_rgba
    from vtkmodules.vtkRenderingCore import vtkVolume

    v = vtkVolume()
    v.SetProperty(volume.GetProperty())
    v.SetMapper(mapper)
    renderer.RemoveAllViewProps()
    renderer.AddVolume(v)
    first = scenes.timed_render(window)
    times = more_frames(window, first, job["max_frames"], job["budget"])
    return first, times, image_to_rgba(mapper.GetFloatImage()).astype(np.float64)


def job_gpu(job, grid, volume, camera, truth):
    """This mapper: every (Gauss points, precision, frame) of the job, each a
    new mapper (first frame = packing + upload + shader build + frame)."""
    import hexraycast

    size = job["size"]
    window, renderer = job_window(size, camera)
    rows = []
    mesh = hexraycast.vtkHexahedralMesh()
    start = time.perf_counter()
    mesh.Update(grid, grid.GetPointData().GetScalars(), 0)
    packing = time.perf_counter() - start
    for key, n, double, frame_name, stop, *rest in job["configs"]:
        mode = rest[0] if rest else "gpu"
        distance = rest[1] if len(rest) > 1 else 1.0
        mapper = ray_cast_mapper(grid, mode, n, double, stop)
        mapper.SetImageSampleDistance(distance)
        if frame_name == "global":
            mapper.GetMesh().SetCoefficientFrame(hexraycast.vtkHexahedralMesh.GLOBAL_FRAME)
        first, times, image = timed_frames(window, renderer, volume, mapper, job)
        eight = errors(window_rgb(window, size), truth)
        frame_label = "local frame" if frame_name == "local" else "global coefficients (seed)"
        if stop < 1.0:
            frame_label += f", early termination {stop:g}"
        if distance != 1.0:
            # Level of detail: the float capture has one value a ray, so the
            # error is the 8-bit window's, as the peers' is.
            frame_label += f", image sample distance {distance:g} (error of its 8-bit window)"
            image = window_rgb(window, size)
        keep_image(job, key, image)
        used = path_name(mapper)
        path = {"gpu": "", "cpu": " (CPU path)", "default": f" (default: {used})"}[mode]
        steps = mapper.GetLastNumberOfCellSteps() if used == "CPU" else 0
        emit(rows, dict(key=key, method=GPU, path=used,
                         ns_per_step=(statistics.median(times) * os.cpu_count() / steps * 1e9
                                      if steps else None),
                         label=f"this mapper{path}, {'fp64' if double else 'fp32'}, {n} Gauss, {frame_label}",
                         first=first, median=statistics.median(times), frames=len(times),
                         bytes_per_cell=mapper.GetLastBytesPerCell(),
                         bytes_note=used, packing=packing, rmse_8bit=eight["rmse"],
                         passes=mapper.GetLastNumberOfPasses(),
                         truncated=int(mapper.GetLastNumberOfTruncatedRays()),
                         faces_per_cell=mesh.GetNumberOfFaces() / mesh.GetNumberOfCells(),
                         point_bytes_per_cell=hexraycast.vtkHexahedralMeshBuffers
                         .GetPointBytesPerCell(mesh, False),
                         boundary_bytes_per_cell=hexraycast.vtkHexahedralMeshBuffers
                         .GetBoundaryBytesPerCell(mesh),
                         **errors(image, truth)))
        renderer.RemoveAllViewProps()
        del mapper
    return rows


def job_walk(job, grid, volume, camera):
    """This mapper as created (2 Gauss points), its transfer function made
    transparent: every cell is crossed without integrating, so the frame is
    the walk's and the boundary searches' alone. Split against the default
    row's frame, it says where a cell step's time goes."""
    from vtkmodules.vtkRenderingCore import vtkVolume, vtkVolumeProperty

    window, renderer = job_window(job["size"], camera)
    prop = vtkVolumeProperty()
    prop.DeepCopy(volume.GetProperty())
    make_transparent(prop, grid)
    clear = vtkVolume()
    clear.SetProperty(prop)
    mapper = ray_cast_mapper(grid, "default", 2, False, CREATED_STOP)
    first, times, _ = timed_frames(window, renderer, clear, mapper, job)
    steps = mapper.GetLastNumberOfCellSteps()
    renderer.RemoveAllViewProps()
    return dict(path=path_name(mapper), first=first, median=statistics.median(times), frames=len(times),
                steps=steps, skipped=mapper.GetLastNumberOfSkippedCells(),
                ns_per_step=statistics.median(times) * os.cpu_count() / steps * 1e9 if steps else None)


def job_field_models(job, grid, volume, camera, truth, iso_truth):
    """This mapper as created (the default render mode, fp32, its own Gauss
    points and early termination) in each field model of the job, each a new
    mapper in the same window, against both exact images."""
    size = job["size"]
    window, renderer = job_window(size, camera)
    rows = []
    for key, model in job["configs"]:
        mapper = ray_cast_mapper(grid, "default")
        mapper.SetFieldModel(field_model(model))
        first, times, image = timed_frames(window, renderer, volume, mapper, job)
        against_vtk = errors(image, iso_truth)
        row = dict(key=key, method=FIELDS, model=model, path=path_name(mapper),
                   label=f"this mapper as created, {model} field",
                   gauss_points=mapper.GetNumberOfGaussPoints(), stop=mapper.GetEarlyTerminationOpacity(),
                   first=first, median=statistics.median(times), frames=len(times),
                   vtk_rmse=against_vtk["rmse"], vtk_max=against_vtk["max"], **errors(image, truth))
        if model == ISOPARAMETRIC:
            # The cells flagged at packing, and those whose two fields are over
            # half the field tolerance apart (which take VTK's interpolation).
            mesh = mapper.GetMesh()
            low, high = mesh.GetScalarRange()
            row.update(flagged_cells=mesh.GetNumberOfIsoparametricCells(),
                       differing_cells=mesh.GetNumberOfCellsWhereModelsDiffer(
                           0.5 * mapper.GetFieldTolerance() * (high - low)))
        emit(rows, row)
        renderer.RemoveAllViewProps()
        del mapper
    return rows


def peer_mapper(kind, grid):
    """(mapper, property converter or None, setup seconds, cell count, GPU bytes/cell, note)."""
    from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter
    from vtkmodules.vtkRenderingVolume import (vtkProjectedTetrahedraMapper,
                                               vtkUnstructuredGridVolumeRayCastMapper,
                                               vtkUnstructuredGridVolumeZSweepMapper)
    from vtkmodules.vtkRenderingVolumeOpenGL2 import vtkOpenGLGPUVolumeRayCastMapper

    start = time.perf_counter()
    if kind.startswith("resample"):
        resolution = int(kind.split("-")[1])
        resample, _ = resample_to_image(grid, resolution)
        mapper = vtkOpenGLGPUVolumeRayCastMapper()
        mapper.SetInputConnection(resample.GetOutputPort())
        mapper.SetScalarModeToUsePointFieldData()
        mapper.SelectScalarArray(grid.GetPointData().GetScalars().GetName())
        mapper._keep = resample
        sys.path.insert(0, HERE)
        from MapperBenchmark import image_property
        return (mapper, image_property, time.perf_counter() - start, None,
                4.0 * resolution ** 3 / grid.GetNumberOfCells(),
                f"{resolution}^3 texture, 4 B per sample")
    tets = vtkDataSetTriangleFilter()
    tets.SetInputData(grid)
    tets.Update()
    mapper = {"pt": vtkProjectedTetrahedraMapper,
              "bunyk": vtkUnstructuredGridVolumeRayCastMapper,
              "zsweep": vtkUnstructuredGridVolumeZSweepMapper}[kind.replace("-fix", "")]()
    mapper.SetInputConnection(tets.GetOutputPort())
    mapper._keep = tets
    converter = workaround_property if kind.endswith("-fix") else None
    ntets = tets.GetOutput().GetNumberOfCells()
    if kind == "pt":
        return mapper, converter, time.perf_counter() - start, ntets, None, "streamed each frame"
    return mapper, converter, time.perf_counter() - start, ntets, 0.0, "CPU mapper"


PEER_LABELS = {
    "pt": ("projected tetrahedra", "vtkProjectedTetrahedraMapper"),
    "bunyk": ("Bunyk", "vtkUnstructuredGridVolumeRayCastMapper (Bunyk), as is"),
    "bunyk-fix": ("Bunyk + workaround", "vtkUnstructuredGridVolumeRayCastMapper (Bunyk), opacity nodes in colour"),
    "zsweep": ("Z-sweep", "vtkUnstructuredGridVolumeZSweepMapper, as is"),
    "zsweep-fix": ("Z-sweep + workaround", "vtkUnstructuredGridVolumeZSweepMapper, opacity nodes in colour"),
}


def job_peer(job, grid, volume, camera, truth):
    """A VTK peer: first frame over black (setup included), one over white
    (for alpha; also a timed frame after warm-up), more over black."""
    from hexraycast import scenes
    from vtkmodules.vtkRenderingCore import vtkVolume

    kind = job["kind"]
    size = job["size"]
    window, renderer = job_window(size, camera)
    mapper, converter, setup, ntets, gpu_bytes, note = peer_mapper(kind, grid)
    v = vtkVolume()
    v.SetProperty(converter(volume.GetProperty()) if converter else volume.GetProperty())
    v.SetMapper(mapper)
    renderer.RemoveAllViewProps()
    renderer.AddVolume(v)
    first = scenes.timed_render(window) + setup
    black = window_rgb(window, size)
    renderer.SetBackground(1, 1, 1)
    times = [scenes.timed_render(window)]
    white = window_rgb(window, size)
    renderer.SetBackground(0, 0, 0)
    if times[0] < job["budget"]:
        times += more_frames(window, first, job["max_frames"] - 1, job["budget"] - times[0])
        black = window_rgb(window, size)
    alpha = 1.0 - (white - black).mean(axis=-1)
    image = np.concatenate([black, alpha[..., None]], axis=-1)
    keep_image(job, kind, image)
    if kind.startswith("resample"):
        method, label = "resample + GPU ray cast", f"vtkResampleToImage {kind.split('-')[1]}^3 + vtkGPUVolumeRayCastMapper"
    else:
        method, label = PEER_LABELS[kind]
    error = errors(image, truth)
    rows = []
    emit(rows, dict(key=kind, method=method, label=label, first=first, median=statistics.median(times),
                    frames=len(times), setup=setup, tets=ntets, bytes_per_cell=gpu_bytes,
                    bytes_note=note, rmse_8bit=error["rmse"], **error))
    return rows


def worker(job):
    """Runs one job and prints its result as the last line (JSON)."""
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
    import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401

    grid = load_case(job["case"])
    volume, camera = scene(grid)
    if job["kind"] == "renderer":  # the OpenGL renderer's name alone (want_renderer)
        result = None
    elif job["kind"] in TRUTH_MODELS:
        result = job_truth(job, grid, volume, camera, TRUTH_MODELS[job["kind"]])
    else:
        truth = np.load(truth_path(job))
        if job["kind"] == "cpu":
            result = job_cpu(job, grid, volume, camera, truth)
        elif job["kind"] == "gpu":
            result = job_gpu(job, grid, volume, camera, truth)
        elif job["kind"] == "walk":
            result = job_walk(job, grid, volume, camera)
        elif job["kind"] == "field-models":
            result = job_field_models(job, grid, volume, camera, truth,
                                      np.load(truth_path(job, ISOPARAMETRIC)))
        else:
            result = job_peer(job, grid, volume, camera, truth)
    out = {"result": result, "cells": grid.GetNumberOfCells(),
           "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}
    if job.get("want_renderer"):
        from hexraycast import scenes
        window, _ = shared_data.shared_offscreen_window(job["size"], job["size"])
        window.Render()  # a context to report (the renderer job has drawn nothing before)
        caps = window.ReportCapabilities()
        out["renderer"] = caps.split("OpenGL renderer string:")[-1].split("\n")[0].strip()
    print("RESULT " + json.dumps(out), flush=True)


# ---------------------------------------------------------------------------
# The driver

def run_job(job, limit, log):
    """Runs `job` in a subprocess; returns (output or None, wall seconds,
    failure text or None, the rows it finished before a failure)."""
    start = time.perf_counter()
    command = [sys.executable, os.path.abspath(__file__), "--worker", json.dumps(job)]

    def finished_rows(stdout):
        if isinstance(stdout, bytes):
            stdout = stdout.decode(errors="replace")
        return [json.loads(line[4:]) for line in (stdout or "").splitlines() if line.startswith("ROW ")]

    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=limit)
    except subprocess.TimeoutExpired as stopped:
        return (None, time.perf_counter() - start, f"stopped at the {limit:.0f} s job limit",
                finished_rows(stopped.stdout))
    wall = time.perf_counter() - start
    lines = [line for line in done.stdout.splitlines() if line.startswith("RESULT ")]
    if done.returncode != 0 or not lines:
        tail = " ".join((done.stderr or "").strip().splitlines()[-2:])[-300:]
        return None, wall, f"exit status {done.returncode}: {tail}", finished_rows(done.stdout)
    return json.loads(lines[-1][len("RESULT "):]), wall, None, []


def gpu_configs(smoke, reduced=False):
    if smoke:
        combos = [(1, False, "local"), (5, False, "local"), (5, True, "local"), (3, False, "global")]
    elif reduced:
        combos = [(n, False, "local") for n in range(1, 6)] + [(3, True, "local"), (5, True, "local"),
                                                               (1, False, "global"), (3, False, "global")]
    else:
        combos = [(n, d, f) for d in (False, True) for f in ("local", "global") for n in range(1, 6)]
    # Early termination off: the error is the integration's alone. VTK's
    # customary stop at opacity 0.99 is measured apart, as a speed setting.
    configs = [[f"gpu-{'fp64' if d else 'fp32'}-{f}-{n}", n, d, f, 1.0] for n, d, f in combos]
    configs += [[f"gpu-{'fp64' if d else 'fp32'}-local-3-et0.99", 3, d, "local", 0.99]
                for d in ((False,) if smoke else (False, True))]
    # What a user gets (the default render mode) and the CPU path forced, as
    # the mapper is created (its default early termination).
    configs += [[f"{mode}-fp32-local-{n}", n, False, "local", CREATED_STOP, mode]
                for mode in ("default", "cpu") for n in ((2,) if smoke else (2, 3))]
    # Level of detail, as VTK's ray-cast mappers offer it: one ray every
    # 2 or 4 pixels, the image stretched over the window (the equal-error
    # view may take it where the peer's error permits).
    configs += [[f"default-fp32-local-2-lod{d}", 2, False, "local", CREATED_STOP, "default", d]
                for d in ((2,) if smoke else (2, 4))]
    groups = {}
    for c in configs:  # one subprocess per precision, frame and path (they differ only in the shader)
        groups.setdefault((c[2], c[3], c[5] if len(c) > 5 else "gpu"), []).append(c)
    return list(groups.values())


def plan(case, size, smoke):
    """The jobs of one case and size, in order. At 512^2 and in the scale
    series a reduced set (REDUCED_TEXT) keeps the run within its budget, and
    above 512^2 a smaller one (LARGE_TEXT)."""
    reduced = not smoke and (size > 256 or case in SCALE_CASES)
    large = not smoke and size > 512
    jobs = [{"kind": "truth"}]
    if not large:
        jobs += [{"kind": "cpu", "configs": [["cpu-adaptive", "adaptive", 0], ["cpu-gauss-3", "gauss", 3]]}]
    groups = gpu_configs(smoke, reduced)
    if large:  # the default mapper and the CPU path forced: the GPU path on llvmpipe is left out
        groups = [g for g in groups if len(g[0]) > 5 and g[0][5] in ("default", "cpu")]
    jobs += [{"kind": "gpu", "configs": group} for group in groups]
    jobs += [{"kind": "walk"}]
    peers = ["pt", "bunyk", "bunyk-fix", "zsweep", "zsweep-fix"]
    if smoke:
        peers += ["resample-64"]
    elif large:
        peers = ["pt", "bunyk-fix", "resample-64", "resample-128"]
    elif reduced:
        peers = ["pt", "bunyk", "bunyk-fix", "resample-64", "resample-128"]
    else:
        peers += ["resample-64", "resample-128"] + (["resample-256"] if case in RESAMPLE_256_CASES else [])
    jobs += [{"kind": p} for p in peers]
    if size <= FIELD_MODEL_SIZE:
        # Last, so that the jobs above run as they would without them.
        jobs += [{"kind": "truth-iso"},
                 {"kind": "field-models", "configs": [["fields-fitted", FITTED],
                                                      ["fields-isoparametric", ISOPARAMETRIC]]}]
    for job in jobs:
        job.update(case=case, size=size)
    return jobs


REDUCED_TEXT = (
    "At 512^2 and in the scale series (256^2 only) a reduced set runs: this mapper in fp32 local frame "
    "with 1 to 5 Gauss points and early termination 0.99 at 3, fp64 local frame with 3 and 5, the seed's "
    "global coefficients (fp32) with 1 and 3; the CPU reference; projected tetrahedra, Bunyk as is and "
    "with the workaround, resampling at 64^3 and 128^3. Z-sweep (tens of seconds a frame at 256^2 on "
    "meshes above about 20,000 cells) and resampling at 256^3 run at 256^2 only; 256^3 resampling "
    "(about a minute a case on this machine, whatever the image size) only on the blunt fin, the "
    "combustor and hydrogen. The field models (VTK's exact image and the mapper as created in each model) "
    "run at 256^2 only, in the scale series too: at 512^2 VTK's exact image alone takes about four times "
    "as long (SampleStructGrid's took 26 s at 256^2 on this machine, so about the 100 s job limit at "
    "512^2), which would add some 5 minutes and take the run past about 95 minutes; at 256^2 the two "
    "jobs add about 2.")


LARGE_TEXT = (
    "Above 512^2 (1024^2: the shared meshes and the mixed lattice) a smaller set runs: this mapper as "
    "created (the default render mode) and the CPU path forced, each with 2 and 3 Gauss points and the "
    "default with level of detail 2 and 4; projected tetrahedra, Bunyk with the workaround, resampling "
    "at 64^3 and 128^3. The GPU path forced is left out there: on llvmpipe it is slower "
    "than the CPU path at 512^2 (2.6 to 4.4 times in the run at 607ebc6), so its nine configurations would "
    "take the jobs past their limit; the "
    "CPU reference's timing rows are left out too (its exact image is still made).")


def job_name(job):
    """A job's name, distinct within a case and size: the time predictions
    and --reuse look jobs up by it."""
    if job["kind"] == "gpu":
        c = job["configs"][0]
        mode = c[5] if len(c) > 5 else "gpu"  # the path: GPU forced, CPU forced, or the default
        return f"{mode}-{'fp64' if c[2] else 'fp32'}-{c[3]}"
    return job["kind"]


def predicted_seconds(job, history, case, size, cells):
    """The wall time a job is expected to take, from the same job on the same
    mesh at a smaller size, or (scale series) on a smaller lattice: its time
    per configuration scaled by pixels and cells. None when there is no such
    job: meshes differ too much (peeling passes, depth) to predict one from another."""
    best = None
    configs = len(job.get("configs", [1]))
    for (name, other, s, c), per_config in history.items():
        related = other == case or (other in SCALE_CASES and case in SCALE_CASES)
        if name == job_name(job) and related and s <= size and c <= cells:
            # resampling costs per sample, not per cell: scale it by pixels only
            scale = (size / s) ** 2 * (1.0 if name.startswith("resample") else cells / c)
            if best is None or scale < best[0]:
                best = (scale, per_config * scale * configs)
    return None if best is None else best[1]


def run_cases(cases, sizes, args, log):
    """Runs every job of every case; returns the records."""
    records, history = [], {}
    renderer = None
    previous = {}  # jobs measured by an earlier, interrupted invocation (--reuse)
    if args.reuse:
        for r in json.load(open(args.reuse)):
            # Measured jobs (rows, or the walk's result) and jobs stopped at
            # their limit are kept; a stopped job's configurations that it
            # finished come in a record of their own, before its failure.
            if not r.get("reused") and r["case"] in cases and ("rows" in r or "walk" in r or "failed" in r):
                previous.setdefault((r["case"], r["size"], r["job"]), []).append(r)
    for case in cases:
        for size in sizes:
            if case in SCALE_CASES and size > args.scale_size:
                continue
            cells = None
            iso_truth = True  # the field models' job needs the isoparametric exact image
            for job in plan(case, size, args.smoke):
                job.update(cache=args.cache, max_frames=args.frames, budget=args.budget)
                name = job_name(job)
                model = TRUTH_MODELS.get(job["kind"])
                if model and os.path.exists(truth_path(job, model)) and not args.fresh:
                    records.append(dict(case=case, size=size, job=name, cached=True,
                                        **json.load(open(truth_path(job, model) + ".json"))))
                    cells = records[-1]["cells"]
                    continue
                if job["kind"] == "field-models" and not iso_truth:
                    records.append(dict(case=case, size=size, job=name,
                                        skipped="skipped: no isoparametric exact image"))
                    log(f"{case} {size} {name}: {records[-1]['skipped']}")
                    continue
                limit = args.job_limit * (2 if job["kind"] == "gpu" else 1)
                reused = previous.get((case, size, name))
                if reused:
                    for r in reused:
                        records.append(dict(r, reused=True))
                        if r.get("cells"):
                            cells = r["cells"]
                            history[(name, case, size, cells)] = r["wall"] / len(job.get("configs", [1]))
                    log(f"{case} {size} {name}: reused from the earlier invocation")
                    continue
                guess = predicted_seconds(job, history, case, size, cells or 1) if cells else None
                if guess is not None and guess > limit and not args.smoke:
                    records.append(dict(case=case, size=size, job=name, skipped=
                                        f"skipped: predicted {guess:.0f} s from the smaller case, "
                                        f"over the {limit:.0f} s job limit"))
                    log(f"{case} {size} {name}: {records[-1]['skipped']}")
                    if job["kind"] == "truth-iso":
                        iso_truth = False
                    continue
                job["want_renderer"] = renderer is None and job["kind"] == "gpu"
                out, wall, failure, partial = run_job(job, limit, log)
                per_config = wall / len(job.get("configs", [1]))
                if failure:
                    if cells and failure.startswith("stopped"):
                        history[(name, case, size, cells)] = per_config  # larger: predicted over the limit
                    if partial:
                        failure += (f" after {len(partial)} of {len(job.get('configs', [1]))} "
                                    "configurations (those are kept; peak RSS not known)")
                        records.append(dict(case=case, size=size, job=name, wall=wall, cells=cells,
                                            peak_rss_mib=float("nan"), rows=partial))
                    records.append(dict(case=case, size=size, job=name, failed=failure, wall=wall))
                    log(f"{case} {size} {name}: FAILED {failure}")
                    if job["kind"] == "truth":
                        break
                    if job["kind"] == "truth-iso":
                        iso_truth = False
                    continue
                cells = out["cells"]
                history[(name, case, size, cells)] = per_config
                renderer = renderer or out.get("renderer")
                record = dict(case=case, size=size, job=name, wall=wall, cells=cells,
                              peak_rss_mib=out["peak_rss_mib"])
                if model:
                    record.update(out["result"])
                    with open(truth_path(job, model) + ".json", "w") as f:
                        json.dump({k: record[k] for k in ("cells", "seconds", "covered",
                                                          "reference_bytes_per_cell")}, f)
                elif job["kind"] == "walk":
                    record["walk"] = out["result"]  # not a configuration: no rows, no front
                else:
                    record["rows"] = out["result"]
                records.append(record)
                log(f"{case} {size} {name}: {wall:.1f} s")
                with open(os.path.join(args.cache, "results-partial.json"), "w") as f:
                    json.dump(records, f)
    if renderer is None and records:  # every job reused: ask for the renderer's name on its own
        out, _, _, _ = run_job(dict(kind="renderer", case=records[0]["case"], size=records[0]["size"],
                                    want_renderer=True), args.job_limit, log)
        renderer = out.get("renderer") if out else None
    return records, renderer


# ---------------------------------------------------------------------------
# Analysis and report

def measured_rows(records, case, size):
    """Every measured configuration of a case and size, with its job's peak RSS."""
    rows = []
    for r in records:
        if r["case"] == case and r["size"] == size and "rows" in r:
            for row in r["rows"]:
                rows.append(dict(row, peak_rss_mib=r["peak_rss_mib"], job=r["job"], cells=r["cells"]))
    return rows


def rows_of(records, case, size):
    """The configurations of a case and size measured against the exact
    image: all but the field models' rows, which have a second exact image of
    their own (field_model_rows)."""
    return [r for r in measured_rows(records, case, size) if r["method"] != FIELDS]


def field_model_rows(records, case, size):
    """The field models' rows of a case and size, by field model."""
    return {r["model"]: r for r in measured_rows(records, case, size) if r["method"] == FIELDS}


def pareto(rows):
    """The configurations not dominated in (median frame time, RGB RMSE); the
    adaptive CPU reference, which is the yardstick itself, is left out."""
    candidates = [r for r in rows if r["key"] != "cpu-adaptive"]
    front = []
    for r in candidates:
        dominated = any(o is not r and o["median"] <= r["median"] and o["rmse"] <= r["rmse"]
                        and (o["median"] < r["median"] or o["rmse"] < r["rmse"]) for o in candidates)
        if not dominated:
            front.append(r)
    return sorted(front, key=lambda r: r["median"])


def summary(rows):
    """Per case: this mapper's configurations on the front; its most accurate
    configuration against the fastest peer at equal or lower error (or the
    most accurate peer); and its fastest configuration at or below the most
    accurate peer's error against that peer."""
    front = pareto(rows)
    ours = [r for r in rows if r["method"] == GPU]
    peers = [r for r in rows if r["method"] not in (GPU, CPU)]
    if not ours or not peers:
        return None
    best = min(ours, key=lambda r: (r["rmse"], r["median"]))
    at_or_below = [p for p in peers if p["rmse"] <= best["rmse"]]
    if at_or_below:
        peer, how = min(at_or_below, key=lambda r: r["median"]), "fastest peer at equal or lower error"
    else:
        peer, how = min(peers, key=lambda r: r["rmse"]), "no peer reaches it; the most accurate peer"
    accurate_peer = min(peers, key=lambda r: r["rmse"])
    matching = [r for r in ours if r["rmse"] <= accurate_peer["rmse"]]
    fastest_ours = min(matching, key=lambda r: r["median"]) if matching else None
    gpu_front = pareto([r for r in rows if r["method"] != CPU])
    return dict(front=[r for r in front if r["method"] in (GPU, CPU)], full_front=front, best=best,
                gpu_front=[r for r in gpu_front if r["method"] == GPU],
                peer=peer, how=how, accurate_peer=accurate_peer, fastest_ours=fastest_ours)


def fmt(x, digits=3):
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    if x == 0:
        return "0"
    if abs(x) < 1e-2 or abs(x) >= 1e4:
        return f"{x:.2e}"
    return f"{x:.{digits}g}"


def twin_step_ns(row, rows):
    """A GPU-path row's nanoseconds per cell step per core, from the cell
    steps the CPU path counted in the same view: the GPU path counts none,
    and its GLSL twin of the walk crosses the same cells (ties apart). Taken
    from a CPU-path row of the same case and size at full resolution with the
    same early termination (the steps do not depend on the Gauss rule or the
    coefficient frame); None for other rows or without such a row."""
    if row.get("method") != GPU or row.get("path") != "GPU":
        return None
    stop = row["key"].partition("-et")[2]
    counted = sorted((r for r in rows if r.get("path") == "CPU" and r.get("ns_per_step")
                      and "-lod" not in r["key"] and r["key"].partition("-et")[2] == stop),
                     key=lambda r: r["key"])
    if not counted:
        return None
    cpu = counted[0]  # its steps = median x cores / ns per step
    return cpu["ns_per_step"] * row["median"] / cpu["median"]


def config_table(rows):
    lines = ["| configuration | first frame s | median frame s (frames) | ns per cell step per core "
             "| RGB RMSE | RGB max | alpha RMSE "
             "| RGB RMSE, 8-bit window | B/cell | peak RSS MiB | notes |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (METHOD_ORDER.index(r["method"]), r["key"])):
        notes = []
        if r.get("tets"):
            notes.append(f"{r['tets']:,} tets")
        if r.get("setup") is not None:
            notes.append(f"setup {r['setup']:.2f} s in first frame")
        if r.get("passes") and r["passes"] > 1:
            notes.append(f"{r['passes']} passes")
        if r.get("truncated"):
            notes.append(f"{r['truncated']} truncated rays")
        b = r.get("bytes_per_cell")
        bytes_text = f"{b:.1f} ({r['bytes_note']})" if b is not None else r.get("bytes_note", "-")
        steps = r.get("ns_per_step")  # the CPU path counts its cell steps
        twin = None if steps else twin_step_ns(r, rows)
        lines.append(f"| {r['label']} | {fmt(r['first'])} | {fmt(r['median'])} ({r['frames']}) | "
                     f"{f'{steps:.0f}' if steps else f'{twin:.0f}*' if twin else '-'} | "
                     f"{fmt(r['rmse'])} | {fmt(r['max'])} | {fmt(r['alpha_rmse'])} | "
                     f"{fmt(r.get('rmse_8bit'))} | {bytes_text} | {r['peak_rss_mib']:.0f} | "
                     f"{'; '.join(notes)} |")
    return lines


TARGET_PEERS = ("pt", "bunyk", "bunyk-fix", "zsweep", "zsweep-fix")
TARGET_STEP_NS = 70.0  # the fastest-path issue's cell step on the blunt fin at 256^2, 2 Gauss points
TARGET_RMSE = 1e-5


def walk_of(records, case, size):
    """The walk job's result for a case and size (job_walk), or None."""
    found = [r["walk"] for r in records if r["case"] == case and r["size"] == size and "walk" in r]
    return found[0] if found else None


def target_lines(records, cases, sizes, summaries):
    """The "Targets" section: the mapper as created (2 Gauss points) against
    the fastest of projected tetrahedra, Bunyk and Z-sweep of the same run,
    at every case and size; its cell step split into the walk (the walk
    job's frame per step) and the rest; the blunt fin's step against 70 ns;
    and the equal-error view, from the summaries."""
    lines = ["## Targets of the fastest-path issue", "",
             "The mapper as created (`default-fp32-local-2`) against the fastest of projected "
             "tetrahedra, Bunyk and Z-sweep (as they are or with the workaround) in the same run. "
             "*Walk*: the same mapper with a transparent transfer function (every cell crossed "
             "without integrating: the exit tests, the boundary searches and the loop), per cell "
             "step it counted; *integration*: the rest of the default row's step. *Needs*: how many "
             "times faster the default frame would have to be to beat that peer. *Step the peer "
             "allows*: the peer's frame per core, divided by the default row's counted cell steps (the "
             "cost a step would have to come down to for the default frame to equal the peer's).", "",
             "| case | size | default s (path) | RGB RMSE | fastest peer s | peer / default | ns per step "
             "per core | walk ns | integration ns | step the peer allows ns | faster than every peer |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    met, missed, unmeasured, accurate, total, walk_shares, above = [], [], [], 0, 0, [], []
    allowed = []
    for c in cases:
        for size in sizes:
            rows = {r["key"]: r for r in rows_of(records, c, size)}
            default = rows.get("default-fp32-local-2")
            peers = [rows[k] for k in TARGET_PEERS if k in rows]
            if default is None:
                continue
            if not peers:
                unmeasured.append((c, size))
                lines.append(f"| {case_title(c)} | {size} | {fmt(default['median'])} "
                             f"({default.get('path', '?')}) | {fmt(default['rmse'])} | none measured "
                             "(see *Failures, skips and limits*) | - | - | - | - | - | - |")
                continue
            peer = min(peers, key=lambda r: r["median"])
            ratio = peer["median"] / default["median"]
            total += 1
            accurate += default["rmse"] <= TARGET_RMSE
            (met if ratio > 1.0 else missed).append((c, size, ratio))
            step = default.get("ns_per_step")
            walk = walk_of(records, c, size)
            walk_ns = walk["ns_per_step"] if walk and walk.get("path") == "CPU" else None
            rest = step - walk_ns if step and walk_ns else None
            if rest is not None and rest < 0:
                above.append(f"{case_title(c)} at {size}^2")
                rest = None
            elif rest is not None:
                walk_shares.append(walk_ns / step)
            allows = step * ratio if step else None
            if allows and ratio <= 1.0:
                allowed.append((allows, step, c, size))
            lines.append(f"| {case_title(c)} | {size} | {fmt(default['median'])} ({default.get('path', '?')}) | "
                         f"{fmt(default['rmse'])} | {peer['key']} {fmt(peer['median'])} | {ratio:.2f}x | "
                         f"{f'{step:.0f}' if step else '-'} | {f'{walk_ns:.0f}' if walk_ns else '-'} | "
                         f"{f'{rest:.0f}' if rest else '-'} | {f'{allows:.0f}' if allows else '-'} | "
                         f"{'yes' if ratio > 1.0 else f'no: needs {1.0 / ratio:.2f}x'} |")
    if not total:
        return []
    lines.append("")
    lines.append(f"- Faster than every peer in {len(met)} of {total} (case, size) pairs; RGB RMSE at most "
                 f"{TARGET_RMSE:g} in {accurate} of {total}.")
    for size in sizes:
        lost = [f"{case_title(c)} ({1.0 / ratio:.2f}x)" for c, s, ratio in missed if s == size]
        if lost:
            lines.append(f"- {size}^2, missed (the speed-up each would need): {', '.join(lost)}.")
    if allowed:
        allows, step, c, size = min(allowed)
        lines.append(f"- To beat every peer measured, a step would have to cost at most {allows:.0f} ns per core "
                     f"({case_title(c)} at {size}^2, now {step:.0f}: {step / allows:.1f} times less); where "
                     f"it loses, the peers allow {min(a for a, *_ in allowed):.0f} to "
                     f"{max(a for a, *_ in allowed):.0f} ns.")
    blunt = {r["key"]: r for r in rows_of(records, "bluntfin", 256)}.get("default-fp32-local-2")
    if blunt and blunt.get("ns_per_step"):
        step = blunt["ns_per_step"]
        lines.append(f"- The blunt fin's cell step at 256^2: {step:.0f} ns per core against "
                     f"{TARGET_STEP_NS:.0f}: " + ("met." if step <= TARGET_STEP_NS else
                                                  f"missed by {step / TARGET_STEP_NS:.1f} times."))
    if unmeasured:
        lines.append("- No peer measured (each predicted over its job limit): " +
                     ", ".join(f"{case_title(c)} at {size}^2" for c, size in unmeasured) + ".")
    if walk_shares:
        walk_shares.sort()
        lines.append(f"- Where a step's time goes: the walk is {walk_shares[0]:.0%} to {walk_shares[-1]:.0%} "
                     f"of it (median {statistics.median(walk_shares):.0%}), the integration the rest.")
    if above:
        lines.append("- The walk job's step came out above the default row's (no split; the two are "
                     "separate frames, and these are frames of 10 to 30 ms): "
                     + ", ".join(above) + ".")
    views = [(k, sm) for k, sm in summaries.items() if sm.get("fastest_ours")]
    if views:
        ratios = [sm["accurate_peer"]["median"] / sm["fastest_ours"]["median"] for _, sm in views]
        lines.append(f"- Equal-error view (this mapper's fastest configuration at or below the most accurate "
                     f"peer's error): faster in {sum(r > 1.0 for r in ratios)} of {len(ratios)}, "
                     f"{min(ratios):.2f}x to {max(ratios):.2f}x.")
    return lines + [""]


def field_model_lines(records, cases, sizes):
    """The "Field models" section: this mapper as created in each field
    model, side by side, against the exact image of each."""
    table = [(c, s, field_model_rows(records, c, s)) for c in cases for s in sizes]
    table = [(c, s, models) for c, s, models in table if models]
    if not table:
        return []
    created = next(iter(table[0][2].values()))
    paths = "/".join(sorted({r["path"] for _, _, models in table for r in models.values()}))
    lines = ["## Field models", "",
             "The isoparametric model (`SetFieldModel(ISOPARAMETRIC_FIELD)`) is VTK's own interpolation, "
             "trilinear in each cell's parametric coordinates as `vtkProbeFilter` finds it; the fitted model "
             "(`FITTED_FIELD`, the default, and every row above) is the same only in affine cells "
             "(parallelepipeds, affine wedges, tetrahedra: Documentation/FieldModels.md). Each row is this mapper as created (the default render mode, "
             f"here its {paths} path; fp32, {created['gauss_points']} Gauss points, early termination "
             f"{created['stop']:g}) in each model, both in one job: its median frame time, its RGB RMSE "
             "against the fitted exact image (the report's) and against VTK's (the CPU reference, adaptive, "
             "in the isoparametric model), and the time ratio of the two models; *cells* are those where the "
             "models differ and, in brackets, those over half the field tolerance apart, which take VTK's "
             "interpolation. These rows are on no front and in no other table.", "",
             "| case | size | cells where the models differ (over half the tolerance) | fitted: median s | "
             "fitted against the fitted exact image | fitted against VTK's | isoparametric: median s | "
             "isoparametric against the fitted exact image | isoparametric against VTK's | "
             "time ratio isoparametric / fitted | VTK's exact image s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for c, s, models in table:
        fitted, iso = models.get(FITTED), models.get(ISOPARAMETRIC)

        def value(row, key):
            return fmt(row[key]) if row else "-"

        cells = (f"{iso['flagged_cells']:,} of {iso['cells']:,} ({iso['differing_cells']:,})" if iso else "-")
        ratio = f"{iso['median'] / fitted['median']:.2f}" if iso and fitted else "-"
        truth = next((r for r in records if r["case"] == c and r["size"] == s and r.get("job") == "truth-iso"
                      and "seconds" in r), None)
        truth_text = (f"{truth['seconds']:.2f}{' (cached)' if truth.get('cached') else ''}" if truth else "-")
        lines.append(f"| {case_title(c)} | {s} | {cells} | {value(fitted, 'median')} | {value(fitted, 'rmse')} | "
                     f"{value(fitted, 'vtk_rmse')} | {value(iso, 'median')} | {value(iso, 'rmse')} | "
                     f"{value(iso, 'vtk_rmse')} | {ratio} | {truth_text} |")
    return lines + [""]


def log_log_axes(ax, xlabel, ylabel, title):
    """A plot's axes on log scales, labelled and titled, with a light grid."""
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", lw=0.3, alpha=0.5)


def plot_case(rows_by_size, case, path):
    """Log-log frame time against RGB RMSE, every configuration a point, each
    method's own Pareto front as a line, one panel per image size."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sizes = sorted(rows_by_size)
    fig, axes = plt.subplots(1, len(sizes), figsize=(5.2 * len(sizes), 4.2), squeeze=False)
    colours = dict(zip(METHOD_ORDER, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    floor = 1e-13
    for ax, size in zip(axes[0], sizes):
        rows = rows_by_size[size]
        for method in METHOD_ORDER:
            mine = [r for r in rows if r["method"] == method]
            if not mine:
                continue
            xs = [r["median"] for r in mine]
            ys = [max(r["rmse"], floor) for r in mine]
            marker = {GPU: "o", CPU: "s"}.get(method, "^")
            ax.scatter(xs, ys, s=18, marker=marker, color=colours[method], label=method, zorder=3)
            own = pareto([r for r in mine])
            if len(own) > 1:
                ax.step([r["median"] for r in own], [max(r["rmse"], floor) for r in own],
                        where="post", color=colours[method], lw=0.8, alpha=0.7)
        front = pareto(rows)
        ax.plot([r["median"] for r in front], [max(r["rmse"], floor) for r in front], "k--", lw=0.8,
                label="Pareto front (all)")
        log_log_axes(ax, "median frame time, s (llvmpipe)", "RGB RMSE against the exact image",
                     f"{case_title(case)}, {size}x{size}")
    axes[0][0].legend(fontsize=6.5, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def plot_differences(case, size, cache, path):
    """The exact image and kept renders, each with its |error| heat map (largest channel, log)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    truth = np.load(os.path.join(cache, f"truth-{case}-{size}.npy"))
    shown = []
    for key in KEEP:
        p = os.path.join(cache, "images", f"{case}-{size}-{key}.npy")
        if os.path.exists(p):
            shown.append((key, np.load(p)))
    if not shown:
        return False
    fig, axes = plt.subplots(2, len(shown) + 1, figsize=(1.9 * (len(shown) + 1), 4.0), squeeze=False)
    axes[0][0].imshow(np.clip(truth[::-1, :, :3], 0, 1))
    axes[0][0].set_title("exact (adaptive)", fontsize=7)
    axes[1][0].axis("off")
    image = None
    for i, (key, img) in enumerate(shown, start=1):
        axes[0][i].imshow(np.clip(img[::-1, :, :3], 0, 1))
        axes[0][i].set_title(key, fontsize=7)
        diff = np.abs(img[..., :3] - truth[..., :3]).max(axis=-1)[::-1]
        image = axes[1][i].imshow(np.maximum(diff, 1e-9), norm=LogNorm(1e-7, 1.0), cmap="inferno")
    for ax in axes.ravel():
        ax.set_xticks([])
        ax.set_yticks([])
    fig.colorbar(image, ax=list(axes[1]), fraction=0.02, pad=0.01, label="|RGB error|")
    fig.savefig(path, dpi=72)
    plt.close(fig)
    return True


def plot_scaling(records, cases, sizes, path):
    """Frame time and first-frame / packing time against cell count (scale
    series) and frame time against image size (every data case)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    picks = {"gpu-fp32-local-3": "this mapper fp32 3 Gauss", "gpu-fp64-local-3": "this mapper fp64 3 Gauss",
             "pt": "projected tetrahedra", "bunyk-fix": "Bunyk + workaround",
             "zsweep-fix": "Z-sweep + workaround", "resample-128": "resample 128^3",
             "cpu-gauss-3": "CPU reference Gauss 3"}
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.0))
    scale = [c for c in cases if c in SCALE_CASES]
    for key, label in picks.items():
        pts = [(r["cells"], r["median"], r["first"]) for c in scale
               for r in rows_of(records, c, min(sizes)) if r["key"] == key]
        if pts:
            axes[0].plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=label, ms=3)
            axes[1].plot([p[0] for p in pts], [p[2] for p in pts], "o-", label=label + " (first frame)", ms=3)
    packing = [(r["cells"], r["packing"]) for c in scale for r in rows_of(records, c, min(sizes))
               if r["key"] == "gpu-fp32-local-3"]
    if packing:
        axes[1].plot([p[0] for p in packing], [p[1] for p in packing], "k--", label="packing alone", ms=3)
    for ax, title in ((axes[0], "median frame time"), (axes[1], "first frame / packing")):
        log_log_axes(ax, "cells", "s", f"{title}, scale series, {min(sizes)}^2")
        ax.legend(fontsize=6)
    data = [c for c in cases if c not in SCALE_CASES]
    low, high = sorted(sizes)[:2] if len(sizes) > 1 else (sizes[0], sizes[0])  # most keys run at both
    for key, label in picks.items():
        ratios = []
        for c in data:
            t = {}
            for s in sizes:
                for r in rows_of(records, c, s):
                    if r["key"] == key:
                        t[s] = r["median"]
            if low in t and high in t:
                ratios.append(t[high] / t[low])
        if ratios:
            axes[2].scatter([label] * len(ratios), ratios, s=12)
    axes[2].axhline((high / low) ** 2, color="k", lw=0.6, ls="--", label="pixel ratio")
    axes[2].set_ylabel(f"median frame time {high}^2 / {low}^2")
    axes[2].set_title("image-size scaling, one point per data case", fontsize=9)
    axes[2].tick_params(axis="x", labelrotation=35, labelsize=6)
    axes[2].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def bytes_table(records, cases, size):
    """Bytes per cell: this mapper (fp32, fp64), the seed's 248 B, and this
    mapper's layout applied to a 5- and a 6-tetrahedra subdivision."""
    out = []
    for c in cases:
        rows = {r["key"]: r for r in rows_of(records, c, size)}
        fp32, fp64 = rows.get("gpu-fp32-local-1"), rows.get("gpu-fp64-local-1")
        if fp32 is None:
            continue
        q = fp32["faces_per_cell"]
        shared = fp32["point_bytes_per_cell"] + fp32["boundary_bytes_per_cell"]
        five = 5 * TET_CELL_BYTES + shared
        six = 6 * TET_CELL_BYTES + shared
        tets = rows.get("pt", {}).get("tets")
        out.append(dict(case=c, cells=fp32.get("cells"), fp32=fp32["bytes_per_cell"],
                        fp64=fp64["bytes_per_cell"] if fp64 else None, seed=SEED_BYTES_PER_CELL,
                        five=five, six=six, q=q, tets_per_cell=(tets / cells_of(records, c)) if tets else None))
    return out


def cells_of(records, case):
    return next(r["cells"] for r in records if r["case"] == case and "cells" in r)


def plot_bytes(table, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 3.6))
    names = [case_title(t["case"]).split(" (")[0] for t in table]
    x = np.arange(len(table))
    series = [("this mapper fp32", "fp32"), ("this mapper fp64", "fp64"), ("seed (248 B)", "seed"),
              ("5 tetrahedra, same layout", "five"), ("6 tetrahedra, same layout", "six")]
    width = 0.16
    for i, (label, key) in enumerate(series):
        ax.bar(x + (i - 2) * width, [t[key] or 0 for t in table], width, label=label)
    ax.set_xticks(x)
    ax.set_xticklabels(names, rotation=25, fontsize=7, ha="right")
    ax.set_ylabel("GPU bytes per hexahedron")
    ax.legend(fontsize=7, ncol=3)
    ax.grid(True, axis="y", lw=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def machine_lines(args, renderer, load_start, load_end, wall):
    import vtkmodules
    from vtkmodules.vtkCommonCore import vtkVersion

    cpu = "unknown CPU"
    for line in open("/proc/cpuinfo"):
        if line.startswith("model name"):
            cpu = line.split(":", 1)[1].strip()
            break
    try:
        paraview = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "paraview"], capture_output=True,
                                  text=True).stdout.strip() or "unknown"
    except OSError:
        paraview = "unknown"
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip()
    # The report's own files (written before this header) do not count.
    output = os.path.relpath(os.path.abspath(args.output), ROOT)
    inside = not output.startswith("..") and not os.path.isabs(output)
    dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--untracked-files=no", "--", "."]
                           + ([f":(exclude){output}"] if inside else []),
                           capture_output=True, text=True).stdout.strip()
    return [
        f"- Machine: {platform.node()}, {cpu}, {os.cpu_count()} CPU cores, no GPU: OpenGL is "
        f"{renderer or 'unknown'} (Mesa llvmpipe). Absolute times are an emulated GPU; the ratios "
        "measured side by side within a case are what count.",
        f"- The machine was shared with other work during the run: load average "
        f"(/proc/loadavg) {load_start} at the start, {load_end} at the end.",
        f"- VTK {vtkVersion.GetVTKVersion()} (from ParaView {paraview}, Debian package), Python "
        f"{platform.python_version()}, {platform.platform()}.",
        f"- Commit {commit}{' (with uncommitted changes)' if dirty else ''}; run took {wall / 60:.1f} min "
        f"wall; `VTK_SMP_BACKEND_IN_USE={os.environ.get('VTK_SMP_BACKEND_IN_USE', 'default')}`.",
    ]


def write_report(records, cases, sizes, args, renderer, load_start, load_end, wall):
    """report.md, results.json and the PNGs under args.output."""
    out = args.output
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "results.json"), "w") as f:
        json.dump(records, f, indent=0)
    lines = ["# Speed against error: this mapper and VTK's unstructured-grid volume mappers", ""]
    lines += ["Generated by `Utilities/Benchmarks/SpeedErrorReport.py" + (" --smoke" if args.smoke else "")
              + "` (see its docstring and Documentation/SpeedAgainstError.md). Real measurements from one run; nothing is "
              "edited by hand.", ""]
    lines += machine_lines(args, renderer, load_start, load_end, wall)
    reused = [r for r in records if r.get("reused")]
    if reused:
        fresh = sum(1 for r in records if not r.get("reused") and not r.get("cached") and "wall" in r)
        lines.append(f"- The run was made in two invocations: {len(reused)} job records "
                     f"({', '.join(sorted({r['case'] for r in reused}))}) come from an earlier one and were "
                     f"kept (`--reuse`), {fresh} jobs were measured by this one; the wall time and the load "
                     "above are this invocation's." + (f" {args.reuse_why}" if args.reuse_why else ""))
    lines.append("")
    lines += method_text(args) + [""]

    lines += ["## Summary: the Pareto front per case", "",
              "Front: configurations (all methods, the adaptive CPU reference excepted) not dominated "
              "in (median frame time, RGB RMSE). *Best of this mapper* is its most accurate "
              "configuration; the time ratio is the peer's median frame time over this mapper's. "
              "*Equal-error view*: this mapper's fastest configuration whose error is at or below the "
              "most accurate peer's.", "",
              "| case | size | this project on the front (all methods) | this mapper on the front without "
              "the CPU reference | best of this mapper (s, RMSE) | peer compared | "
              "peer (s, RMSE) | time ratio peer / this | equal-error view |",
              "|---|---|---|---|---|---|---|---|---|"]
    summaries = {}
    for c in cases:
        for s in sizes:
            rows = rows_of(records, c, s)
            if not rows:
                continue
            sm = summary(rows)
            if sm is None:
                continue
            summaries[(c, s)] = sm
            front = ", ".join(r["key"].replace("gpu-", "") for r in sm["front"]) or "none"
            gpu_front = ", ".join(r["key"].replace("gpu-", "") for r in sm["gpu_front"]) or "none"
            b, p = sm["best"], sm["peer"]
            fo, ap = sm["fastest_ours"], sm["accurate_peer"]
            equal = (f"{fo['key'].replace('gpu-', '')} {fmt(fo['median'])} s vs {ap['key']} "
                     f"{fmt(ap['median'])} s: {ap['median'] / fo['median']:.2f}x" if fo else "-")
            lines.append(f"| {case_title(c)} | {s} | {front} | {gpu_front} | {b['key'].replace('gpu-', '')} "
                         f"({fmt(b['median'])}, {fmt(b['rmse'])}) | {p['label']} ({sm['how']}) | "
                         f"({fmt(p['median'])}, {fmt(p['rmse'])}) | {p['median'] / b['median']:.2f} | "
                         f"{equal} |")
    lines += ["", "Configuration keys: `fp32-local-3` = this mapper, single precision, 3 Gauss points, "
              "local frame; `global` = the seed's global coefficients.", ""]
    lines += target_lines(records, cases, sizes, summaries)
    lines += field_model_lines(records, cases, sizes)

    failures = [r for r in records if "failed" in r or "skipped" in r]
    lines += ["## Failures, skips and limits", ""]
    if failures:
        for r in failures:
            lines.append(f"- {case_title(r['case'])}, {r['size']}^2, `{r['job']}`: "
                         f"{r.get('failed') or r.get('skipped')}")
    else:
        lines.append("- none")
    lines.append("")

    table = bytes_table(records, cases, min(sizes))
    if table:
        plot_bytes(table, os.path.join(out, "bytes-per-cell.png"))
        lines += ["## Bytes per cell", "",
                  "This mapper's GPU layout (`vtkHexahedralMeshBuffers::GetBytesPerCell`; fp64 doubles "
                  "the coefficients and the points) against the seed's 248 B and this mapper's layout applied "
                  "to tetrahedra (a model, not a measured mapper: per tetrahedron a linear field, 4 "
                  f"neighbours, 4 point indices and a flag byte, {TET_CELL_BYTES} B; the same points and "
                  "boundary bytes). q is the faces per hexahedron. "
                  "`vtkDataSetTriangleFilter` gives the tetrahedra per cell in the last column. "
                  "The resampling peer's texture is N^3 x 4 B per case (in its rows); Bunyk and Z-sweep "
                  "run on the CPU; projected tetrahedra stream their triangles every frame.", "",
                  "![bytes per cell](bytes-per-cell.png)", "",
                  "| case | cells | faces/cell | fp32 B | fp64 B | seed B | 5 tets B | 6 tets B | tets/cell (filter) |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for t in table:
            lines.append(f"| {case_title(t['case'])} | {cells_of(records, t['case']):,} | {t['q']:.2f} | "
                         f"{t['fp32']:.1f} | {fmt(t['fp64'])} | {t['seed']:.0f} | {t['five']:.0f} | "
                         f"{t['six']:.0f} | {fmt(t['tets_per_cell'])} |")
        lines.append("")

    if len(sizes) > 1 or any(c in SCALE_CASES for c in cases):
        plot_scaling(records, cases, sizes, os.path.join(out, "scaling.png"))
        lines += ["## Scaling", "", "![scaling](scaling.png)", ""]
        scale = [c for c in cases if c in SCALE_CASES]
        if scale:
            lines += [f"Scale series at {min(sizes)}^2 (synthetic box lattices, wave field):", "",
                      "| case | configuration | packing / setup s | first frame s | median frame s | RGB RMSE | peak RSS MiB |",
                      "|---|---|---|---|---|---|---|"]
            for c in scale:
                for r in sorted(rows_of(records, c, min(sizes)),
                                key=lambda r: (METHOD_ORDER.index(r["method"]), r["key"])):
                    setup = r.get("packing", r.get("setup"))
                    lines.append(f"| {case_title(c)} | {r['label']} | {fmt(setup)} | {fmt(r['first'])} | "
                                 f"{fmt(r['median'])} | {fmt(r['rmse'])} | {r['peak_rss_mib']:.0f} |")
            lines.append("")

    lines += ["## Per case", ""]
    for c in cases:
        by_size = {s: rows_of(records, c, s) for s in sizes if rows_of(records, c, s)}
        if not by_size:
            continue
        lines += [f"### {case_title(c)}", ""]
        truths = [r for r in records if r["case"] == c and r.get("job") == "truth" and "seconds" in r]
        for t in truths:
            lines.append(f"- {t['size']}^2: {t['cells']:,} cells, {t['covered']:.0%} of pixels covered; "
                         f"exact image (adaptive 1e-10) {t['seconds']:.2f} s"
                         f"{' (cached from an earlier run)' if t.get('cached') else ''}.")
        lines.append("")
        png = f"pareto-{c}.png"
        plot_case(by_size, c, os.path.join(out, png))
        lines += [f"![frame time against error, {c}]({png})", ""]
        for s, rows in by_size.items():
            sm = summaries.get((c, s))
            lines += [f"#### {s}x{s}", ""]
            if sm:
                lines.append("Pareto front (all methods): " +
                             ", ".join(f"{r['label']} ({fmt(r['median'])} s, {fmt(r['rmse'])})"
                                       for r in sm["full_front"]) + ".")
                lines.append("")
            lines += config_table(rows) + [""]
        size = min(by_size)
        png = f"differences-{c}-{size}.png"
        if plot_differences(c, size, args.cache, os.path.join(out, png)):
            lines += [f"Renders and |error| heat maps at {size}x{size} (largest RGB channel, log scale; "
                      "rows bottom to top as in VTK):", "", f"![differences, {c}]({png})", ""]
    with open(os.path.join(out, "report.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    return summaries


def method_text(args):
    return [
        "## Method", "",
        "- Same window size, camera and transfer function for every mapper of a case "
        "(`scenes.data_volume`: a blue-white-red colour map with 3 nodes, an opacity ramp with 4 "
        "nodes, unit distance 5 % of the largest extent; `scenes.make_camera`, azimuth 40, "
        "elevation 25, zoom 1.2). One off-screen window per size, multisampling off.",
        "- Exact image: the CPU reference in ADAPTIVE mode, tolerance 1e-10, computed once per case "
        "and size and cached under the build folder (`--cache`).",
        "- Field models (their own section): a second exact image, the same CPU reference in the "
        "isoparametric model (`SetFieldModel(ISOPARAMETRIC_FIELD)`, whose cubics ADAPTIVE mode holds "
        "within 1e-12 of the range of VTK's field), cached alike; and this mapper as created in each model, "
        "one after the other in one job, so that their frame times are taken side by side. Both jobs run "
        "under the budget below.",
        "- Errors over all pixels against the exact image, on float images: this mapper's float "
        "capture; the CPU reference's double image; the peers' 8-bit window read as float, drawn "
        "over black (premultiplied colour) and over white, alpha = 1 - (white - black) averaged over "
        "the channels. 8-bit rounding alone costs the peers an RMSE of up to about 1.1e-3 on covered "
        "pixels; the column *8-bit window* gives this mapper's window on the same footing.",
        f"- Times: *first frame* = a new mapper's first render, packing (this mapper), "
        "tetrahedralisation (projected tetrahedra, Bunyk, Z-sweep) or resampling included; *median* "
        f"= the median of the frames after it, at most {args.frames}, fewer (at least one) once they "
        f"have taken {args.budget:g} s. A peer's over-white frame is one of them. *ns per cell step "
        "per core*: the median frame times the machine's cores over the cell steps the CPU path "
        "counted in that frame; for the GPU path (which counts none; marked \\*), over the steps the "
        "CPU path counted in the same view with the same early termination (the GLSL twin of the "
        "walk crosses the same cells, ties apart), and on llvmpipe the cores are the CPU's.",
        "- Memory: GPU bytes per cell (see below); peak resident memory (ru_maxrss) of the "
        "subprocess that ran the method. Each peer, the CPU reference, and each precision and frame "
        "of this mapper (its 5 Gauss rules, which differ only in the shader) ran in a subprocess of "
        "its own: the figure includes Python, VTK, the mesh and llvmpipe (whose \"GPU\" memory is "
        "process memory).",
        "- Peers: `vtkDataSetTriangleFilter` tetrahedra for `vtkProjectedTetrahedraMapper`, "
        "`vtkUnstructuredGridVolumeRayCastMapper` (Bunyk) and `vtkUnstructuredGridVolumeZSweepMapper`; "
        "`vtkResampleToImage` at 64^3, 128^3 and 256^3 and `vtkGPUVolumeRayCastMapper` with the "
        "opacity converted to its per-unit-distance convention (1 - exp(-node)), so that every "
        "mapper integrates the same extinction.",
        "- **Z-sweep and Bunyk** integrate with `vtkUnstructuredGridPartialPreIntegration`, which "
        "takes the colour nodes and only the first opacity node as control points (its loop stops at "
        "`range[0]`), so their opacity between colour nodes is wrong for this transfer function "
        "(opacity nodes at 30 % and 70 % of the range, colour nodes at 0, 50 %, 100 %). They are "
        "measured as they are and with the workaround: every opacity node repeated in the colour "
        "function with the colour it has there (the transfer function itself is unchanged).",
        f"- Budget: each job (subprocess) is stopped at {args.job_limit:g} s ({2 * args.job_limit:g} s "
        "for this mapper's, which run 5 or 6 configurations; the configurations a stopped job finished "
        "are kept). A job whose wall time, "
        "predicted from the same job on the same mesh at a smaller size, or on a smaller lattice of the "
        "scale series (its time per configuration scaled by pixels and cells), exceeds "
        "that limit is skipped and listed below. The scale series runs at "
        f"{args.scale_size}^2 only. The adaptive CPU reference, the yardstick, is not on the fronts.",
        "- " + REDUCED_TEXT,
        "- " + LARGE_TEXT,
        "- The walk (the *Targets* section): the mapper as created with a transparent transfer function, "
        "one job per case and size, its median frame per cell step it counted.",
        "- Early termination is off (opacity 1.0) for this mapper and the CPU reference, as in the exact "
        "image, so that their error is the integration's; VTK's customary stop at 0.99 is measured as "
        "its own configuration (`-et0.99`), a speed setting, and the mapper as created (`default-`, "
        f"`cpu-`: its default {CREATED_STOP:g}). The peers have no such setting here.",
        "- Level of detail: the mapper as created with 2 Gauss points and an image sample distance of "
        + ("2 (`-lod2`: one ray every 2 pixels" if args.smoke else
           "2 and 4 (`-lod2`, `-lod4`: one ray every 2 or 4 pixels") + ", the image stretched over the window, "
        "as `vtkUnstructuredGridVolumeRayCastMapper`'s `ImageSampleDistance`). Its float capture has one "
        "value a ray, so its error is that of its 8-bit window, measured as the peers' is (over black); "
        "the equal-error view may take it where the peer's error permits.",
    ]


def smoke_checks(records, args):
    """The CI smoke test: report files exist and the numbers are finite and sane."""
    problems = []
    for name in ("report.md", "results.json"):
        if not os.path.isfile(os.path.join(args.output, name)):
            problems.append(f"missing {name}")
    report = os.path.join(args.output, "report.md")
    if os.path.isfile(report) and "## Field models" not in open(report).read():
        problems.append("report.md has no Field models section")
    pngs = [n for n in os.listdir(args.output) if n.endswith(".png")]
    if len(pngs) < 2:
        problems.append(f"only {len(pngs)} PNG files")
    rows = {r["key"]: r for r in rows_of(records, records[0]["case"], records[0]["size"])}
    for r in rows.values():
        for k in ("first", "median", "rmse", "max"):
            if not (isinstance(r[k], float) and math.isfinite(r[k]) and r[k] >= 0):
                problems.append(f"{r['key']} {k} = {r[k]}")
        if r["method"] != CPU and not r["median"] > 0:
            problems.append(f"{r['key']} has a zero frame time")
    try:
        if not rows["gpu-fp64-local-5"]["rmse"] < rows["gpu-fp32-local-1"]["rmse"]:
            problems.append("fp64 5 Gauss is not more accurate than fp32 1 Gauss")
        if not rows["cpu-adaptive"]["rmse"] < 1e-12:
            problems.append(f"adaptive reference against itself: {rows['cpu-adaptive']['rmse']}")
        for key in ("pt", "bunyk", "bunyk-fix", "resample-64", "default-fp32-local-2-lod2"):
            if not rows[key]["rmse"] < 0.5:
                problems.append(f"{key} RMSE {rows[key]['rmse']} is not sane")
    except KeyError as missing:
        problems.append(f"configuration {missing} not measured")
    # The walk job: its cells crossed without integrating (the transparent
    # transfer function made every cell invisible; a step of zero length, at
    # a face or an edge, is neither integrated nor skipped), and the section
    # written.
    walk = walk_of(records, records[0]["case"], records[0]["size"])
    if walk is None:
        problems.append("the walk job did not run")
    elif walk["path"] == "CPU" and not (walk["steps"] > 0 and walk["skipped"] >= 0.99 * walk["steps"]):
        problems.append(f"walk job: {walk['skipped']} of {walk['steps']} cell steps skipped")
    if os.path.isfile(report) and "## Targets of the fastest-path issue" not in open(report).read():
        problems.append("report.md has no Targets section")
    # The plan above 512^2 (LARGE_TEXT), which the smoke run does not reach.
    large = plan("hexa", 1024, False)
    kinds = [j["kind"] for j in large]
    modes = {c[5] for j in large if j["kind"] == "gpu" for c in j["configs"] if len(c) > 5}
    forced_gpu = [c[0] for j in large if j["kind"] == "gpu" for c in j["configs"] if len(c) <= 5]
    if kinds[0] != "truth" or "walk" not in kinds or "cpu" in kinds or forced_gpu or modes != {"default", "cpu"}:
        problems.append(f"the 1024^2 plan is not LARGE_TEXT's: {kinds}, modes {modes}, GPU forced {forced_gpu}")
    if [k for k in kinds if k not in ("truth", "gpu", "walk")] != ["pt", "bunyk-fix", "resample-64", "resample-128"]:
        problems.append(f"the 1024^2 plan's peers: {kinds}")
    # The field models: both measured and finite, and where the two fields
    # differ (the default smoke case, a jittered lattice, in every cell) the
    # isoparametric model nearer its own exact image than the fitted one.
    models = field_model_rows(records, records[0]["case"], records[0]["size"])
    for model in (FITTED, ISOPARAMETRIC):
        if model not in models:
            problems.append(f"field model {model} not measured")
            continue
        for k in ("first", "median", "rmse", "vtk_rmse"):
            value = models[model][k]
            if not (isinstance(value, float) and math.isfinite(value) and value >= 0):
                problems.append(f"field model {model} {k} = {value}")
        if not models[model]["median"] > 0:
            problems.append(f"field model {model} has a zero frame time")
    iso = models.get(ISOPARAMETRIC)
    if iso and records[0]["case"].startswith("jittered") and not iso["differing_cells"] > 0:
        problems.append("no cell of the jittered lattice takes VTK's interpolation")
    if iso and iso["differing_cells"] > 0 and not iso["vtk_rmse"] < iso["rmse"]:
        problems.append(f"isoparametric model: RMSE {iso['vtk_rmse']} against its exact image, not below "
                        f"{iso['rmse']} against the fitted one")
    failed = [r for r in records if "failed" in r]
    if failed:
        problems.append(f"failed jobs: {[(r['job'], r['failed']) for r in failed]}")
    return problems


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    parser.add_argument("--smoke", action="store_true",
                        help="one small jittered lattice at 64^2, a few configurations")
    parser.add_argument("--output", default=os.path.join(ROOT, "Documentation", "SpeedErrorReport"))
    parser.add_argument("--cache", default=os.path.join(ROOT, "build", "speed-error-cache"),
                        help="exact images and kept renders (not committed)")
    parser.add_argument("--cases", nargs="*", default=None)
    parser.add_argument("--sizes", type=int, nargs="*", default=None)
    parser.add_argument("--scale-size", type=int, default=256)
    parser.add_argument("--frames", type=int, default=3, help="most frames after the first")
    parser.add_argument("--budget", type=float, default=0.6, help="seconds of frames after the first")
    parser.add_argument("--job-limit", type=float, default=100.0,
                        help="seconds per subprocess (twice that for this mapper's jobs)")
    parser.add_argument("--fresh", action="store_true", help="recompute cached exact images")
    parser.add_argument("--reuse", help="results-partial.json of an interrupted run: its finished jobs "
                        "are kept, not measured again (the report says which)")
    parser.add_argument("--reuse-why", default=None, help="why the earlier invocation's jobs were kept (a "
                        "sentence for the report)")
    args = parser.parse_args()
    if args.worker:
        worker(json.loads(args.worker))
        return 0
    if args.smoke:
        cases = args.cases or ["jittered16"]  # distorted cells: the two field models differ
        sizes = args.sizes or [64]
        args.frames = min(args.frames, 2)
        args.scale_size = max(sizes)
        args.fresh = True
    else:
        cases = args.cases or DATA_CASES + MIXED_CASES + SCALE_CASES
        sizes = args.sizes or [256, 512, 1024]
    args.output = os.path.abspath(args.output)
    args.cache = os.path.abspath(args.cache)
    os.makedirs(args.cache, exist_ok=True)
    os.environ.setdefault("VTK_SMP_BACKEND_IN_USE", "STDThread")
    load_start = open("/proc/loadavg").read().strip()
    start = time.perf_counter()

    def log(text):
        print(f"[{time.perf_counter() - start:7.1f} s] {text}", flush=True)

    records, renderer = run_cases(cases, sizes, args, log)
    wall = time.perf_counter() - start
    load_end = open("/proc/loadavg").read().strip()
    summaries = write_report(records, cases, sizes, args, renderer, load_start, load_end, wall)
    for (c, s), sm in summaries.items():
        log(f"{c} {s}: front {[r['key'] for r in sm['front']]}; best {sm['best']['key']} "
            f"vs {sm['peer']['key']}: {sm['peer']['median'] / sm['best']['median']:.2f}x")
    log(f"report: {os.path.join(args.output, 'report.md')}")
    if args.smoke:
        problems = smoke_checks(records, args)
        for p in problems:
            print("SMOKE CHECK FAILED:", p)
        return 1 if problems else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
