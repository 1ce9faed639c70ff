"""The reference mapper as a VTK mapper: drawn in a vtkRenderWindow, each
pixel is its own ray of the float image (drawn from a float texture over the
black background), to the window's 8-bit rounding."""

import os

import numpy as np
import pytest

import hexraycast
from hexraycast import scenes
from hexraycast.numpy_support import image_to_rgba, window_to_rgb
from vtkmodules.vtkCommonDataModel import vtkImageData

pytestmark = pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs an X server (Xvfb)")


def test_render_matches_float_image():
    grid, volume, camera = scenes.default_scene()
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    volume.SetMapper(mapper)

    window, renderer = scenes.offscreen_window(volume, camera, 80, 60)
    renderer.SetBackground(0.0, 0.0, 0.0)
    window.Render()

    shown = window_to_rgb(window)

    image = vtkImageData()
    mapper.RenderImage(volume, camera, 80, 60, image)
    expected = np.clip(image_to_rgba(image)[..., :3], 0.0, 1.0) * 255.0
    difference = np.abs(shown.astype(np.float64) - expected)
    assert expected.max() > 100.0, "the scene should be visible"
    # Rounding to 8 bits once, in the framebuffer.
    assert difference.max() <= 1.0, f"window differs from the float image by {difference.max()}"
