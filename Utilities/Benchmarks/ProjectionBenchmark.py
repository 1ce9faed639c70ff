"""Maximum intensity projection: how much of the maximum sampling loses.

This mapper's projection is exact: in each cell the largest value of the
field's cubic along the ray, at an end or an extremum. VTK's unstructured
mappers have no MIP; the way to one is to resample onto a grid and use
vtkGPUVolumeRayCastMapper's MIP, which samples each ray. This script measures
what that loses, against the exact projection (this module's CPU path in
double precision, its ProjectedScalar):

- hydrogen.vti (a voxel grid, as hexahedra for this mapper): VTK's GPU ray
  caster on the image itself, at sample distances of 1, 1/2 and 1/4 voxel,
  so only the sampling along the ray differs;
- the blunt fin: resampled to 64^3, 128^3 and 256^3 (vtkResampleToImage),
  then VTK's GPU ray caster at its default sample distance.

The colour map is a gray ramp over the data's range with opacity 1, so the
8-bit window holds the projected value (to 1/255 of the range). Each row
gives the median frame time, the value lost against the exact projection
(largest, mean, and the share of covered pixels losing more than 1 % of the
range), in units of the range.

    /usr/bin/python3 Utilities/Benchmarks/ProjectionBenchmark.py [--size N] [--output FILE]
"""

import argparse
import os
import sys
import subprocess
import time

import numpy as np

import hexraycast
from hexraycast import scenes
from hexraycast.numpy_support import window_to_rgb
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkIOXML import vtkXMLImageDataReader
from vtkmodules.vtkRenderingCore import vtkVolume
from vtkmodules.vtkRenderingVolumeOpenGL2 import vtkOpenGLGPUVolumeRayCastMapper
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Testing", "Python"))
import shared_data  # noqa: E402  (the sample meshes, with the tests)
from report import path_name, print_and_write, resample_to_image  # noqa: E402


def frames(window, renderer, mapper, prop, camera, count=5):
    volume = vtkVolume()
    volume.SetProperty(prop)
    volume.SetMapper(mapper)
    renderer.RemoveAllViewProps()
    renderer.AddVolume(volume)
    renderer.SetActiveCamera(camera)
    times = [scenes.timed_render(window) for _ in range(count)]
    return float(np.median(times[1:])), window_to_rgb(window)[..., 0].astype(np.float64).ravel() / 255


def loss(values, exact, covered):
    lost = exact[covered] - values[covered]
    return lost.max(), lost.mean(), (lost > 0.01).mean()


def run_case(name, grid, image_inputs, size):
    """image_inputs: (label, vtkImageData or algorithm output, sample distance or None)."""
    low, high = grid.GetPointData().GetScalars().GetRange()
    prop = scenes.gray_ramp_property((low, high))
    camera = scenes.make_camera(grid.GetBounds(), 30.0, 20.0, 1.3)
    exact_mapper = hexraycast.vtkHexahedralReferenceMapper()
    exact_mapper.SetInputData(grid)
    exact_mapper.SetBlendModeToMaximumIntensity()
    image = vtkImageData()
    volume = vtkVolume()
    volume.SetProperty(prop)
    start = time.perf_counter()
    exact_mapper.RenderImage(volume, camera, size, size, image)
    exact_time = time.perf_counter() - start
    exact = (vtk_to_numpy(image.GetPointData().GetArray("ProjectedScalar")) - low) / (high - low)
    covered = vtk_to_numpy(image.GetPointData().GetArray("ProjectedDepth")) >= 0
    window, renderer = shared_data.shared_offscreen_window(size, size)
    renderer.SetBackground(0.0, 0.0, 0.0)
    rows = []
    mapper = hexraycast.vtkHexahedralRayCastMapper()
    mapper.SetInputData(grid)
    mapper.SetBlendModeToMaximumIntensity()
    mapper.CaptureFloatImageOn()
    median, _ = frames(window, renderer, mapper, prop, camera)
    ours = (vtk_to_numpy(mapper.GetFloatImage().GetPointData().GetArray("ProjectedScalar")) - low) / (high - low)
    path = path_name(mapper)
    rows.append((f"this mapper, default ({path} path), fp32", median, *loss(ours, exact, covered),
                 "float capture"))
    for label, source, distance, prepare in image_inputs:
        gpu = vtkOpenGLGPUVolumeRayCastMapper()
        if hasattr(source, "GetProducer"):
            gpu.SetInputConnection(source)
        else:
            gpu.SetInputData(source)
        gpu.SetBlendModeToMaximumIntensity()
        if distance is not None:
            gpu.AutoAdjustSampleDistancesOff()
            gpu.SetSampleDistance(distance)
        median, values = frames(window, renderer, gpu, prop, camera)
        rows.append((label, median + prepare, *loss(values, exact, covered), "8-bit window"))
    return name, grid.GetNumberOfCells(), exact_time, rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--output", default=None)
    args = parser.parse_args()
    cases = []

    reader = vtkXMLImageDataReader()
    reader.SetFileName(os.path.join(shared_data.data_folder(), "hydrogen.vti"))
    reader.Update()
    hydrogen = reader.GetOutput()
    hydrogen.GetPointData().SetActiveScalars("probability_density")
    spacing = hydrogen.GetSpacing()[0]
    cases.append(run_case("hydrogen.vti", shared_data.load("hydrogen"),
                          [(f"vtkGPUVolumeRayCastMapper on the image, sample distance {d:g} voxel",
                            hydrogen, d * spacing, 0.0) for d in (1.0, 0.5, 0.25)], args.size))

    fin = shared_data.load("bluntfin")
    inputs = []
    for n in (64, 128, 256):
        resample, elapsed = resample_to_image(fin, n)
        out = resample.GetOutput()
        out.GetPointData().SetActiveScalars(fin.GetPointData().GetScalars().GetName())
        inputs.append((f"vtkResampleToImage {n}^3 + vtkGPUVolumeRayCastMapper (resampling "
                       f"{elapsed:.2f} s, not in the frame time)", out, None, 0.0))
    cases.append(run_case("blunt fin", fin, inputs, args.size))

    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip()
    lines = [f"Maximum intensity projection at {args.size}x{args.size}, commit {commit}; value lost "
             "against the exact projection, in units of the data's range.", ""]
    for name, cells, exact_time, rows in cases:
        lines += [f"**{name}** ({cells} cells; exact projection, CPU fp64: {exact_time:.2f} s)", "",
                  "| mapper | median frame s | largest loss | mean loss | pixels losing > 1 % | measured on |",
                  "|---|---|---|---|---|---|"]
        for label, median, largest, mean, share, source in rows:
            lines.append(f"| {label} | {median:.3f} | {largest:.2e} | {mean:.2e} | {100 * share:.1f} % | {source} |")
        lines.append("")
    print_and_write(lines, args.output)


if __name__ == "__main__":
    main()
