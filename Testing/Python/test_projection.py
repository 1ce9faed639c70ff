"""Maximum and minimum intensity projection (MAXIMUM_INTENSITY_BLEND,
MINIMUM_INTENSITY_BLEND), exact: in each cell the extreme of the field's
cubic along the ray lies at an end of the segment or at an extremum of the
cubic, so the projection is the largest (smallest) of those values over the
ray's cells. The pixel is the colour transfer function's colour at that value
times the scalar opacity function's value there, premultiplied, as
vtkGPUVolumeRayCastMapper maps it.

Tests: closed forms (a maximum inside a cell, one on a shared face); dense
sampling of the packed field along random rays through a lattice, with the
bound the field's slope gives; the GPU path against the CPU path; VTK's GPU
ray caster's sampled projection of hydrogen.vti, below this one by what its
sampling explains; an image baseline.
"""

import math
import os

import numpy as np
import pytest

import hexraycast
from hexraycast import scenes
import shared_data
from hexraycast.numpy_support import window_to_rgb
from regression import regression_test
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkPoints
from vtkmodules.vtkCommonDataModel import VTK_HEXAHEDRON, vtkImageData, vtkUnstructuredGrid
from vtkmodules.vtkRenderingCore import vtkVolume

MAPPER = hexraycast.vtkHexahedralReferenceMapper
needs_display = pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs an X server (Xvfb)")


def hexahedra(points, cells, values):
    """An unstructured grid of VTK_HEXAHEDRON cells with point scalars."""
    grid = vtkUnstructuredGrid()
    p = vtkPoints()
    p.SetDataTypeToDouble()
    for x in points:
        p.InsertNextPoint(*x)
    grid.SetPoints(p)
    for c in cells:
        grid.InsertNextCell(VTK_HEXAHEDRON, 8, c)
    array = numpy_to_vtk(np.asarray(values, dtype=np.float64), deep=True)
    array.SetName("f")
    grid.GetPointData().SetScalars(array)
    return grid


def box_corners(x0, x1):
    return [(x0, 0, 0), (x1, 0, 0), (x1, 1, 0), (x0, 1, 0), (x0, 0, 1), (x1, 0, 1), (x1, 1, 1), (x0, 1, 1)]


def ramp_volume(low=0.0, high=1.0):
    # (The unit distance is not applied to a projection.)
    return scenes.volume_from_nodes([(low, (0.1, 0.2, 0.9)), (high, (0.9, 0.6, 0.1))],
                                    [(low, 0.2), (high, 0.8)], 0.5)


def mapped(volume, value):
    """VTK's GPU mapping of a projected value: colour x opacity, opacity."""
    prop = volume.GetProperty()
    rgb = prop.GetRGBTransferFunction(0).GetColor(value)
    alpha = prop.GetScalarOpacity(0).GetValue(value)
    return [c * alpha for c in rgb] + [alpha]


def project(grid, mode, origin, direction, double=True, volume=None):
    mapper = MAPPER()
    mapper.SetInputData(grid)
    mapper.SetBlendMode(mode)
    mapper.SetUseDoublePrecision(double)
    volume = volume or ramp_volume()
    rgba = [0.0] * 4
    mapper.IntegrateRay(volume, origin, direction, 0.0, 100.0, rgba)
    return rgba, mapper.GetLastRayProjectedValue(), mapper.GetLastRayProjectedDistance()


@pytest.mark.parametrize("double", [False, True], ids=["fp32", "fp64"])
def test_maximum_inside_a_cell(double):
    """f = x y on the unit cube, the ray (-0.5, 1.5, 0.5) + t (1, -1, 0) / sqrt 2:
    f = u (1 - u) with u = t / sqrt 2 - 0.5 inside, largest (1/4) at u = 1/2,
    t = sqrt 2, and smallest (0) at the entry u = 0, t = sqrt 2 / 2 (the
    first of its two ends)."""
    corners = box_corners(0.0, 1.0)
    grid = hexahedra(corners, [range(8)], [x * y for x, y, _ in corners])
    origin, direction = (-0.5, 1.5, 0.5), (1 / math.sqrt(2), -1 / math.sqrt(2), 0.0)
    tolerance = 1e-12 if double else 1e-6
    rgba, value, t = project(grid, MAPPER.MAXIMUM_INTENSITY_BLEND, origin, direction, double)
    assert value == pytest.approx(0.25, abs=tolerance)
    assert t == pytest.approx(math.sqrt(2), abs=1e-6 if double else 2e-3)  # a flat top: t is ill-conditioned
    assert rgba == pytest.approx(mapped(ramp_volume(), 0.25), abs=tolerance)
    rgba, value, t = project(grid, MAPPER.MINIMUM_INTENSITY_BLEND, origin, direction, double)
    assert value == pytest.approx(0.0, abs=tolerance)
    assert t == pytest.approx(math.sqrt(2) / 2, abs=tolerance * 10)
    assert rgba == pytest.approx(mapped(ramp_volume(), 0.0), abs=tolerance)


@pytest.mark.parametrize("double", [False, True], ids=["fp32", "fp64"])
def test_maximum_on_a_shared_face(double):
    """Two unit cells along x, f = x in the first and 2 - x in the second: the
    largest value, 1, is on their shared face x = 1."""
    points = box_corners(0.0, 1.0) + [(2, 0, 0), (2, 1, 0), (2, 0, 1), (2, 1, 1)]
    cells = [range(8), [1, 8, 9, 2, 5, 10, 11, 6]]
    values = [x if x <= 1 else 2 - x for x, _, _ in points]
    grid = hexahedra(points, cells, values)
    tolerance = 1e-12 if double else 1e-6
    direction = (0.96, 0.28, 0.0)
    origin = (-0.96, 0.5 - 0.28, 0.5)  # reaches x = 0 at t = 1 and x = 1 at t = 1 + 1 / 0.96
    rgba, value, t = project(grid, MAPPER.MAXIMUM_INTENSITY_BLEND, origin, direction, double)
    assert value == pytest.approx(1.0, abs=tolerance)
    assert t == pytest.approx(1.0 + 1.0 / 0.96, abs=tolerance * 10)
    assert rgba == pytest.approx(mapped(ramp_volume(), 1.0), abs=tolerance)
    rgba, value, t = project(grid, MAPPER.MINIMUM_INTENSITY_BLEND, origin, direction, double)
    assert value == pytest.approx(0.0, abs=tolerance) and t == pytest.approx(1.0, abs=tolerance * 10)
    # A ray that misses the mesh: nothing.
    rgba, value, t = project(grid, MAPPER.MAXIMUM_INTENSITY_BLEND, (-1, 5, 5), (1, 0, 0), double)
    assert rgba == [0.0] * 4 and t == -1.0


def random_lattice(n=6, seed=5):
    """n^3 unit cubes with random point values in [0, 1]; the packed cell of
    each (i, j, k)."""
    rng = np.random.default_rng(seed)
    index = lambda i, j, k: i + (n + 1) * (j + (n + 1) * k)
    points = [(i, j, k) for k in range(n + 1) for j in range(n + 1) for i in range(n + 1)]
    cells, where = [], {}
    for k in range(n):
        for j in range(n):
            for i in range(n):
                where[(i, j, k)] = len(cells)
                cells.append([index(i, j, k), index(i + 1, j, k), index(i + 1, j + 1, k),
                              index(i, j + 1, k), index(i, j, k + 1), index(i + 1, j, k + 1),
                              index(i + 1, j + 1, k + 1), index(i, j + 1, k + 1)])
    return hexahedra(points, cells, rng.random(len(points))), where


def test_dense_sampling_of_the_field_along_rays():
    """Random rays through a lattice of random values: the projection is at
    least every sample of the packed field along the ray (vtkHexahedralMesh
    EvaluateField, every 1e-3), exceeds their extreme by at most half a step
    times the field's largest slope (|grad f| <= sqrt 3 on unit cubes of
    values in [0, 1]), and the field at its depth is its value."""
    n = 6
    grid, where = random_lattice(n)
    rng = np.random.default_rng(11)
    step = 1e-3
    for ray in range(12):
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        centre = rng.uniform(1.0, n - 1.0, 3)
        origin = centre - 2 * n * direction
        for mode, better in ((MAPPER.MAXIMUM_INTENSITY_BLEND, max), (MAPPER.MINIMUM_INTENSITY_BLEND, min)):
            mapper = MAPPER()
            mapper.SetInputData(grid)
            mapper.SetBlendMode(mode)
            rgba = [0.0] * 4
            mapper.IntegrateRay(ramp_volume(), tuple(origin), tuple(direction), 0.0, 100.0, rgba)
            mesh = mapper.GetMesh()
            packed = {mesh.GetInputCellId(c): c for c in range(mesh.GetNumberOfCells())}
            samples = []
            for t in np.arange(0.0, 4 * n, step):
                p = origin + t * direction
                cell = tuple(int(math.floor(v)) for v in p)
                if all(0 <= c < n for c in cell):
                    samples.append(mesh.EvaluateField(packed[where[cell]], p))
            value, depth = mapper.GetLastRayProjectedValue(), mapper.GetLastRayProjectedDistance()
            sign = 1.0 if better is max else -1.0
            extreme = better(samples)
            assert sign * (value - extreme) >= -1e-12, "no sample beyond the projection"
            assert sign * (value - extreme) <= math.sqrt(3) * step / 2, (ray, value, extreme)
            p = origin + depth * direction
            cell = tuple(min(n - 1, int(math.floor(v))) for v in p)
            assert mesh.EvaluateField(packed[where[cell]], p) == pytest.approx(value, abs=1e-9)


def render_both_paths(grid, volume, camera, mode, width=96, height=72):
    images = []
    for path in ("GPU", "CPU"):
        mapper = hexraycast.vtkHexahedralRayCastMapper()
        getattr(mapper, "SetRequestedRenderModeTo" + path)()
        mapper.SetInputData(grid)
        mapper.SetBlendMode(mode)
        mapper.CaptureFloatImageOn()
        volume.SetMapper(mapper)
        shared_data.render_volume(volume, camera, width, height)
        assert mapper.GetLastUsedRenderMode() == getattr(mapper, path + "RenderMode")
        images.append(shared_data.point_arrays(mapper.GetFloatImage(),
                                               ("RGBA", "ProjectedScalar", "ProjectedDepth")))
    return images


@needs_display
@pytest.mark.parametrize("name", ["bluntfin", "can"])
@pytest.mark.parametrize("mode", [1, 2], ids=["maximum", "minimum"])
def test_gpu_path_matches_cpu_path(name, mode):
    """Both paths forced: the same rays meet the mesh; the projected values
    agree within 64 roundings of 2^-24 of the largest value per cell on the
    ray, and the colours within the float32 bound of test_gpu_mapper.py (a
    projection composites nothing: the mapping of one value). The can takes
    several passes, which carry the extreme from one to the next."""
    grid = shared_data.load(name)
    volume = scenes.data_volume(grid)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    (g_rgba, g_value, g_depth), (c_rgba, c_value, c_depth) = render_both_paths(grid, volume, camera, mode)
    hit = c_depth >= 0
    assert hit.mean() > 0.03 and ((g_depth >= 0) == hit).mean() > 0.995
    both = hit & (g_depth >= 0)
    reference = hexraycast.vtkHexahedralReferenceMapper()
    reference.SetInputData(grid)
    image = vtkImageData()
    reference.RenderImage(volume, camera, 96, 72, image)
    cells = vtk_to_numpy(image.GetPointData().GetArray("Cells")).astype(np.float64)
    scale = max(abs(v) for v in grid.GetPointData().GetScalars().GetRange(-1))
    bound = 64 * 2.0 ** -24 * (1.0 + cells)
    value_error = np.abs(g_value - c_value)
    assert (value_error[both] <= (bound * scale)[both]).mean() > 0.995, value_error.max()
    colour_error = np.abs(g_rgba - c_rgba).max(axis=1)
    assert (colour_error[both] <= bound[both]).mean() > 0.995, colour_error.max()
    print(f"{name}, mode {mode}: max |value| difference {value_error[both].max():.2e}, "
          f"colour {colour_error[both].max():.2e}")


@needs_display
def test_vtk_gpu_ray_caster_samples_below_the_exact_maximum():
    """hydrogen.vti as voxels: VTK's GPU ray caster samples the same trilinear
    field every quarter voxel, so its maximum is below this mapper's by at
    most the field's largest slope times half a step, and never above it
    (beyond the 8-bit window's rounding). The colour map is a gray ramp with
    opacity 1, so the window holds the value."""
    from vtkmodules.vtkIOXML import vtkXMLImageDataReader
    from vtkmodules.vtkRenderingVolumeOpenGL2 import vtkOpenGLGPUVolumeRayCastMapper

    reader = vtkXMLImageDataReader()
    reader.SetFileName(os.path.join(shared_data.data_folder(), "hydrogen.vti"))
    reader.Update()
    image = reader.GetOutput()
    image.GetPointData().SetActiveScalars("probability_density")
    grid = shared_data.load("hydrogen")
    low, high = image.GetPointData().GetScalars().GetRange()
    prop = scenes.gray_ramp_property((low, high))
    spacing = image.GetSpacing()[0]
    width, height = 96, 96
    camera = scenes.make_camera(grid.GetBounds(), 30.0, 20.0, 1.3)
    window, renderer = shared_data.shared_offscreen_window(width, height)
    renderer.SetBackground(0.0, 0.0, 0.0)
    values = []
    for mapper in (vtkOpenGLGPUVolumeRayCastMapper(), hexraycast.vtkHexahedralRayCastMapper()):
        if isinstance(mapper, vtkOpenGLGPUVolumeRayCastMapper):
            mapper.SetInputData(image)
            mapper.AutoAdjustSampleDistancesOff()
            mapper.SetSampleDistance(0.25 * spacing)
        else:
            mapper.SetInputData(grid)
            mapper.CaptureFloatImageOn()
        mapper.SetBlendModeToMaximumIntensity()
        volume = vtkVolume()
        volume.SetProperty(prop)
        volume.SetMapper(mapper)
        shared_data.render_volume(volume, camera, width, height)
        values.append(low + (high - low) * window_to_rgb(window)[..., 0].astype(np.float64).ravel() / 255)
    ours, depth = shared_data.point_arrays(mapper.GetFloatImage(), ("ProjectedScalar", "ProjectedDepth"))
    sampled = values[0]
    data = vtk_to_numpy(image.GetPointData().GetScalars()).reshape(image.GetDimensions()[::-1])
    slope = math.sqrt(3) * max(np.abs(np.diff(data, axis=a)).max() for a in range(3)) / spacing
    quantum = (high - low) / 255
    inside = depth >= 0
    assert inside.mean() > 0.2
    below = ours[inside] - sampled[inside]
    assert (below >= -quantum).all(), "VTK's samples never exceed the exact maximum"
    assert (below <= slope * 0.25 * spacing / 2 + quantum).all(), below.max()
    print(f"hydrogen: VTK's sampled maximum below the exact one by up to {below.max():.3g} "
          f"(mean {below.mean():.3g}; range {high - low:.3g}, 8-bit step {quantum:.3g})")


@needs_display
def test_regression_image(tmp_path):
    grid = shared_data.load("bluntfin")
    volume = scenes.data_volume(grid)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    mapper = hexraycast.vtkHexahedralRayCastMapper()
    mapper.SetInputData(grid)
    mapper.SetBlendModeToMaximumIntensity()
    volume.SetMapper(mapper)
    window, _ = shared_data.render_volume(volume, camera, 300, 300)
    assert regression_test(window, "TestProjection_maximum", tmp_path)
