"""NumPy views of the float images that the mappers produce, and of windows."""

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy


def image_to_rgba(image):
    """Return the "RGBA" float array of a vtkImageData as an (height, width, 4) array.

    Row 0 is the bottom of the image, as in VTK.
    """
    width, height, _ = image.GetDimensions()
    rgba = image.GetPointData().GetArray("RGBA")
    if rgba is None:
        raise ValueError("the image has no RGBA array")
    return vtk_to_numpy(rgba).reshape(height, width, 4).copy()


def window_to_rgb(window):
    """The window's back buffer as 8-bit RGB, an (height, width, 3) uint8
    array, row 0 at the bottom (as VTK reads it)."""
    from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter

    grab = vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    grab.Update()
    image = grab.GetOutput()
    width, height, _ = image.GetDimensions()
    return vtk_to_numpy(image.GetPointData().GetScalars()).reshape(height, width, 3).copy()


def rgba_to_png_bytes(rgba):
    """Premultiplied float RGBA in [0, 1] to 8-bit RGBA rows, top row first."""
    clipped = np.clip(rgba, 0.0, 1.0)
    return (clipped[::-1] * 255.0 + 0.5).astype(np.uint8)


def write_png(rgba, path, background=(0.0, 0.0, 0.0)):
    """Write premultiplied float RGBA over `background` as an 8-bit RGB PNG."""
    from vtkmodules.vtkCommonDataModel import vtkImageData
    from vtkmodules.vtkIOImage import vtkPNGWriter
    from vtkmodules.util.numpy_support import numpy_to_vtk

    height, width, _ = rgba.shape
    back = np.asarray(background, dtype=np.float64)
    rgb = rgba[..., :3] + (1.0 - rgba[..., 3:4]) * back
    pixels = (np.clip(rgb, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8).reshape(-1, 3)
    image = vtkImageData()
    image.SetDimensions(width, height, 1)
    array = numpy_to_vtk(pixels, deep=True)
    array.SetName("RGB")
    image.GetPointData().SetScalars(array)
    writer = vtkPNGWriter()
    writer.SetFileName(str(path))
    writer.SetInputData(image)
    writer.Write()
