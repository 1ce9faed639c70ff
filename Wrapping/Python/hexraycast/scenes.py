"""Scenes to start from: the built-in scene (``default_scene()``, no data
file), and a colour map and opacity ramp, a camera, a volume and an
off-screen window for any vtkUnstructuredGrid of hexahedra; and the time a
frame of a window takes (``timed_render``).
"""

import time

from vtkmodules.vtkCommonColor import vtkNamedColors  # noqa: F401
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
from vtkmodules.vtkRenderingCore import vtkCamera, vtkColorTransferFunction, vtkVolume
from vtkmodules.vtkRenderingCore import vtkVolumeProperty

from .vtkRenderingHexRayCast import vtkHexahedralLatticeSource


def make_property(scalar_range, unit_distance=None, opacity_scale=1.0):
    """A colour map (blue - white - red) and a ramp of opacity over `scalar_range`."""
    lo, hi = scalar_range
    span = hi - lo if hi > lo else 1.0
    color = vtkColorTransferFunction()
    color.AddRGBPoint(lo, 0.23, 0.30, 0.75)
    color.AddRGBPoint(lo + 0.5 * span, 0.87, 0.87, 0.87)
    color.AddRGBPoint(hi, 0.71, 0.02, 0.15)
    opacity = vtkPiecewiseFunction()
    opacity.AddPoint(lo, 0.0)
    opacity.AddPoint(lo + 0.3 * span, 0.2 * opacity_scale)
    opacity.AddPoint(lo + 0.7 * span, 0.5 * opacity_scale)
    opacity.AddPoint(hi, 0.9 * opacity_scale)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    if unit_distance is not None:
        prop.SetScalarOpacityUnitDistance(unit_distance)
    return prop


def make_camera(bounds, azimuth=30.0, elevation=20.0, zoom=1.0):
    """A perspective camera that frames `bounds` from the given angles."""
    import math

    centre = [0.5 * (bounds[2 * i] + bounds[2 * i + 1]) for i in range(3)]
    radius = 0.5 * math.sqrt(sum((bounds[2 * i + 1] - bounds[2 * i]) ** 2 for i in range(3)))
    camera = vtkCamera()
    camera.SetFocalPoint(centre)
    camera.SetPosition(centre[0], centre[1] - 1.0, centre[2])
    camera.SetViewUp(0.0, 0.0, 1.0)
    camera.Azimuth(azimuth)
    camera.Elevation(elevation)
    camera.OrthogonalizeViewUp()
    distance = radius / math.sin(math.radians(camera.GetViewAngle() * 0.5)) / zoom
    direction = [p - f for p, f in zip(camera.GetPosition(), centre)]
    norm = math.sqrt(sum(d * d for d in direction))
    camera.SetPosition([f + d / norm * distance for f, d in zip(centre, direction)])
    camera.SetClippingRange(max(distance - radius * 1.01, 1e-3 * distance), distance + radius * 1.01)
    return camera


def default_scene():
    """(grid, volume, camera) of the built-in scene: a curvilinear, non-convex
    three-quarter annulus of 24 x 48 x 12 hexahedra with a smooth analytic field."""
    source = vtkHexahedralLatticeSource()
    source.SetShape(vtkHexahedralLatticeSource.ANNULUS)
    source.SetDimensions(24, 48, 12)
    source.SetLength(1.0, 1.0, 1.0)
    source.Update()
    grid = source.GetOutput()
    volume = vtkVolume()
    volume.SetProperty(make_property(grid.GetPointData().GetScalars().GetRange(), 0.5))
    camera = make_camera(grid.GetBounds(), azimuth=35.0, elevation=35.0, zoom=1.4)
    return grid, volume, camera


def volume_from_nodes(color_nodes, opacity_nodes, unit_distance=1.0):
    """A vtkVolume whose property has the colour nodes [(scalar, (r, g, b))]
    and the scalar opacity nodes [(scalar, opacity)] given (equal scalars
    allowed: a step)."""
    color = vtkColorTransferFunction()
    for scalar, rgb in color_nodes:
        color.AddRGBPoint(scalar, *rgb)
    opacity = vtkPiecewiseFunction()
    opacity.AllowDuplicateScalarsOn()
    for scalar, alpha in opacity_nodes:
        opacity.AddPoint(scalar, alpha)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(unit_distance)
    volume = vtkVolume()
    volume.SetProperty(prop)
    return volume


def gray_ramp_property(scalar_range):
    """Black to white over `scalar_range` with opacity 1: an intensity
    projection's 8-bit window then holds the projected value."""
    low, high = scalar_range
    prop = volume_from_nodes([(low, (0.0, 0.0, 0.0)), (high, (1.0, 1.0, 1.0))],
                             [(low, 1.0), (high, 1.0)]).GetProperty()
    prop.SetInterpolationTypeToLinear()
    return prop


def data_volume(grid, unit_fraction=0.05):
    """A vtkVolume with make_property over the active scalars (magnitude of
    vectors) and a unit distance of `unit_fraction` of the x extent."""
    import math

    scalars = grid.GetPointData().GetScalars()
    if scalars.GetNumberOfComponents() > 1:
        low, high = scalars.GetRange(-1)
    else:
        low, high = scalars.GetRange()
    bounds = grid.GetBounds()
    extent = max(bounds[1] - bounds[0], bounds[3] - bounds[2], bounds[5] - bounds[4])
    volume = vtkVolume()
    volume.SetProperty(make_property((low, high), unit_fraction * extent if math.isfinite(extent) else 1.0))
    return volume


def offscreen_window(volume, camera, width, height):
    """(window, renderer): an off-screen vtkRenderWindow without multisampling
    (so that pixels read back are the ones rendered) that shows `volume`
    through `camera`."""
    from vtkmodules.vtkRenderingCore import vtkRenderer, vtkRenderWindow
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401

    renderer = vtkRenderer()
    if volume is not None:
        renderer.AddVolume(volume)
    renderer.SetActiveCamera(camera)
    window = vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetMultiSamples(0)
    window.SetSize(width, height)
    window.AddRenderer(renderer)
    return window, renderer


def timed_render(window):
    """Renders `window` and returns the frame's wall time in seconds, up to
    the end of its drawing (WaitForCompletion: OpenGL may still be drawing
    when Render returns)."""
    start = time.perf_counter()
    window.Render()
    window.WaitForCompletion()
    return time.perf_counter() - start
