#!/usr/bin/env python3
"""Exact against smooth iso-surface normals, side by side, on shared meshes.

One iso-surface at 0.35 of each mesh's range, shaded by a white headlight,
on a gray ramp that keeps the surface opaque; the CPU path at 300x300 (the
benchmark's camera: azimuth 40, elevation 25, zoom 1.2). Each row is one
mesh: exact normals (the fitted field's gradient) on the left, smooth
normals (vtkHexahedralMesh's point gradients interpolated) on the right.

    /usr/bin/python3 Utilities/Benchmarks/SurfaceNormalsPicture.py OUTPUT.png MESH [MESH ...]
"""

import os
import sys

import numpy as np

import hexraycast
from hexraycast import scenes
from hexraycast.numpy_support import image_to_rgba
from vtkmodules.util.numpy_support import numpy_to_vtk
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkIOImage import vtkPNGWriter
from vtkmodules.vtkRenderingCore import vtkVolume
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Testing", "Python"))
import shared_data  # noqa: E402  (the sample meshes, with the tests)

SIZE = 300


def row(name):
    grid = shared_data.load(name)
    low, high = grid.GetPointData().GetScalars().GetRange()
    span = high - low
    prop = scenes.gray_ramp_property((low - span, high + span))  # mid-gray, opaque
    prop.GetIsoSurfaceValues().SetValue(0, low + 0.35 * span)
    prop.ShadeOn()
    volume = vtkVolume()
    volume.SetProperty(prop)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    images = []
    for normals in (hexraycast.vtkHexahedralVolumeMapper.EXACT_NORMALS,
                    hexraycast.vtkHexahedralVolumeMapper.SMOOTH_NORMALS):
        mapper = hexraycast.vtkHexahedralReferenceMapper()
        mapper.SetInputData(grid)
        mapper.SetBlendModeToIsoSurface()
        mapper.SetSurfaceNormalMode(normals)
        image = vtkImageData()
        mapper.RenderImage(volume, camera, SIZE, SIZE, image)
        images.append(np.clip(image_to_rgba(image)[..., :3], 0.0, 1.0))
    return np.concatenate(images, axis=1)


def main():
    output, names = sys.argv[1], sys.argv[2:]
    # VTK's rows run bottom to top: the first mesh at the top of the picture.
    picture = (np.concatenate([row(n) for n in reversed(names)], axis=0) * 255).astype(np.uint8)
    height, width, _ = picture.shape
    image = vtkImageData()
    image.SetDimensions(width, height, 1)
    image.GetPointData().SetScalars(numpy_to_vtk(picture.reshape(-1, 3), deep=True))
    writer = vtkPNGWriter()
    writer.SetFileName(output)
    writer.SetInputData(image)
    writer.Write()


if __name__ == "__main__":
    main()
