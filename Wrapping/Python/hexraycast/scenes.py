"""Scenes shared by the examples, tests and benchmarks.

``default_scene()`` needs no data file. The loaders read the sample meshes of
``../shared/data`` (or the folder given) and return a vtkUnstructuredGrid of
hexahedra with the point array to render as its active scalars.
"""

import os

from vtkmodules.vtkCommonColor import vtkNamedColors  # noqa: F401
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
from vtkmodules.vtkRenderingCore import vtkCamera, vtkColorTransferFunction, vtkVolume
from vtkmodules.vtkRenderingCore import vtkVolumeProperty

from .vtkRenderingHexRayCast import vtkHexahedralLatticeSource


def default_data_dir():
    """The shared data folder next to the project (override with HEXRAYCAST_DATA_DIR)."""
    here = os.path.dirname(os.path.abspath(__file__))
    candidates = [os.environ.get("HEXRAYCAST_DATA_DIR", "")]
    candidates += [os.path.join(os.getcwd(), "..", "shared", "data")]
    candidates += [os.path.join(here, *([".."] * k), "shared", "data") for k in range(1, 8)]
    for path in candidates:
        if path and os.path.isfile(os.path.join(path, "hexa.vtk")):
            return os.path.normpath(path)
    return os.path.normpath(candidates[1])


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


def _active(grid, name):
    grid.GetPointData().SetActiveScalars(name)
    return grid


def _to_unstructured(dataset):
    from vtkmodules.vtkFiltersCore import vtkAppendFilter

    append = vtkAppendFilter()
    append.AddInputData(dataset)
    append.Update()
    return append.GetOutput()


def load_hexa(data_dir=None):
    from vtkmodules.vtkIOLegacy import vtkUnstructuredGridReader

    reader = vtkUnstructuredGridReader()
    reader.SetFileName(os.path.join(data_dir or default_data_dir(), "hexa.vtk"))
    reader.Update()
    return _active(reader.GetOutput(), "scalars")


def load_plot3d(stem, data_dir=None):
    """The PLOT3D grids (`bluntfin`, `comb`) with Density as point scalars."""
    from vtkmodules.vtkIOParallel import vtkMultiBlockPLOT3DReader

    folder = data_dir or default_data_dir()
    reader = vtkMultiBlockPLOT3DReader()
    reader.SetXYZFileName(os.path.join(folder, stem + "xyz.bin"))
    reader.SetQFileName(os.path.join(folder, stem + "q.bin"))
    reader.SetScalarFunctionNumber(100)  # Density
    reader.Update()
    grid = _to_unstructured(reader.GetOutput().GetBlock(0))
    return _active(grid, "Density")


def load_blunt_fin(data_dir=None):
    return load_plot3d("bluntfin", data_dir)


def load_disk(data_dir=None, array="Temp"):
    """ParaView's disk_out_ref.ex2 (Exodus II), nodal arrays read, `array` active."""
    from vtkmodules.vtkIOExodus import vtkExodusIIReader

    reader = vtkExodusIIReader()
    reader.SetFileName(os.path.join(data_dir or default_data_dir(), "disk_out_ref.ex2"))
    reader.UpdateInformation()
    reader.SetAllArrayStatus(vtkExodusIIReader.NODAL, 1)
    reader.Update()
    grid = _to_unstructured(reader.GetOutput().GetBlock(0).GetBlock(0))
    return _active(grid, array)


def load_can(data_dir=None, array="DISPL"):
    """The crushed can (not convex), with the vector array `array` active."""
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader

    reader = vtkXMLUnstructuredGridReader()
    reader.SetFileName(os.path.join(data_dir or default_data_dir(), "can.vtu"))
    reader.Update()
    return _active(reader.GetOutput(), array)


def load_struct_grid(data_dir=None):
    """SampleStructGrid.vtk (a legacy structured grid) as hexahedra, point `scalars` active."""
    from vtkmodules.vtkIOLegacy import vtkStructuredGridReader

    reader = vtkStructuredGridReader()
    reader.SetFileName(os.path.join(data_dir or default_data_dir(), "SampleStructGrid.vtk"))
    reader.ReadAllScalarsOn()
    reader.Update()
    return _active(_to_unstructured(reader.GetOutput()), "scalars")


def load_hydrogen(data_dir=None):
    """hydrogen.vti (63^3 image data) as an unstructured grid of voxels,
    point `probability_density` active."""
    from vtkmodules.vtkIOXML import vtkXMLImageDataReader

    reader = vtkXMLImageDataReader()
    reader.SetFileName(os.path.join(data_dir or default_data_dir(), "hydrogen.vti"))
    reader.Update()
    return _active(_to_unstructured(reader.GetOutput()), "probability_density")


def load_notch(data_dir=None):
    """notch_stress.vtk (2,188 hexahedra and 4 wedges, listed with their
    mid-edge nodes), point `Nodal Stress-normed` active."""
    from vtkmodules.vtkIOLegacy import vtkUnstructuredGridReader

    reader = vtkUnstructuredGridReader()
    reader.SetFileName(os.path.join(data_dir or default_data_dir(), "notch_stress.vtk"))
    reader.ReadAllScalarsOn()
    reader.Update()
    return _active(_to_unstructured(reader.GetOutput()), "Nodal Stress-normed")


def load(name, data_dir=None):
    """A shared mesh by short name: hexa, bluntfin, comb, disk, can,
    structgrid, hydrogen, notch."""
    loaders = {
        "hexa": load_hexa,
        "bluntfin": load_blunt_fin,
        "comb": lambda d=None: load_plot3d("comb", d),
        "disk": load_disk,
        "can": load_can,
        "structgrid": load_struct_grid,
        "hydrogen": load_hydrogen,
        "notch": load_notch,
    }
    return loaders[name](data_dir)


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


_SHARED_WINDOWS = {}


def shared_offscreen_window(width, height):
    """(window, renderer) of one off-screen window per size, kept for the
    process: VTK 9.2's X window creation aborts the process now and then when
    many windows are created and destroyed in turn (seen under Xvfb), so tests
    that render many scenes reuse one. Clear the renderer's props before use."""
    if (width, height) not in _SHARED_WINDOWS:
        _SHARED_WINDOWS[(width, height)] = offscreen_window(None, vtkCamera(), width, height)
    return _SHARED_WINDOWS[(width, height)]
