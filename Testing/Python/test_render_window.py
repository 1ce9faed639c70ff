"""The reference mapper as a VTK mapper: drawn in a vtkRenderWindow, the
picture is its own float image as VTK's ray-cast image display helper shows
it, to 8-bit rounding."""

import os

import numpy as np
import pytest

import hexraycast
from hexraycast import scenes
from hexraycast.numpy_support import image_to_rgba, window_to_rgb
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkRenderingCore import vtkRenderer, vtkRenderWindow

pytestmark = pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs an X server (Xvfb)")


def displayed(image):
    """What vtkOpenGLRayCastImageDisplayHelper shows of an image as large as the
    viewport: it maps the first and last texel centres to the viewport's edges
    and samples bilinearly, so pixel centre x + 1/2 reads texel (x + 1/2)(W - 1)/W."""
    for axis in (1, 0):
        size = image.shape[axis]
        position = (np.arange(size) + 0.5) * (size - 1) / size
        low = np.floor(position).astype(int)
        high = np.minimum(low + 1, size - 1)
        weight = (position - low).reshape([-1 if a == axis else 1 for a in range(3)])
        image = np.take(image, low, axis) * (1 - weight) + np.take(image, high, axis) * weight
    return image


def test_render_matches_float_image():
    grid, volume, camera = scenes.default_scene()
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    volume.SetMapper(mapper)

    renderer = vtkRenderer()
    renderer.SetBackground(0.0, 0.0, 0.0)
    renderer.AddVolume(volume)
    renderer.SetActiveCamera(camera)
    window = vtkRenderWindow()
    window.SetMultiSamples(0)
    window.SetOffScreenRendering(1)
    window.SetSize(80, 60)
    window.AddRenderer(renderer)
    window.Render()

    shown = window_to_rgb(window)

    image = vtkImageData()
    mapper.RenderImage(volume, camera, 80, 60, image)
    expected = displayed(np.clip(image_to_rgba(image)[..., :3], 0.0, 1.0) * 255.0)
    difference = np.abs(shown.astype(np.float64) - expected)
    assert expected.max() > 100.0, "the scene should be visible"
    # Rounding to 8 bits once in the texture and once in the framebuffer.
    assert difference.max() <= 1.5, f"window differs from the float image by {difference.max()}"
