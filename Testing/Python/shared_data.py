"""The project's sample meshes, a shared window and VTK's own interpolation
of a field, for its tests and benchmarks (not installed): the loaders read
``../shared/data`` (or the folder given) and return a vtkUnstructuredGrid of
hexahedra (and the other linear cells) with the point array to render as its
active scalars. Benchmarks put this folder on sys.path (see
Utilities/Benchmarks).
"""

import os

from hexraycast import scenes
from vtkmodules.vtkCommonCore import reference
from vtkmodules.vtkRenderingCore import vtkCamera


def data_folder():
    """The shared data folder: HEXRAYCAST_DATA_DIR (the build sets it for the
    tests), else ``shared/data`` next to the project's folder."""
    return os.environ.get("HEXRAYCAST_DATA_DIR") or os.path.normpath(
        os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared", "data"))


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
    reader.SetFileName(os.path.join(data_dir or data_folder(), "hexa.vtk"))
    reader.Update()
    return _active(reader.GetOutput(), "scalars")


def load_plot3d(stem, data_dir=None):
    """The PLOT3D grids (`bluntfin`, `comb`) with Density as point scalars."""
    from vtkmodules.vtkIOParallel import vtkMultiBlockPLOT3DReader

    folder = data_dir or data_folder()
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
    reader.SetFileName(os.path.join(data_dir or data_folder(), "disk_out_ref.ex2"))
    reader.UpdateInformation()
    reader.SetAllArrayStatus(vtkExodusIIReader.NODAL, 1)
    reader.Update()
    grid = _to_unstructured(reader.GetOutput().GetBlock(0).GetBlock(0))
    return _active(grid, array)


def load_can(data_dir=None, array="DISPL"):
    """The crushed can (not convex), with the vector array `array` active."""
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader

    reader = vtkXMLUnstructuredGridReader()
    reader.SetFileName(os.path.join(data_dir or data_folder(), "can.vtu"))
    reader.Update()
    return _active(reader.GetOutput(), array)


def load_struct_grid(data_dir=None):
    """SampleStructGrid.vtk (a legacy structured grid) as hexahedra, point `scalars` active."""
    from vtkmodules.vtkIOLegacy import vtkStructuredGridReader

    reader = vtkStructuredGridReader()
    reader.SetFileName(os.path.join(data_dir or data_folder(), "SampleStructGrid.vtk"))
    reader.ReadAllScalarsOn()
    reader.Update()
    return _active(_to_unstructured(reader.GetOutput()), "scalars")


def load_hydrogen(data_dir=None):
    """hydrogen.vti (63^3 image data) as an unstructured grid of voxels,
    point `probability_density` active."""
    from vtkmodules.vtkIOXML import vtkXMLImageDataReader

    reader = vtkXMLImageDataReader()
    reader.SetFileName(os.path.join(data_dir or data_folder(), "hydrogen.vti"))
    reader.Update()
    return _active(_to_unstructured(reader.GetOutput()), "probability_density")


def load_notch(data_dir=None):
    """notch_stress.vtk (2,188 hexahedra and 4 wedges, listed with their
    mid-edge nodes), point `Nodal Stress-normed` active."""
    from vtkmodules.vtkIOLegacy import vtkUnstructuredGridReader

    reader = vtkUnstructuredGridReader()
    reader.SetFileName(os.path.join(data_dir or data_folder(), "notch_stress.vtk"))
    reader.ReadAllScalarsOn()
    reader.Update()
    return _active(_to_unstructured(reader.GetOutput()), "Nodal Stress-normed")


def lattice_box(nx, ny, nz, mixed=False, jitter=0.0):
    """An nx x ny x nz box of hexahedra (vtkHexahedralLatticeSource), or of
    hexahedra, wedges, pyramids and tetrahedra (`mixed`), its interior points
    moved by up to `jitter` of a cell (the source's default seed)."""
    import hexraycast

    source = hexraycast.vtkHexahedralLatticeSource()
    source.SetDimensions(nx, ny, nz)
    source.SetMixedCells(mixed)
    source.SetJitter(jitter)
    source.Update()
    return source.GetOutput()


def lattice(n, mixed=False, jitter=0.0):
    """An n^3 lattice_box."""
    return lattice_box(n, n, n, mixed, jitter)


def column(cells):
    """(grid, volume, camera): a 4 x 4 x `cells` lattice column, a nearly
    transparent volume on it and a camera down its axis (rays across every
    cell of it)."""
    from vtkmodules.vtkRenderingCore import vtkCamera

    grid = lattice_box(4, 4, cells)
    b = grid.GetBounds()
    volume = scenes.data_volume(grid, 100.0)
    camera = vtkCamera()
    centre = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2]
    camera.SetFocalPoint(*centre)
    camera.SetPosition(centre[0], centre[1], b[5] + 2 * (b[1] - b[0]))
    camera.SetViewAngle(10)
    return grid, volume, camera


def load(name, data_dir=None):
    """A shared mesh by short name: hexa, bluntfin, comb, disk, can,
    structgrid, hydrogen, notch; or latticeN / mixedN (lattice), jitteredN
    (an N^3 lattice of hexahedra jittered by a quarter of a cell)."""
    for prefix, mixed, jitter in (("lattice", False, 0.0), ("mixed", True, 0.0), ("jittered", False, 0.25)):
        if name.startswith(prefix) and name[len(prefix):].isdigit():
            return lattice(int(name[len(prefix):]), mixed, jitter)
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


_SHARED_WINDOWS = {}


def shared_offscreen_window(width, height):
    """(window, renderer) of one off-screen window per size, kept for the
    process: VTK 9.2's X window creation aborts the process now and then when
    many windows are created and destroyed in turn (seen under Xvfb), so tests
    that render many scenes reuse one. Clear the renderer's props before use."""
    if (width, height) not in _SHARED_WINDOWS:
        _SHARED_WINDOWS[(width, height)] = scenes.offscreen_window(None, vtkCamera(), width, height)
    return _SHARED_WINDOWS[(width, height)]


def render_volume(volume, camera, width, height):
    """(window, renderer): the shared window of that size showing `volume`
    alone through `camera`, rendered once."""
    window, renderer = shared_offscreen_window(width, height)
    renderer.RemoveAllViewProps()
    renderer.AddVolume(volume)
    renderer.SetActiveCamera(camera)
    window.Render()
    return window, renderer


def point_arrays(image, names):
    """The point arrays `names` of a vtkImageData (a mapper's float capture,
    the reference's image), each as a float64 NumPy array."""
    import numpy as np
    from vtkmodules.util.numpy_support import vtk_to_numpy

    return [vtk_to_numpy(image.GetPointData().GetArray(name)).astype(np.float64) for name in names]


def vtk_interpolation(grid, point):
    """(value, cell, weights): VTK's own interpolation of the grid's active
    scalars at `point`, as vtkProbeFilter makes it: the cell
    vtkUnstructuredGrid.FindCell finds and its interpolation weights (from
    vtkCell.EvaluatePosition), one per point of the cell; (None, -1, [])
    where no cell holds the point."""
    sub, pcoords, weights = reference(0), [0.0] * 3, [0.0] * 27
    cell = grid.FindCell(point, None, -1, 1e-12, sub, pcoords, weights)
    if cell < 0:
        return None, -1, []
    ids = grid.GetCell(cell).GetPointIds()
    scalars = grid.GetPointData().GetScalars()
    n = ids.GetNumberOfIds()
    return sum(weights[i] * scalars.GetValue(ids.GetId(i)) for i in range(n)), cell, weights[:n]


def probe(grid, points):
    """(values, valid): VTK's interpolation of the grid's active scalars at
    `points` (n x 3) by vtkProbeFilter, and 1 where a cell holds the point."""
    import numpy as np
    from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkPolyData
    from vtkmodules.vtkFiltersCore import vtkProbeFilter

    vtk_points = vtkPoints()
    vtk_points.SetData(numpy_to_vtk(np.ascontiguousarray(points, dtype=np.float64), deep=True))
    cloud = vtkPolyData()
    cloud.SetPoints(vtk_points)
    probe_filter = vtkProbeFilter()
    probe_filter.SetInputData(cloud)
    probe_filter.SetSourceData(grid)
    probe_filter.Update()
    data = probe_filter.GetOutput().GetPointData()
    return (vtk_to_numpy(data.GetScalars()),
            vtk_to_numpy(data.GetArray(probe_filter.GetValidPointMaskArrayName())))
