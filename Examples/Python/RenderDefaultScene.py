#!/usr/bin/env python3
"""Render the built-in scene (a curvilinear three-quarter annulus of hexahedra
with an analytic field) with the mapper to a PNG, and print the frame time
and the path it took.

    /usr/bin/python3 Examples/Python/RenderDefaultScene.py [--output default.png] [--size 512]
        [--isosurfaces alone|inside] [--mode default|cpu|gpu] [--reference]

It needs an OpenGL 3.2 context: a display, or Xvfb (the README's command
starts one). --mode forces a path (default: the mapper picks, the CPU where
OpenGL is software). --reference renders with the CPU reference's RenderImage
instead (no window).
--isosurfaces shows three shaded iso-surfaces (at a quarter, half and three
quarters of the field's range) alone or inside the volume.
"""

import argparse
import statistics
import time

import hexraycast
from hexraycast import scenes
from hexraycast.numpy_support import image_to_rgba, write_png
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkIOImage import vtkPNGWriter
from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter


BLEND_MODES = {None: hexraycast.vtkHexahedralRayCastMapper.COMPOSITE_BLEND,
               "alone": hexraycast.vtkHexahedralRayCastMapper.ISOSURFACE_BLEND,
               "inside": hexraycast.vtkHexahedralRayCastMapper.COMPOSITE_ISOSURFACE_BLEND}


def add_isosurfaces(grid, volume):
    """Three iso-surface values on the volume property, shaded."""
    low, high = grid.GetPointData().GetScalars().GetRange()
    prop = volume.GetProperty()
    for i, fraction in enumerate((0.25, 0.5, 0.75)):
        prop.GetIsoSurfaceValues().SetValue(i, low + fraction * (high - low))
    prop.ShadeOn()


MODES = {"default": hexraycast.vtkHexahedralRayCastMapper.DefaultRenderMode,
         "cpu": hexraycast.vtkHexahedralRayCastMapper.CPURenderMode,
         "gpu": hexraycast.vtkHexahedralRayCastMapper.GPURenderMode}


def render(grid, volume, camera, size, gauss_points, frames, blend_mode, mode):
    """(window, mapper, each frame's seconds): the mapper on the path `mode`
    draws `frames` frames of the volume in an off-screen window."""
    mapper = hexraycast.vtkHexahedralRayCastMapper()
    mapper.SetRequestedRenderMode(MODES[mode])
    mapper.SetInputData(grid)
    mapper.SetNumberOfGaussPoints(gauss_points)
    mapper.SetBlendMode(blend_mode)
    volume.SetMapper(mapper)
    window, _ = scenes.offscreen_window(volume, camera, size, size)
    times = [scenes.timed_render(window) for _ in range(frames)]
    return window, mapper, times


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default="default.png")
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--gauss-points", type=int, default=3)
    parser.add_argument("--frames", type=int, default=5)
    parser.add_argument("--mode", choices=sorted(MODES), default="default", help="the path")
    parser.add_argument("--reference", action="store_true", help="use the CPU reference")
    parser.add_argument("--isosurfaces", choices=["alone", "inside"],
                        help="show iso-surfaces alone or inside the volume")
    args = parser.parse_args()

    grid, volume, camera = scenes.default_scene()
    if args.isosurfaces:
        add_isosurfaces(grid, volume)
    blend_mode = BLEND_MODES[args.isosurfaces]
    if args.reference:
        mapper = hexraycast.vtkHexahedralReferenceMapper()
        mapper.SetInputData(grid)
        mapper.SetNumberOfGaussPoints(args.gauss_points)
        mapper.SetBlendMode(blend_mode)
        mapper.UpdateMesh()
        image = vtkImageData()
        start = time.perf_counter()
        mapper.RenderImage(volume, camera, args.size, args.size, image)
        times = [time.perf_counter() - start]
        write_png(image_to_rgba(image), args.output)
        what = "CPU reference"
    else:
        window, mapper, times = render(
            grid, volume, camera, args.size, args.gauss_points, args.frames, blend_mode, args.mode)
        grab = vtkWindowToImageFilter()
        grab.SetInput(window)
        grab.ReadFrontBufferOff()
        writer = vtkPNGWriter()
        writer.SetFileName(args.output)
        writer.SetInputConnection(grab.GetOutputPort())
        writer.Write()
        if mapper.GetLastUsedRenderMode() == mapper.GPURenderMode:
            what = f"GPU path, {mapper.GetLastNumberOfPasses()} peeling passes"
        else:
            what = f"CPU path ({args.mode} mode), {mapper.GetLastNumberOfCellSteps()} cell steps"

    mesh = mapper.GetMesh()
    print(f"default scene: {mesh.GetNumberOfCells()} hexahedra, "
          f"{hexraycast.vtkHexahedralMeshBuffers.GetBytesPerCell(mesh, False):.0f} B per cell")
    print(f"first frame {times[0]:.3f} s (packing and upload included), "
          f"median frame {statistics.median(times[1:] or times):.3f} s "
          f"({args.size}x{args.size}, {what}, {args.gauss_points} Gauss points)")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
