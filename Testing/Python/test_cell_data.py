"""Cell data: a scalar per cell, constant inside it (SetScalarModeToUseCellData,
UseCellFieldData, or the default mode with only cell scalars), selected the
way VTK's mappers select it, on both paths.

With a constant field the emission and absorption of each cell are closed
forms: over a length L with colour c and extinction s, the cell adds
T (1 - exp(-s L)) c and multiplies the transmittance T by exp(-s L). The
tests check the single ray against that sum on a lattice, whole images of a
shared mesh against the same field given as point data on a mesh whose cells
share no points, and the GPU path against the CPU path.
"""

import math
import os

import numpy as np
import pytest

import hexraycast
from hexraycast import scenes
import shared_data
from hexraycast.numpy_support import image_to_rgba
from paths import assert_within_float32_bound, gpu_and_cpu_images
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkFloatArray, vtkIdList, vtkPoints
from vtkmodules.vtkCommonDataModel import (VTK_HEXAHEDRON, VTK_TRIANGLE, VTK_WEDGE, vtkImageData,
                                           vtkUnstructuredGrid)
from vtkmodules.vtkRenderingCore import vtkVolume

COLOR_NODES = [(0.0, (0.1, 0.2, 0.9)), (0.5, (0.9, 0.9, 0.2)), (1.0, (0.8, 0.1, 0.1))]
OPACITY_NODES = [(0.0, 0.05), (0.4, 0.6), (1.0, 0.3)]
UNIT_DISTANCE = 2.0


def lattice_with_cell_values(seed=3):
    """6 x 3 x 3 unit cells, and a cell array "porosity" of values k / 64
    (exact in float32)."""
    source = hexraycast.vtkHexahedralLatticeSource()
    source.SetDimensions(6, 3, 3)
    source.SetLength(6.0, 3.0, 3.0)
    source.Update()
    grid = source.GetOutput()
    rng = np.random.default_rng(seed)
    values = vtkFloatArray()
    values.SetName("porosity")
    for v in rng.integers(0, 65, grid.GetNumberOfCells()) / 64.0:
        values.InsertNextValue(v)
    grid.GetCellData().AddArray(values)
    return grid


def volume_of():
    return scenes.volume_from_nodes(COLOR_NODES, OPACITY_NODES, UNIT_DISTANCE)


def closed_form(values, lengths):
    """The emission-absorption integral through cells of constant value."""
    xs = [x for x, _ in COLOR_NODES]
    color = np.zeros(3)
    transmittance = 1.0
    for v, length in zip(values, lengths):
        rgb = np.array([np.interp(v, xs, [c[i] for _, c in COLOR_NODES]) for i in range(3)])
        sigma = np.interp(v, [x for x, _ in OPACITY_NODES], [a for _, a in OPACITY_NODES]) / UNIT_DISTANCE
        absorbed = -math.expm1(-sigma * length)
        color += transmittance * absorbed * rgb
        transmittance *= 1.0 - absorbed
    return list(color) + [1.0 - transmittance]


def porosity_mapper(grid, double):
    """The CPU mapper coloured by the lattice's cell array."""
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    mapper.SetScalarModeToUseCellFieldData()
    mapper.SelectScalarArray("porosity")
    mapper.SetUseDoublePrecision(double)
    return mapper


@pytest.mark.parametrize("mode", ["Gauss", "Adaptive"])
@pytest.mark.parametrize("double", [False, True], ids=["fp32", "fp64"])
def test_single_ray_is_the_closed_form(mode, double):
    grid = lattice_with_cell_values()
    mapper = porosity_mapper(grid, double)
    getattr(mapper, "SetIntegrationModeTo" + mode)()
    mapper.SetEarlyTerminationOpacity(1.0)
    x0, x1, y0, _, z0, _ = grid.GetBounds()
    origin, direction = (x0 - 1.0, y0 + 1.37, z0 + 1.61), (1.0, 0.0, 0.0)
    rgba = [0.0] * 4
    mapper.IntegrateRay(volume_of(), origin, direction, 0.0, 100.0, rgba)
    cells = vtkIdList()
    mapper.GetLastRayCells(cells)
    mesh = mapper.GetMesh()
    assert mesh.GetCellData()
    visited = [mesh.GetInputCellId(cells.GetId(i)) for i in range(cells.GetNumberOfIds())]
    assert len(visited) == 6
    for k, cell in enumerate(visited):
        lo, hi = grid.GetCell(cell).GetBounds()[0:2]
        assert lo < x0 + k + 0.5 < hi, (k, cell)
    porosity = grid.GetCellData().GetArray("porosity")
    expected = closed_form([porosity.GetValue(c) for c in visited], [1.0] * 6)
    # One span per cell, no extrema and no node inside it: the quadrature
    # sees a zero derivative and adds nothing, so the result is the closed
    # form to the rounding of a few exponentials per cell (fp64). In fp32 the
    # walk's line and crossings are float32, with t at most 4 from the line's
    # anchor: each length is within a few float ulps (5e-7) of 1, which moves
    # the result by at most 6 x 0.3 x 4 ulps.
    tolerance = 1e-12 if double else 6 * 0.3 * 4 * 4.8e-7
    assert rgba == pytest.approx(expected, abs=tolerance)
    assert mapper.GetLastRayNumberOfSpans() == 6


def test_cell_arrays_are_selected_as_vtk_mappers_select_them():
    grid = lattice_with_cell_values()
    porosity = grid.GetCellData().GetArray("porosity")
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    # By name, as cell field data.
    mapper.SetScalarModeToUseCellFieldData()
    mapper.SelectScalarArray("porosity")
    mesh = mapper.UpdateMesh()
    assert mesh.GetCellData() and mesh.GetNumberOfCells() == grid.GetNumberOfCells()
    assert mesh.GetScalarRange() == pytest.approx(porosity.GetRange(), abs=0)
    coefficients = [0.0] * 8
    for cell in (0, 17, mesh.GetNumberOfCells() - 1):
        mesh.GetCellCoefficients(cell, coefficients)
        assert coefficients == [porosity.GetValue(mesh.GetInputCellId(cell))] + [0.0] * 7
    # The point field again: repacks, trilinear.
    mapper.SetScalarModeToUsePointData()
    mesh = mapper.UpdateMesh()
    assert not mesh.GetCellData() and mesh.GetPackCount() == 2
    # The active cell scalars, and the default mode where a grid has no point scalars.
    grid.GetCellData().SetActiveScalars("porosity")
    mapper.SetScalarModeToUseCellData()
    assert mapper.UpdateMesh().GetCellData()
    grid.GetPointData().RemoveArray(grid.GetPointData().GetScalars().GetName())
    mapper.SetScalarModeToDefault()
    assert mapper.UpdateMesh().GetCellData()


CORNERS = {VTK_HEXAHEDRON: 8, VTK_WEDGE: 6}


def skipped_cell_grid():
    """notch_stress.vtk (hexahedra and 4 wedges, listed with their
    mid-edge nodes) after 4 triangles, which are skipped, so that packed
    cells and input cells are numbered differently; with a cell array
    computed from its stress (the mean of each cell's corner values)."""
    from vtkmodules.vtkIOLegacy import vtkUnstructuredGridReader

    reader = vtkUnstructuredGridReader()
    reader.SetFileName(os.path.join(shared_data.data_folder(), "notch_stress.vtk"))
    reader.ReadAllScalarsOn()
    reader.Update()
    notch = reader.GetOutput()
    grid = vtkUnstructuredGrid()
    grid.SetPoints(notch.GetPoints())
    grid.GetPointData().ShallowCopy(notch.GetPointData())
    for k in range(4):
        grid.InsertNextCell(VTK_TRIANGLE, 3, [3 * k, 3 * k + 1, 3 * k + 2])
    for c in range(notch.GetNumberOfCells()):
        grid.InsertNextCell(notch.GetCellType(c), notch.GetCell(c).GetPointIds())
    stress = vtk_to_numpy(grid.GetPointData().GetArray("Nodal Stress-normed"))
    means = []
    for c in range(grid.GetNumberOfCells()):
        cell = grid.GetCell(c)
        corners = CORNERS.get(cell.GetCellType(), cell.GetNumberOfPoints())
        means.append(np.mean([stress[cell.GetPointId(i)] for i in range(corners)]))
    array = numpy_to_vtk(np.array(means), deep=True)
    array.SetName("mean stress")
    grid.GetCellData().AddArray(array)
    return grid, "mean stress"


def exploded(grid, values, mesh):
    """The packed cells as cells of their own type and corners, sharing no
    points, with each cell's value at its corners: the same constant field
    as point data."""
    points = vtkPoints()
    points.SetDataTypeToDouble()
    out = vtkUnstructuredGrid()
    scalars = []
    for c in range(mesh.GetNumberOfCells()):
        cell = grid.GetCell(mesh.GetInputCellId(c))
        corners = CORNERS[cell.GetCellType()]
        ids = []
        for i in range(corners):
            ids.append(points.InsertNextPoint(grid.GetPoint(cell.GetPointId(i))))
        out.InsertNextCell(cell.GetCellType(), corners, ids)
        scalars += [values.GetTuple1(mesh.GetInputCellId(c))] * corners
    out.SetPoints(points)
    array = numpy_to_vtk(np.array(scalars), deep=True)
    array.SetName("value")
    out.GetPointData().SetScalars(array)
    return out


def test_shared_mesh_equals_the_same_field_as_point_data():
    grid, name = skipped_cell_grid()
    values = grid.GetCellData().GetArray(name)
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    mapper.SetScalarModeToUseCellFieldData()
    mapper.SelectScalarArray(name)
    mapper.SetUseDoublePrecision(True)
    mapper.SetEarlyTerminationOpacity(1.0)
    mesh = mapper.UpdateMesh()
    assert mesh.GetNumberOfSkippedCells() == 4 and mesh.GetCellData()
    points_mapper = hexraycast.vtkHexahedralReferenceMapper()
    points_mapper.SetInputData(exploded(grid, values, mesh))
    points_mapper.SetUseDoublePrecision(True)
    points_mapper.SetEarlyTerminationOpacity(1.0)
    assert points_mapper.UpdateMesh().GetNumberOfMergedPoints() > 0, "faces matched at coincident points"
    low, high = values.GetRange()
    volume = vtkVolume()
    bounds = grid.GetBounds()
    volume.SetProperty(scenes.make_property((low, high), 0.05 * (bounds[1] - bounds[0])))
    camera = scenes.make_camera(bounds, 40.0, 25.0, 1.2)
    images = []
    for m in (mapper, points_mapper):
        image = vtkImageData()
        m.RenderImage(volume, camera, 96, 72, image)
        images.append(image_to_rgba(image).astype(np.float64))
    cells_image, points_image = images
    assert (cells_image[..., 3] > 0).mean() > 0.1, "the mesh is in view"
    # The point field's fit of 8 equal values gives the constant to the
    # rounding of an 8 x 8 solve (condition number times 8 u, below 1e-12 of
    # the value here); through the transfer function and a few hundred cells
    # that is far below 1e-9.
    assert np.abs(cells_image - points_image).max() < 1e-9
    # Two cells with different values really are drawn differently: the
    # field is not averaged away.
    assert np.abs(cells_image[..., :3] - cells_image[..., :3].mean(axis=(0, 1))).max() > 0.05


@pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs an X server (Xvfb)")
@pytest.mark.parametrize("name", ["can", "notch"])
def test_gpu_path_matches_cpu_path(name):
    """Both paths forced, float images: within the float32 bound of
    test_gpu_mapper.py (64 roundings of 2^-24 per cell on the ray)."""
    if name == "can":
        grid, array = shared_data.load("can"), "EQPS"
    else:
        grid, array = skipped_cell_grid()
    low, high = grid.GetCellData().GetArray(array).GetRange()
    bounds = grid.GetBounds()
    volume = vtkVolume()
    volume.SetProperty(scenes.make_property((low, high), 0.05 * (bounds[1] - bounds[0])))
    camera = scenes.make_camera(bounds, 40.0, 25.0, 1.2)

    def by_cell_array(mapper):
        mapper.SetScalarModeToUseCellFieldData()
        mapper.SelectScalarArray(array)
        mapper.SetEarlyTerminationOpacity(1.0)

    gpu_image, cpu_image, cells, gpu = gpu_and_cpu_images(grid, volume, camera, 96, 72, by_cell_array)
    assert gpu.GetMesh().GetCellData()
    assert_within_float32_bound(gpu_image, cpu_image, cells, name, covered_at_least=0.03)


def step_lattice():
    """The lattice with 0.25 in its cells below x = x0 + 3 and 0.75 above."""
    grid = lattice_with_cell_values()
    x0 = grid.GetBounds()[0]
    porosity = grid.GetCellData().GetArray("porosity")
    for c in range(grid.GetNumberOfCells()):
        lo, hi = grid.GetCell(c).GetBounds()[0:2]
        porosity.SetValue(c, 0.75 if 0.5 * (lo + hi) > x0 + 3.0 else 0.25)
    return grid


@pytest.mark.parametrize("double", [False, True], ids=["fp32", "fp64"])
def test_isosurfaces_lie_on_the_faces_between_cells(double):
    """Iso-surfaces of cell data are the faces between cells whose values lie
    on either side of the iso value, lit with the face's normal turned the
    way the field jumps."""
    grid = step_lattice()
    mapper = porosity_mapper(grid, double)
    mapper.SetBlendModeToIsoSurface()
    volume = volume_of()
    volume.GetProperty().GetIsoSurfaceValues().SetValue(0, 0.5)
    x0, _, y0, _, z0, _ = grid.GetBounds()
    rgba = [0.0] * 4
    for sign in (1.0, -1.0):
        # From inside the lattice (the track of the first cell is then
        # known before the face) to the face x = x0 + 3, 1.6 away along x: at
        # t = 1.6 / 0.8.
        origin = (x0 + 3.0 - sign * 1.6, y0 + 1.37, z0 + 1.61)
        direction = (sign * 0.8, 0.36, -0.48)  # unit length
        mapper.IntegrateRay(volume, origin, direction, 0.0, 100.0, rgba)
        assert mapper.GetLastRaySurfaceDistance() == pytest.approx(2.0, abs=1e-12 if double else 1e-5)
        # The field rises along +x.
        assert mapper.GetLastRaySurfaceNormal() == pytest.approx((1.0, 0.0, 0.0), abs=1e-12)
        assert rgba[3] > 0.0
    # No surface where the values do not straddle the iso value.
    volume.GetProperty().GetIsoSurfaceValues().SetValue(0, 0.9)
    mapper.IntegrateRay(volume, origin, direction, 0.0, 100.0, rgba)
    assert mapper.GetLastRaySurfaceDistance() == -1.0 and rgba[3] == 0.0


@pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs an X server (Xvfb)")
def test_gpu_isosurfaces_match_cpu_path():
    """The can's EQPS at two iso values, alone and shaded, both paths forced:
    the float images within the bound of the iso-surface tests (64 u for the
    cells on the ray and for the shading's chain per surface), and the same
    first surface's depth and normal."""
    grid, array = shared_data.load("can"), "EQPS"
    low, high = grid.GetCellData().GetArray(array).GetRange()
    bounds = grid.GetBounds()
    volume = vtkVolume()
    prop = scenes.make_property((low, high), 0.05 * (bounds[1] - bounds[0]))
    prop.GetIsoSurfaceValues().SetValue(0, low + 0.3 * (high - low))
    prop.GetIsoSurfaceValues().SetValue(1, low + 0.6 * (high - low))
    prop.SetShade(1)
    volume.SetProperty(prop)
    camera = scenes.make_camera(bounds, 40.0, 25.0, 1.2)
    width, height = 96, 72
    gpu = hexraycast.vtkHexahedralRayCastMapper()
    gpu.SetRequestedRenderModeToGPU()
    cpu = hexraycast.vtkHexahedralRayCastMapper()
    cpu.SetRequestedRenderModeToCPU()
    images = []
    for m in (gpu, cpu):
        m.SetInputData(grid)
        m.SetScalarModeToUseCellFieldData()
        m.SelectScalarArray(array)
        m.SetEarlyTerminationOpacity(1.0)
        m.SetBlendModeToIsoSurface()
        m.CaptureFloatImageOn()
        volume.SetMapper(m)
        shared_data.render_volume(volume, camera, width, height)
        images.append(shared_data.point_arrays(m.GetFloatImage(), ("RGBA", "SurfaceDepth", "SurfaceNormal")))
    assert gpu.GetLastUsedRenderMode() == gpu.GPURenderMode
    (g_rgba, g_depth, g_normal), (c_rgba, c_depth, c_normal) = images
    hit = (c_depth < 1.0) & (g_depth < 1.0)
    assert hit.mean() > 0.02, "surfaces in view"
    error = np.abs(g_rgba - c_rgba).max(axis=1)
    # Surfaces alone (no volume term per cell): one chain for the ray, and
    # for each of the 2 surfaces the shading's, with colours up to
    # ambient + diffuse + specular (at most 2 here).
    bound = 64 * 2.0 ** -24 * (1.0 + 2 * 2 * (1.0 + 1.0))
    over = error > bound
    assert over.sum() <= 0.005 * hit.sum(), (over.sum(), error.max())
    same = hit & (np.abs(g_depth - c_depth) < 1e-4)
    assert same.sum() >= 0.99 * hit.sum()
    # Normals of the same faces: unit vectors, equal to float rounding.
    assert np.abs(g_normal[same] - c_normal[same]).max() < 1e-4
    print(f"can iso-surfaces: max |GPU - CPU| {error.max():.2e}, {over.sum()} pixels over")


@pytest.mark.parametrize("double", [False, True], ids=["fp32", "fp64"])
def test_intensity_projections_of_cell_data(double):
    """A projection of cell data is the largest (smallest) cell value the ray
    meets: 0.75 and 0.25 on the step lattice, at the face where the value
    changes (maximum: the ray enters the 0.75 cells there) and at the entry."""
    grid = step_lattice()
    mapper = porosity_mapper(grid, double)
    x0, _, y0, _, z0, _ = grid.GetBounds()
    origin, direction = (x0 - 1.0, y0 + 1.37, z0 + 1.61), (1.0, 0.0, 0.0)
    rgba = [0.0] * 4
    mapper.SetBlendModeToMaximumIntensity()
    mapper.IntegrateRay(volume_of(), origin, direction, 0.0, 100.0, rgba)
    assert mapper.GetLastRayProjectedValue() == 0.75
    assert mapper.GetLastRayProjectedDistance() == pytest.approx(4.0, abs=1e-6)
    mapper.SetBlendModeToMinimumIntensity()
    mapper.IntegrateRay(volume_of(), origin, direction, 0.0, 100.0, rgba)
    assert mapper.GetLastRayProjectedValue() == 0.25
    assert mapper.GetLastRayProjectedDistance() == pytest.approx(1.0, abs=1e-6)
