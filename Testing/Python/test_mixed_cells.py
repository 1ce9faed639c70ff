"""Mixed meshes: wedges, pyramids and tetrahedra in the same walk as
hexahedra, as hexahedra whose collapsed edges repeat a corner
(vtkHexahedralMesh), with faces matched between the types.

The mixed lattice (vtkHexahedralLatticeSource's MixedCells) is checked
against VTK itself: every face's neighbour against
vtkUnstructuredGrid.GetCellNeighbors, the field against VTK's interpolation (as
vtkProbeFilter interpolates) along rays, and its images against those of the same box as hexahedra only, which
a field linear in space makes exact in every cell type whatever the cells'
shape. notch_stress.vtk, whose 4 wedges were skipped before, is drawn
without holes.
"""

import os

import numpy as np
import pytest

import hexraycast
from hexraycast import scenes
import shared_data
from hexraycast.numpy_support import image_to_rgba
from paths import assert_within_float32_bound, gpu_and_cpu_images
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkCommand, vtkIdList, vtkPoints
from vtkmodules.vtkCommonDataModel import (VTK_HEXAHEDRON, VTK_PYRAMID, VTK_TETRA, VTK_WEDGE,
                                           vtkImageData, vtkPolyData)
from vtkmodules.vtkRenderingCore import vtkVolume

# vtkHexahedralMesh's layout of each type as a hexahedron (its ...ToHex),
# and VTK_HEXAHEDRON's faces: what the packed neighbours are numbered by.
TO_HEX = {VTK_HEXAHEDRON: range(8), VTK_WEDGE: (0, 2, 1, 1, 3, 5, 4, 4),
          VTK_PYRAMID: (0, 1, 2, 3, 4, 4, 4, 4), VTK_TETRA: (0, 1, 2, 2, 3, 3, 3, 3)}
HEX_FACES = ((0, 4, 7, 3), (1, 2, 6, 5), (0, 1, 5, 4), (3, 7, 6, 2), (0, 3, 2, 1), (4, 5, 6, 7))
TYPES = {VTK_HEXAHEDRON: "hexahedron", VTK_WEDGE: "wedge", VTK_PYRAMID: "pyramid",
         VTK_TETRA: "tetrahedron"}


def lattice(mixed, n=4, jitter=0.0, field=hexraycast.vtkHexahedralLatticeSource.WAVE, turned=True):
    source = hexraycast.vtkHexahedralLatticeSource()
    source.SetDimensions(n, n, n)
    source.SetLength(2.0, 1.5, 1.0)
    if turned:
        source.SetRotationZ(30.0)
        source.SetTranslation(0.3, -0.2, 0.1)
    source.SetJitter(jitter)
    source.SetSeed(7)
    source.SetField(field)
    source.SetMixedCells(mixed)
    source.Update()
    return source.GetOutput()


def with_linear_field(grid):
    """The grid with point scalars 0.2 + 0.3 x - 0.2 y + 0.25 z of its
    actual positions: inside the fit of every cell type, whatever its shape."""
    p = vtk_to_numpy(grid.GetPoints().GetData())
    values = numpy_to_vtk(0.2 + p @ np.array([0.3, -0.2, 0.25]), deep=True)
    values.SetName("linear")
    grid.GetPointData().SetScalars(values)
    return grid


def type_counts(grid):
    types = [grid.GetCellType(c) for c in range(grid.GetNumberOfCells())]
    return {name: types.count(t) for t, name in TYPES.items()}


class Warnings:
    def __init__(self, obj):
        self.texts = []
        obj.AddObserver(vtkCommand.WarningEvent, self.seen)
        obj.AddObserver(vtkCommand.ErrorEvent, self.seen)

    def seen(self, obj, event):
        self.texts.append(event)


def packed(grid):
    mesh = hexraycast.vtkHexahedralMesh()
    mesh.SetUseDoublePrecision(True)
    messages = Warnings(mesh)
    mesh.Update(grid, grid.GetPointData().GetScalars(), 0, False)
    return mesh, messages


@pytest.mark.parametrize("jitter", [0.0, 0.4], ids=["plain", "twisted"])
def test_every_face_is_matched_as_vtk_matches_it(jitter):
    grid = lattice(True, jitter=jitter)
    counts = type_counts(grid)
    assert min(counts.values()) > 0, counts
    mesh, messages = packed(grid)
    assert mesh.GetNumberOfCells() == grid.GetNumberOfCells() and mesh.GetNumberOfSkippedCells() == 0
    assert messages.texts == [] and mesh.GetNumberOfUnderdeterminedCells() == 0
    assert mesh.GetNumberOfPartiallyMatchedFaces() == 0 and mesh.GetNumberOfNonManifoldFaces() == 0
    faces = set()
    matched = {"quad": 0, "triangle": 0}
    for c in range(mesh.GetNumberOfCells()):
        cell = mesh.GetInputCellId(c)
        ids = grid.GetCell(cell).GetPointIds()
        corners = [ids.GetId(i) for i in TO_HEX[grid.GetCellType(cell)]]
        for f, face in enumerate(HEX_FACES):
            points = sorted({corners[k] for k in face})
            neighbor = mesh.GetCellNeighbor(c, f)
            if len(points) < 3:
                assert neighbor == -1, "a collapsed face has no neighbour"
                continue
            faces.add(tuple(points))
            ids = vtkIdList()
            for p in points:
                ids.InsertNextId(p)
            others = vtkIdList()
            grid.GetCellNeighbors(cell, ids, others)
            assert others.GetNumberOfIds() <= 1
            if others.GetNumberOfIds() == 0:
                assert neighbor == -1, (cell, f)
            else:
                assert neighbor >= 0 and mesh.GetInputCellId(neighbor) == others.GetId(0), (cell, f)
                matched["quad" if len(points) == 4 else "triangle"] += 1
    assert matched["quad"] > 0 and matched["triangle"] > 0, matched
    assert mesh.GetNumberOfFaces() == len(faces)
    # The boundary is the box's: 2 triangles per boundary quad of the
    # hexahedra-only lattice.
    hexahedra, _ = packed(lattice(False, jitter=jitter))
    assert mesh.GetNumberOfBoundaryTriangles() == hexahedra.GetNumberOfBoundaryTriangles()


def test_fits_are_exact_at_the_corners_and_in_the_cell_types_terms():
    grid = lattice(True, jitter=0.3)
    mesh, _ = packed(grid)
    scalars = grid.GetPointData().GetScalars()
    # Which of f = c0 + c1 u + c2 v + c3 w + c4 uv + c5 vw + c6 uw + c7 uvw
    # each type fits (vtkHexahedralMesh's class documentation).
    terms = {VTK_HEXAHEDRON: range(8), VTK_WEDGE: (0, 1, 2, 3, 5, 6), VTK_PYRAMID: (0, 1, 2, 3, 4),
             VTK_TETRA: (0, 1, 2, 3)}
    coefficients = [0.0] * 8
    for c in range(mesh.GetNumberOfCells()):
        cell = grid.GetCell(mesh.GetInputCellId(c))
        mesh.GetCellCoefficients(c, coefficients)
        unused = [coefficients[k] for k in range(8) if k not in terms[cell.GetCellType()]]
        assert unused == [0.0] * len(unused)
        # The fit solves an 8 x 8 system in double and is evaluated in the
        # frame: its condition number times 8 roundings of the largest value.
        bound = mesh.GetCellConditionNumber(c) * 8 * 2.0 ** -52 * np.abs(coefficients).sum()
        for i in range(cell.GetNumberOfPoints()):
            p = grid.GetPoint(cell.GetPointId(i))
            error = abs(mesh.EvaluateField(c, p) - scalars.GetValue(cell.GetPointId(i)))
            assert error <= bound, (c, i, error, bound)


def interpolate(grid, points):
    """VTK's own interpolation at the points (shared_data.vtk_interpolation,
    0 outside the mesh) and the cells that give it (-1 outside). (The probe
    itself returns no cell, and near a face it may take the other cell.)"""
    values, cells = [], []
    for p in points:
        value, cell, _ = shared_data.vtk_interpolation(grid, p)
        values.append(0.0 if value is None else value)
        cells.append(cell)
    return np.array(values), np.array(cells)


@pytest.mark.parametrize("field", ["WAVE", "LINEAR"])
def test_field_along_rays_is_vtk_interpolation(field):
    """Along random rays through the turned mixed lattice: every cell that
    VTK finds on the ray is one the walk visits, and the packed field there
    is VTK's interpolation (interpolate) in hexahedra, wedges and tetrahedra (affine images
    of their reference cells: the same polynomial), to rounding; in pyramids
    VTK's is rational and the fit differs inside (measured, printed), but
    not for a field the fit holds (LINEAR)."""
    grid = lattice(True, field=getattr(hexraycast.vtkHexahedralLatticeSource, field))
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    mapper.SetUseDoublePrecision(True)
    mapper.SetEarlyTerminationOpacity(1.0)
    mesh = mapper.UpdateMesh()
    packed_of = {mesh.GetInputCellId(c): c for c in range(mesh.GetNumberOfCells())}
    volume = scenes.data_volume(grid)
    rng = np.random.default_rng(11)
    b = np.array(grid.GetBounds()).reshape(3, 2)
    centre, radius = b.mean(axis=1), np.linalg.norm(b[:, 1] - b[:, 0])
    errors = {name: 0.0 for name in TYPES.values()}
    samples = {name: 0 for name in TYPES.values()}
    rgba = [0.0] * 4
    for _ in range(24):
        target = b[:, 0] + rng.random(3) * (b[:, 1] - b[:, 0])
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        origin = target - 2.0 * radius * direction
        mapper.IntegrateRay(volume, origin, direction, 0.0, 4.0 * radius, rgba)
        visited = vtkIdList()
        mapper.GetLastRayCells(visited)
        walked = {mesh.GetInputCellId(visited.GetId(i)) for i in range(visited.GetNumberOfIds())}
        t = np.linspace(0.0, 4.0 * radius, 1201)[1:-1]
        points = origin + t[:, None] * direction
        values, cells = interpolate(grid, points)
        for p, value, cell in zip(points, values, cells):
            if cell < 0:
                continue
            assert cell in walked, f"the walk missed cell {cell}"
            name = TYPES[grid.GetCellType(cell)]
            errors[name] = max(errors[name], abs(mesh.EvaluateField(packed_of[cell], p) - value))
            samples[name] += 1
    print(field, {k: f"{v:.2e} ({samples[k]} samples)" for k, v in errors.items()})
    assert min(samples.values()) > 20, samples
    # Values of order 1, fitted through an 8 x 8 solve and evaluated in the
    # frame: a few hundred roundings of 2^-52.
    for name in ("hexahedron", "wedge", "tetrahedron"):
        assert errors[name] < 1e-13, (name, errors[name])
    if field == "LINEAR":
        assert errors["pyramid"] < 1e-13
    else:
        assert errors["pyramid"] > 1e-6, "the pyramid's fit is not VTK's rational interpolation"


@pytest.mark.parametrize("jitter", [0.0, 0.4], ids=["plain", "twisted"])
def test_linear_field_draws_the_hexahedral_image(jitter):
    """A field linear in space is exact in every cell of either mesh, and
    both meshes fill the same box: their exact images are one image. The
    adaptive integration is within its tolerance (1e-10 per ray and
    channel) of it on each side."""
    images = []
    for mixed in (False, True):
        grid = with_linear_field(lattice(mixed, n=5, jitter=jitter))
        mapper = hexraycast.vtkHexahedralReferenceMapper()
        mapper.SetInputData(grid)
        mapper.SetUseDoublePrecision(True)
        mapper.SetIntegrationModeToAdaptive()
        mapper.SetEarlyTerminationOpacity(1.0)
        volume = scenes.data_volume(grid)
        camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
        image = vtkImageData()
        mapper.RenderImage(volume, camera, 64, 48, image)
        images.append(image_to_rgba(image).astype(np.float64))
    hexahedra, mixed = images
    assert (hexahedra[..., 3] > 0.05).mean() > 0.2, "the box is in view"
    assert np.abs(hexahedra - mixed).max() <= 2 * mapper.GetTolerance()


@pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs an X server (Xvfb)")
def test_gpu_path_matches_cpu_path():
    """The twisted mixed lattice, both paths forced, float images: within
    the float32 bound (paths.py)."""
    grid = lattice(True, n=5, jitter=0.4)
    volume = scenes.data_volume(grid)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    gpu_image, cpu_image, cells, _ = gpu_and_cpu_images(grid, volume, camera, 96, 72)
    assert_within_float32_bound(gpu_image, cpu_image, cells, "mixed cells", covered_at_least=0.2)


def read_notch():
    from vtkmodules.vtkIOLegacy import vtkUnstructuredGridReader

    reader = vtkUnstructuredGridReader()
    reader.SetFileName(os.path.join(shared_data.data_folder(), "notch_stress.vtk"))
    reader.ReadAllScalarsOn()
    reader.Update()
    grid = reader.GetOutput()
    grid.GetPointData().SetActiveScalars("Nodal Stress-normed")
    return grid


def test_notch_packs_its_wedges_and_its_boundary_is_its_surface():
    """Every cell packs, and the boundary the rays enter by is the grid's
    surface (vtkDataSetSurfaceFilter): 2 triangles per quad and 1 per
    triangle. With the wedges skipped, the faces of the hexahedra around
    them would be boundary too."""
    from vtkmodules.vtkFiltersGeometry import vtkDataSetSurfaceFilter

    grid = read_notch()
    assert type_counts(grid)["wedge"] == 4
    mesh, messages = packed(grid)
    assert mesh.GetNumberOfCells() == grid.GetNumberOfCells() == 2192
    assert mesh.GetNumberOfSkippedCells() == 0 and mesh.GetNumberOfInvertedCells() == 0
    surface = vtkDataSetSurfaceFilter()
    surface.SetInputData(grid)
    surface.SetNonlinearSubdivisionLevel(0)
    surface.Update()
    polys = surface.GetOutput()
    sizes = [polys.GetCell(i).GetNumberOfPoints() for i in range(polys.GetNumberOfCells())]
    assert set(sizes) <= {3, 4} and 3 in sizes, "the wedges' triangles are on the surface"
    assert mesh.GetNumberOfBoundaryTriangles() == 2 * sizes.count(4) + sizes.count(3)


@pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs an X server (Xvfb)")
def test_notch_covers_the_pixels_its_surface_covers():
    """The default mapper's image of notch_stress.vtk, with an opacity that
    is nowhere 0, covers every pixel that a render of the grid's surface
    covers, but for the surface's outline (rasterisation and ray centres
    differ there by up to a pixel)."""
    from vtkmodules.vtkFiltersGeometry import vtkDataSetSurfaceFilter
    from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper
    from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter

    grid = read_notch()
    low, high = grid.GetPointData().GetScalars().GetRange()
    bounds = grid.GetBounds()
    prop = scenes.make_property((low, high), 0.05 * (bounds[1] - bounds[0]))
    opacity = prop.GetScalarOpacity()
    opacity.RemoveAllPoints()
    opacity.AddPoint(low, 0.3)
    opacity.AddPoint(high, 0.3)
    volume = vtkVolume()
    volume.SetProperty(prop)
    camera = scenes.make_camera(bounds, 40.0, 25.0, 1.2)
    width, height = 120, 90
    cpu = hexraycast.vtkHexahedralReferenceMapper()
    cpu.SetInputData(grid)
    image = vtkImageData()
    cpu.RenderImage(volume, camera, width, height, image)
    ours = image_to_rgba(image)[..., 3] > 0

    surface = vtkDataSetSurfaceFilter()
    surface.SetInputData(grid)
    surface.Update()
    mapper = vtkPolyDataMapper()
    mapper.SetInputConnection(surface.GetOutputPort())
    mapper.ScalarVisibilityOff()
    actor = vtkActor()
    actor.SetMapper(mapper)
    window, renderer = shared_data.shared_offscreen_window(width, height)
    renderer.RemoveAllViewProps()
    renderer.AddActor(actor)
    renderer.SetActiveCamera(camera)
    window.Render()
    grab = vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.SetInputBufferTypeToZBuffer()
    grab.Update()
    depth = vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars()).reshape(height, width)
    renderer.RemoveAllViewProps()
    theirs = depth < 1.0
    assert theirs.mean() > 0.1, "the notch is in view"
    # The surface's outline: covered pixels with an uncovered 4-neighbour.
    padded = np.pad(theirs, 1)
    inner = theirs & padded[:-2, 1:-1] & padded[2:, 1:-1] & padded[1:-1, :-2] & padded[1:-1, 2:]
    holes = inner & ~ours
    assert holes.sum() == 0, f"{holes.sum()} pixels inside the surface are empty"
