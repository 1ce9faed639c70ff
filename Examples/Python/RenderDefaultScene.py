#!/usr/bin/env python3
"""Render the built-in scene (a curvilinear three-quarter annulus of hexahedra
with an analytic field) to a PNG and print how long the frame took.

    /usr/bin/python3 Examples/Python/RenderDefaultScene.py [--output default.png] [--size 512]
"""

import argparse
import time

import hexraycast
from hexraycast import scenes
from hexraycast.numpy_support import image_to_rgba, write_png
from vtkmodules.vtkCommonDataModel import vtkImageData


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default="default.png")
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--gauss-points", type=int, default=3)
    args = parser.parse_args()

    grid, volume, camera = scenes.default_scene()
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    mapper.SetNumberOfGaussPoints(args.gauss_points)

    start = time.perf_counter()
    mesh = mapper.UpdateMesh()
    packed = time.perf_counter()
    image = vtkImageData()
    mapper.RenderImage(volume, camera, args.size, args.size, image)
    rendered = time.perf_counter()
    write_png(image_to_rgba(image), args.output)

    print(f"default scene: {mesh.GetNumberOfCells()} hexahedra, "
          f"{mesh.GetBytesPerCell():.0f} B per cell")
    print(f"packing {packed - start:.3f} s, frame {rendered - packed:.3f} s "
          f"({args.size}x{args.size}, CPU reference, {args.gauss_points} Gauss points)")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
