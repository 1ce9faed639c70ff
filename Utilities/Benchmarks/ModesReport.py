#!/usr/bin/env python3
"""Each rendering mode's frame time next to composite on the same case, and
each peer's error where VTK has a peer: the speed-against-error report's
section on the modes and meshes its sweep does not cover
(Documentation/SpeedErrorReport/modes.md).

    DISPLAY=:92 PYTHONPATH=build/lib/python3.11/dist-packages /usr/bin/python3 \\
        Utilities/Benchmarks/ModesReport.py [--size 256] [--cases notch mixed24 can bluntfin hydrogen] \\
        [--output Documentation/SpeedErrorReport/modes.md]

Cases are the report's (SpeedErrorReport.load_case: shared_data.load names, a
vector array's magnitude, mixedN for the mixed lattice), with its camera (azimuth 40, elevation 25, zoom 1.2) and
transfer function (scenes.data_volume); the can is drawn by its point field
and by its cell array EQPS. This mapper as a user gets it (the default
render mode, which takes the CPU path on a software rasterizer), 2 Gauss
points, iso-surfaces at 0.3 and 0.6 of the range and shaded; medians of the
frames after the first, cell steps counted.

The peers, where VTK has one:
- composite, point or cell data: vtkProjectedTetrahedraMapper (and Bunyk,
  which reads point scalars only) on vtkDataSetTriangleFilter's output; RGB
  RMSE of the 8-bit window against the exact image (the CPU path, adaptive),
  next to this mapper's float capture's.
- maximum and minimum intensity: VTK's unstructured-grid mappers have none;
  vtkResampleToImage at 128^3 and vtkGPUVolumeRayCastMapper's projection is
  the way to one. Measured on a gray ramp of opacity 1 (the window holds the
  value): the largest and mean |value - exact| against the exact
  projection (the CPU path in double precision), in units of the range; this mapper's float
  capture (ProjectedScalar) against the same. Grid points outside the mesh
  resample to 0, which a minimum sees where the mesh is not convex.
- iso-surfaces: no VTK volume mapper draws the iso-surfaces of an
  unstructured grid; the geometric way (vtkContourFilter) is compared on
  hydrogen in Documentation/IsoSurfaces/hydrogen.md.
"""

import argparse
import os
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from MapperBenchmark import errors, run  # noqa: E402
from SpeedErrorReport import load_case  # noqa: E402

import hexraycast  # noqa: E402
from hexraycast import scenes  # noqa: E402
from hexraycast.numpy_support import image_to_rgba  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402
from vtkmodules.vtkCommonDataModel import vtkImageData  # noqa: E402
from vtkmodules.vtkFiltersCore import vtkResampleToImage  # noqa: E402
from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter  # noqa: E402
from vtkmodules.vtkRenderingCore import vtkVolume  # noqa: E402
from vtkmodules.vtkRenderingVolume import (vtkProjectedTetrahedraMapper,  # noqa: E402
                                           vtkUnstructuredGridVolumeRayCastMapper)
from vtkmodules.vtkRenderingVolumeOpenGL2 import vtkOpenGLGPUVolumeRayCastMapper  # noqa: E402
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Testing", "Python"))
import shared_data  # noqa: E402  (the sample meshes, with the tests)
from report import print_and_write  # noqa: E402

MODES = [  # label, blend mode, surface normal mode
    ("composite", 0, 1),
    ("maximum intensity", 1, 1),
    ("minimum intensity", 2, 1),
    ("iso-surfaces, exact normals", 5, 0),
    ("iso-surfaces, smooth normals", 5, 1),
    ("composite with iso-surfaces, smooth normals", 32, 1),
]
RESAMPLING = 128


class Case:
    """One mesh and scalar selection, its camera, transfer function and window."""

    def __init__(self, name, size, frames, cell_array=None):
        self.name, self.size, self.frames, self.cell_array = name, size, frames, cell_array
        self.grid = load_case(name)  # a vector array's magnitude, as the report takes it
        bounds = self.grid.GetBounds()
        if cell_array:
            self.range = self.grid.GetCellData().GetArray(cell_array).GetRange()
            self.volume = vtkVolume()
            self.volume.SetProperty(scenes.make_property(self.range, 0.05 * (bounds[1] - bounds[0])))
        else:
            self.range = self.grid.GetPointData().GetScalars().GetRange()
            self.volume = scenes.data_volume(self.grid)
        low, high = self.range
        iso = self.volume.GetProperty().GetIsoSurfaceValues()
        iso.SetValue(0, low + 0.3 * (high - low))
        iso.SetValue(1, low + 0.6 * (high - low))
        self.volume.GetProperty().ShadeOn()
        self.camera = scenes.make_camera(bounds, 40.0, 25.0, 1.2)
        self.window, self.renderer = shared_data.shared_offscreen_window(size, size)
        self.renderer.SetBackground(0.0, 0.0, 0.0)
        self.renderer.SetActiveCamera(self.camera)

    @property
    def title(self):
        scalars = f"cell array {self.cell_array}" if self.cell_array else "point field"
        return f"{self.name}, {scalars} ({self.grid.GetNumberOfCells():,} cells)"

    def select(self, mapper):
        if self.cell_array:
            mapper.SetScalarModeToUseCellFieldData()
            mapper.SelectScalarArray(self.cell_array)

    def exact(self, blend=0, prop=None, double=True):
        """The CPU path's image: adaptive for composite, in double precision."""
        mapper = hexraycast.vtkHexahedralReferenceMapper()
        mapper.SetInputData(self.grid)
        self.select(mapper)
        mapper.SetBlendMode(blend)
        mapper.SetUseDoublePrecision(double)
        if blend == 0:
            mapper.SetIntegrationModeToAdaptive()
        volume = vtkVolume()
        volume.SetProperty(prop or self.volume.GetProperty())
        image = vtkImageData()
        mapper.RenderImage(volume, self.camera, self.size, self.size, image)
        return image

    def ours(self, blend, normals, prop=None):
        """This mapper as created with the mode set: median frame, the float
        capture, the mapper."""
        mapper = hexraycast.vtkHexahedralRayCastMapper()
        mapper.SetInputData(self.grid)
        self.select(mapper)
        mapper.SetBlendMode(blend)
        mapper.SetSurfaceNormalMode(normals)
        mapper.SetNumberOfGaussPoints(2)
        mapper.CaptureFloatImageOn()
        volume = vtkVolume()
        volume.SetProperty(prop or self.volume.GetProperty())
        volume.SetMapper(mapper)
        _, median, _ = run(self.window, self.renderer, volume, self.size, self.frames)
        return median, mapper.GetFloatImage(), mapper

    def peer(self, mapper, prop):
        volume = vtkVolume()
        volume.SetProperty(prop)
        volume.SetMapper(mapper)
        _, median, rgb = run(self.window, self.renderer, volume, self.size, self.frames)
        return median, rgb


def mode_rows(case):
    """Each mode of this mapper: label, median s, cell steps, B per cell, path."""
    rows = []
    for label, blend, normals in MODES:
        median, _, mapper = case.ours(blend, normals)
        path = "CPU" if mapper.GetLastUsedRenderMode() == mapper.CPURenderMode else "GPU"
        rows.append((label, median, mapper.GetLastNumberOfCellSteps(), mapper.GetLastBytesPerCell(), path))
    return rows


def composite_rows(case):
    """Composite against the exact image: this mapper and the tetrahedral peers."""
    truth = image_to_rgba(case.exact())
    median, captured, _ = case.ours(0, 1)
    rows = [("this mapper, default, fp32, 2 Gauss points", median, errors(image_to_rgba(captured)[..., :3], truth)[0],
             "float capture")]
    tets = vtkDataSetTriangleFilter()
    tets.SetInputData(case.grid)
    tets.Update()
    peers = [("vtkProjectedTetrahedraMapper", vtkProjectedTetrahedraMapper())]
    if not case.cell_array:
        peers.append(("vtkUnstructuredGridVolumeRayCastMapper (Bunyk)", vtkUnstructuredGridVolumeRayCastMapper()))
    for label, mapper in peers:
        mapper.SetInputConnection(tets.GetOutputPort())
        if case.cell_array:
            mapper.SetScalarModeToUseCellFieldData()
            mapper.SelectScalarArray(case.cell_array)
        median, rgb = case.peer(mapper, case.volume.GetProperty())
        rows.append((label, median, errors(rgb, truth)[0], "8-bit window"))
    if case.cell_array:
        rows.append(("vtkUnstructuredGridVolumeRayCastMapper (Bunyk)", None, None,
                     "no peer: it reads point scalars only"))
    return rows


def deviation(values, exact, covered):
    """The largest and mean |value - exact| over the covered pixels."""
    difference = np.abs(values[covered] - exact[covered])
    return difference.max(), difference.mean()


def projection_rows(case):
    """Maximum and minimum intensity on a gray ramp: this mapper and the
    resampling peer against the exact projection."""
    low, high = case.range
    prop = scenes.gray_ramp_property((low, high))
    resample = vtkResampleToImage()
    resample.SetInputDataObject(case.grid)
    resample.SetSamplingDimensions(RESAMPLING, RESAMPLING, RESAMPLING)
    start = time.perf_counter()
    resample.Update()
    resampling = time.perf_counter() - start
    image = resample.GetOutput()
    name = case.cell_array or case.grid.GetPointData().GetScalars().GetName()
    image.GetPointData().SetActiveScalars(name)
    rows = []
    for blend, label in ((1, "maximum"), (2, "minimum")):
        exact_image = case.exact(blend, prop)
        exact = (vtk_to_numpy(exact_image.GetPointData().GetArray("ProjectedScalar")) - low) / (high - low)
        covered = vtk_to_numpy(exact_image.GetPointData().GetArray("ProjectedDepth")) >= 0
        median, captured, _ = case.ours(blend, 1, prop)
        values = (vtk_to_numpy(captured.GetPointData().GetArray("ProjectedScalar")) - low) / (high - low)
        rows.append((f"{label}: this mapper, default, fp32", median, *deviation(values, exact, covered),
                     "float capture"))
        gpu = vtkOpenGLGPUVolumeRayCastMapper()
        gpu.SetInputData(image)
        gpu.SetBlendMode(blend)
        median, rgb = case.peer(gpu, prop)
        # The window's gray is the value on the ramp.
        rows.append((f"{label}: vtkResampleToImage {RESAMPLING}^3 + vtkGPUVolumeRayCastMapper", median,
                     *deviation(rgb[..., 0].ravel(), exact, covered),
                     f"8-bit window; resampling {resampling:.2f} s, not in the frame"))
    return rows


def section(case):
    lines = [f"### {case.title}", "", "| mode | median frame s | against composite | cell steps | B per cell | path |",
             "|---|---|---|---|---|---|"]
    rows = mode_rows(case)
    composite = rows[0][1]
    for label, median, steps, bytes_per_cell, path in rows:
        lines.append(f"| {label} | {median:.3f} | {median / composite:.2f}x | {steps:,} | {bytes_per_cell:.0f} | {path} |")
    lines += ["", "| composite | median frame s | RGB RMSE | measured on |", "|---|---|---|---|"]
    for label, median, rmse, source in composite_rows(case):
        lines.append(f"| {label} | {'-' if median is None else f'{median:.3f}'} | "
                     f"{'-' if rmse is None else f'{rmse:.2e}'} | {source} |")
    lines += ["", "| projection | median frame s | largest error | mean error | measured on |",
              "|---|---|---|---|---|"]
    for label, median, largest, mean, source in projection_rows(case):
        lines.append(f"| {label} | {median:.3f} | {largest:.2e} | {mean:.2e} | {source} |")
    lines += ["", "Iso-surfaces: no VTK volume mapper has a peer (see the module's docstring).", ""]
    return lines


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--frames", type=int, default=4)
    parser.add_argument("--cases", nargs="*", default=["notch", "mixed24", "can", "can:EQPS", "bluntfin",
                                                        "hydrogen"])
    parser.add_argument("--output", default=None)
    args = parser.parse_args()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    start = time.perf_counter()
    lines = ["## Modes and mixed meshes", "",
             f"At {args.size}x{args.size}, commit {commit}, {os.cpu_count()} cores "
             f"(`Utilities/Benchmarks/ModesReport.py`; its docstring gives the method). A projection's "
             "errors are |value - exact| in units of the data's range, over the pixels the mesh covers.", ""]
    for spec in args.cases:
        name, _, cell_array = spec.partition(":")
        case = Case(name, args.size, args.frames, cell_array or None)
        lines += section(case)
        print("\n".join(lines[-40:]), flush=True)
    lines.append(f"Run time {time.perf_counter() - start:.0f} s.")
    print_and_write(lines, args.output)


if __name__ == "__main__":
    main()
