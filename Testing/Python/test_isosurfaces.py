"""Iso-surfaces of both mappers: hit positions and normals against closed
forms on synthetic cells with hard roots, and the GPU mapper against the CPU
reference, pixel by pixel, on the shared meshes.

Bounds. The CPU reference (double precision) finds each crossing with
bracketed Newton to a few units of 2^-53 and is the reference for the GPU.
On the GPU in single precision (u = 2^-24) the ray's origin and direction,
the walk's planes and the cell's cubic each come out of a chain of at most
m = 64 roundings, so the hit's t is off by at most m u t (the ray) plus
m u F / |f'| (the cubic's value, of magnitude at most F = max |scalar|, off
by m u F, moves the root by that over the slope f' = df/dt at the hit):

    |t_gpu - t_cpu| <= m u (t + F / |f'|).

The normal is the normalised gradient: the gradient's own rounding, m u F / h
(h the cell size), and its change over the position error, at most
2 F / h^2 times |dt|, over |grad f|, give

    |n_gpu - n_cpu| <= 2 (m u F / h + 2 F |dt| / h^2) / |grad f| .

The colour adds to the emission's bound m u (1 + N) (N cells on the ray, as
in test_gpu_mapper.py) the shading's change with the normal, at most
(ambient + diffuse + specular x power) |dn| per surface.

Where a crossing is decided by rounding (a root within rounding of a face,
the mesh's boundary or a tangent ray), single and double precision can
decide differently: a surface counted or not, a hit given to one cell or its
neighbour (the gradient of a trilinear mesh jumps across faces). Such a pixel
is accepted only if the reference reproduces the GPU's result within the
bounds for iso values moved by m u F, up or down: the GPU's image is then
the exact image of iso values within its rounding (backward error). No other
pixel may be off.

In double precision the same bounds hold with u = 2^-53, except that the
normal and the shading are computed in single precision in both variants
(their rounding term keeps u = 2^-24), the colour is still stored in a
float32 render target (2^-24 per peeling pass), and the hit's t is captured
as the sum of two floats.
"""

import math
import os

import numpy as np
import pytest

import hexraycast
from regression import regression_test
from hexraycast import scenes
import shared_data
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkPoints
from vtkmodules.vtkCommonDataModel import VTK_HEXAHEDRON, vtkImageData, vtkUnstructuredGrid
from vtkmodules.vtkCommonMath import vtkMatrix4x4
from vtkmodules.vtkRenderingCore import (vtkCamera, vtkColorTransferFunction, vtkVolume,
                                         vtkVolumeProperty)
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401

pytestmark = pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs an X server (Xvfb)")

WIDTH, HEIGHT = 96, 72
CHAIN = 64
ROUNDOFF = {False: 2.0 ** -24, True: 2.0 ** -53}
ISO = hexraycast.vtkHexahedralRayCastMapper
REF = hexraycast.vtkHexahedralReferenceMapper


# -- synthetic cells with hard roots -------------------------------------------

def lattice(counts, field, origin=(0.0, 0.0, 0.0), size=1.0):
    """An unstructured grid of counts = (nx, ny, nz) unit hexahedra (edge
    `size`) with the point scalars field(x, y, z)."""
    nx, ny, nz = counts
    axes = [origin[i] + size * np.arange(n + 1) for i, n in enumerate(counts)]
    z, y, x = np.meshgrid(axes[2], axes[1], axes[0], indexing="ij")
    xyz = np.c_[x.ravel(), y.ravel(), z.ravel()]
    points = vtkPoints()
    points.SetData(numpy_to_vtk(xyz, deep=True))
    grid = vtkUnstructuredGrid()
    grid.SetPoints(points)

    def pid(i, j, k):
        return i + (nx + 1) * (j + (ny + 1) * k)

    for k in range(nz):
        for j in range(ny):
            for i in range(nx):
                grid.InsertNextCell(VTK_HEXAHEDRON, 8, [
                    pid(i, j, k), pid(i + 1, j, k), pid(i + 1, j + 1, k), pid(i, j + 1, k),
                    pid(i, j, k + 1), pid(i + 1, j, k + 1), pid(i + 1, j + 1, k + 1),
                    pid(i, j + 1, k + 1)])
    scalars = numpy_to_vtk(np.asarray(field(xyz[:, 0], xyz[:, 1], xyz[:, 2]), dtype=np.float64)
                           * np.ones(len(xyz)), deep=True)
    scalars.SetName("f")
    grid.GetPointData().SetScalars(scalars)
    return grid


def surface_property(values, opacity=0.5):
    """Constant colour and opacity: every surface adds `opacity`, so the alpha
    of a ray counts its crossings."""
    color = vtkColorTransferFunction()
    color.AddRGBPoint(-1e3, 0.8, 0.8, 0.8)
    color.AddRGBPoint(1e3, 0.8, 0.8, 0.8)
    scalar_opacity = vtkPiecewiseFunction()
    scalar_opacity.AddPoint(-1e3, opacity)
    scalar_opacity.AddPoint(1e3, opacity)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(scalar_opacity)
    prop.ShadeOn()
    for i, v in enumerate(values):
        prop.GetIsoSurfaceValues().SetValue(i, v)
    return prop


def alpha_of(count, opacity=0.5):
    return 1.0 - (1.0 - opacity) ** count


# (name, grid, iso values, ray point, ray direction, [(t of hit from the point)], normal of the first)
def hard_cases():
    s2 = math.sqrt(2.0)
    return [
        # f = xy along x = 0.5 + a s, y = 0.5 - a s: 0.25 - a^2 s^2, a double
        # root at s = 0 (the ray is tangent to the surface there).
        ("tangent root", lattice((2, 2, 1), lambda x, y, z: x * y, origin=(-0.25, -0.25, 0.0)),
         [0.25], (0.5, 0.5, 0.5), normalised((1.0, -1.0, 0.3)), [0.0], (1.0 / s2, 1.0 / s2, 0.0)),
        # f = x, root on the face shared by two cells.
        ("root on a shared face", lattice((2, 1, 1), lambda x, y, z: x), [1.0],
         (1.0, 0.3, 0.6), (1.0, 0.0, 0.0), [0.0], (1.0, 0.0, 0.0)),
        # f = x, root on the face the ray enters by.
        ("root on the entry face", lattice((2, 1, 1), lambda x, y, z: x), [0.0],
         (0.0, 0.3, 0.6), (1.0, 0.0, 0.0), [0.0], (1.0, 0.0, 0.0)),
        # f = (x - 0.2)(y - 0.5)(z - 0.8): three roots of one cubic in one cell.
        ("three roots in a cell", lattice((1, 1, 1), lambda x, y, z: (x - 0.2) * (y - 0.5) * (z - 0.8)),
         [0.0], (0.0, 0.9, 0.05), normalised((1.0, -0.8, 0.9)),
         [0.2 * norm((1.0, -0.8, 0.9)), 0.5 * norm((1.0, -0.8, 0.9)), (0.75 / 0.9) * norm((1.0, -0.8, 0.9))],
         None),
        # f = x + 2y + 3z through the vertex shared by 8 cells.
        ("surface through a vertex", lattice((2, 2, 2), lambda x, y, z: x + 2 * y + 3 * z), [6.0],
         (1.0, 1.0, 1.0), normalised((1.0, 1.3, 0.8)), [0.0], normalised((1.0, 2.0, 3.0))),
        # Two values, each crossed twice: the field is 0, 1, 0 at x = 0, 1, 2,
        # linear in x between.
        ("two values, four crossings", lattice((2, 1, 1), lambda x, y, z: x * (2.0 - x)),
         [0.36, 0.84], (0.0, 0.5, 0.5), (1.0, 0.0, 0.0), [0.36, 0.84, 1.16, 1.64], (1.0, 0.0, 0.0)),
    ]


def norm(v):
    return math.sqrt(sum(c * c for c in v))


def normalised(v):
    n = norm(v)
    return tuple(c / n for c in v)


def field_at(grid, p):
    """The grid's trilinear field at p (through VTK's own interpolation)."""
    values, _ = shared_data.probe(grid, [p])
    return float(values[0])


def field_derivatives(grid, point, direction, s, step=1e-4):
    """|f'| and |f''| along the ray at point + s direction, by central differences
    (the fields here are at most cubic along a ray: exact to rounding)."""
    f = [field_at(grid, [p + (s + k * step) * d for p, d in zip(point, direction)]) for k in (-1, 0, 1)]
    return abs(f[2] - f[0]) / (2 * step), abs(f[2] - 2 * f[1] + f[0]) / step ** 2


def field_gradient(grid, point, direction, s, step=1e-4):
    """|grad f| at point + s direction, by central differences."""
    p = [c + s * d for c, d in zip(point, direction)]
    g = []
    for axis in range(3):
        ahead, behind = list(p), list(p)
        ahead[axis] += step
        behind[axis] -= step
        g.append((field_at(grid, ahead) - field_at(grid, behind)) / (2 * step))
    return math.sqrt(sum(c * c for c in g))


def central_ray_camera(point, direction, back=3.0):
    """A camera whose central pixel's ray runs along `direction` through
    `point`, starting `back` before it."""
    camera = vtkCamera()
    position = [p - back * d for p, d in zip(point, direction)]
    camera.SetPosition(position)
    camera.SetFocalPoint(point)
    up = (0.0, 0.0, 1.0) if abs(direction[2]) < 0.9 else (0.0, 1.0, 0.0)
    camera.SetViewUp(up)
    camera.SetViewAngle(10.0)
    camera.SetClippingRange(0.5, 10.0)
    return camera


@pytest.mark.parametrize("case", hard_cases(), ids=lambda c: c[0])
def test_reference_finds_the_exact_roots(case):
    name, grid, values, point, direction, hits, normal = case
    volume = vtkVolume()
    volume.SetProperty(surface_property(values))
    mapper = REF()
    mapper.SetInputData(grid)
    mapper.SetBlendModeToIsoSurface()
    mapper.SetEarlyTerminationOpacity(1.0)
    volume.SetMapper(mapper)
    back = 3.0
    origin = [p - back * d for p, d in zip(point, direction)]
    rgba = [0.0] * 4
    mapper.IntegrateRay(volume, origin, direction, 0.0, 10.0, rgba)
    print(f"{name}: {rgba[3]:.6f} alpha, t {mapper.GetLastRaySurfaceDistance() - back - hits[0]:.3e} from the root")
    assert rgba[3] == pytest.approx(alpha_of(len(hits)), abs=1e-12), f"{name}: crossings counted"
    assert mapper.GetLastRaySurfaceDistance() == pytest.approx(back + hits[0], abs=1e-12)
    if normal is not None:
        assert np.allclose(mapper.GetLastRaySurfaceNormal(), normal, atol=1e-12)


@pytest.mark.parametrize("double", [False, True], ids=["fp32", "fp64"])
@pytest.mark.parametrize("case", hard_cases(), ids=lambda c: c[0])
def test_gpu_finds_the_exact_roots(case, double):
    name, grid, values, point, direction, hits, normal = case
    volume = vtkVolume()
    volume.SetProperty(surface_property(values))
    mapper = ISO()
    mapper.SetRequestedRenderModeToGPU()
    mapper.SetInputData(grid)
    mapper.SetBlendModeToIsoSurface()
    mapper.SetEarlyTerminationOpacity(1.0)
    mapper.SetUseDoublePrecision(double)
    mapper.CaptureFloatImageOn()
    volume.SetMapper(mapper)
    camera = central_ray_camera(point, direction)
    shared_data.render_volume(volume, camera, 9, 9)
    image = mapper.GetFloatImage()
    centre = 4 * 9 + 4
    alpha = vtk_to_numpy(image.GetPointData().GetArray("RGBA"))[centre, 3]
    depth = vtk_to_numpy(image.GetPointData().GetArray("SurfaceDepth"))[centre]
    n = vtk_to_numpy(image.GetPointData().GetArray("SurfaceNormal"))[centre]
    u = ROUNDOFF[double]
    near = camera.GetClippingRange()[0]
    expected_t = 3.0 - near + hits[0]
    F = max(abs(c) for c in grid.GetPointData().GetScalars().GetRange())
    slope, curvature = field_derivatives(grid, point, direction, hits[0])
    # The bound of the module docstring; at a tangent (f' = 0) the root of
    # f = value moves by sqrt(2 m u F / |f''|) instead.
    if slope > 1e-9:
        bound = CHAIN * u * (expected_t + F / slope)
    else:
        bound = CHAIN * u * expected_t + math.sqrt(2.0 * CHAIN * u * F / curvature)
    assert alpha == pytest.approx(alpha_of(len(hits)), abs=CHAIN * 2.0 ** -24), f"{name}: crossings"
    assert abs(depth - expected_t) <= bound, f"{name}: t {depth} against {expected_t}"
    if normal is not None:
        gradient = field_gradient(grid, point, direction, hits[0])
        normal_bound = 2.0 * CHAIN * ROUNDOFF[False] * F / gradient  # h = 1; normals are fp32
        assert np.abs(n - np.array(normal)).max() <= normal_bound, f"{name}: normal {n}"
    print(f"{name} ({'fp64' if double else 'fp32'}): t error {abs(depth - expected_t):.2e} "
          f"(bound {bound:.2e})")


# -- the shared meshes: GPU against the reference -------------------------------

def mesh_surfaces(name, mode, double, fractions=(0.3, 0.6), size=(WIDTH, HEIGHT), view=(40.0, 25.0, 1.2)):
    grid = shared_data.load(name)
    volume = scenes.data_volume(grid)
    low, high = grid.GetPointData().GetScalars().GetRange(-1)
    prop = volume.GetProperty()
    for i, fraction in enumerate(fractions):
        prop.GetIsoSurfaceValues().SetValue(i, low + fraction * (high - low))
    prop.ShadeOn()
    mapper = ISO()
    mapper.SetRequestedRenderModeToGPU()
    mapper.SetInputData(grid)
    mapper.SetBlendMode(mode)
    mapper.SetEarlyTerminationOpacity(1.0)
    mapper.SetUseDoublePrecision(double)
    mapper.CaptureFloatImageOn()
    volume.SetMapper(mapper)
    window, renderer = shared_data.shared_offscreen_window(*size)
    renderer.RemoveAllViewProps()
    renderer.AddVolume(volume)
    renderer.SetActiveCamera(scenes.make_camera(grid.GetBounds(), *view))
    return grid, volume, mapper, window, renderer


def pixel_ray(camera, x, y, width, height):
    """The reference's ray through pixel (x, y): near point, direction, length."""
    matrix = camera.GetCompositeProjectionTransformMatrix(width / height, -1.0, 1.0)
    inverse = vtkMatrix4x4()
    vtkMatrix4x4.Invert(matrix, inverse)

    def unproject(z):
        p = inverse.MultiplyPoint([2.0 * (x + 0.5) / width - 1.0, 2.0 * (y + 0.5) / height - 1.0, z, 1.0])
        return np.array(p[:3]) / p[3]

    near, far = unproject(-1.0), unproject(1.0)
    return near, far - near, np.linalg.norm(far - near)


def explained_by_moved_values(grid, volume, camera, renderer, x, y, gpu_rgba, gpu_t, delta, bounds):
    """Whether the reference, with every iso value moved by +-delta,
    reproduces the GPU's pixel (x, y): colour and first hit within bounds."""
    prop = volume.GetProperty()
    contours = prop.GetIsoSurfaceValues()
    values = [contours.GetValue(i) for i in range(contours.GetNumberOfContours())]
    reference = REF()
    reference.SetInputData(grid)
    reference.SetBlendMode(volume.GetMapper().GetBlendMode())
    reference.SetEarlyTerminationOpacity(1.0)
    saved = volume.GetMapper()
    volume.SetMapper(reference)
    origin, direction, length = pixel_ray(camera, x, y, *renderer.GetSize())
    color_bound, depth_bound = bounds
    found = False
    try:
        for sign in (1.0, -1.0):
            for i, v in enumerate(values):
                contours.SetValue(i, v + sign * delta)
            rgba = [0.0] * 4
            reference.IntegrateRay(renderer, volume, origin, direction, 0.0, length, rgba)
            t = reference.GetLastRaySurfaceDistance()
            same_hit = (t < 0) == (gpu_t < 0) and (t < 0 or abs(t - gpu_t) <= depth_bound)
            if same_hit and np.abs(np.array(rgba) - gpu_rgba).max() <= color_bound:
                found = True
                break
    finally:
        for i, v in enumerate(values):
            contours.SetValue(i, v)
        volume.SetMapper(saved)
    return found


def check_surfaces(name, mode, double, **scene):
    grid, volume, mapper, window, renderer = mesh_surfaces(name, mode, double, **scene)
    window.Render()
    image = mapper.GetFloatImage()
    gpu, gpu_t, gpu_n = shared_data.point_arrays(image, ["RGBA", "SurfaceDepth", "SurfaceNormal"])
    reference = REF()
    reference.SetInputData(grid)
    reference.SetBlendMode(mode)
    reference.SetEarlyTerminationOpacity(1.0)
    volume.SetMapper(reference)
    out = vtkImageData()
    reference.RenderImage(renderer, volume, out)
    volume.SetMapper(mapper)
    cpu, cpu_t, cpu_n, slope, gradient, cells = shared_data.point_arrays(
        out, ["RGBA", "SurfaceDepth", "SurfaceNormal", "SurfaceSlope", "SurfaceGradient", "Cells"])

    u = ROUNDOFF[double]
    scalars = grid.GetPointData().GetScalars()
    F = max(abs(c) for c in scalars.GetRange(-1))
    b = grid.GetBounds()
    h = ((b[1] - b[0]) * (b[3] - b[2]) * (b[5] - b[4]) / grid.GetNumberOfCells()) ** (1.0 / 3.0)
    prop = volume.GetProperty()
    shading = prop.GetAmbient() + prop.GetDiffuse() + prop.GetSpecular() * prop.GetSpecularPower()
    hit = cpu_t >= 0
    with np.errstate(divide="ignore", invalid="ignore"):
        depth_bound = np.where(hit, CHAIN * u * (np.abs(cpu_t) + F / np.maximum(slope, 1e-300)), 0.0)
        normal_bound = np.where(hit, 2.0 * (CHAIN * ROUNDOFF[False] * F / h + 2.0 * F * depth_bound / h ** 2)
                                / np.maximum(gradient, 1e-300), 0.0)
    passes = mapper.GetLastNumberOfPasses()
    color_bound = CHAIN * u * (1.0 + cells) + shading * np.minimum(normal_bound, 2.0)
    if double:
        color_bound += 2.0 ** -24 * (1 + passes)

    color_error = np.abs(gpu - cpu).max(axis=1)
    depth_error = np.where(hit & (gpu_t >= 0), np.abs(gpu_t - cpu_t), 0.0)
    normal_error = np.where(hit & (gpu_t >= 0), np.abs(gpu_n - cpu_n).max(axis=1), 0.0)
    off = (color_error > color_bound) | ((gpu_t >= 0) != hit) | (depth_error > depth_bound) | \
        (normal_error > normal_bound)
    assert hit.sum() > 0.02 * hit.size, f"{name}: the surfaces should be in view"
    unexplained = []
    width = renderer.GetSize()[0]
    for index in np.flatnonzero(off):
        x, y = index % width, index // width
        bounds = (color_bound[index] + shading * 2.0 * CHAIN * u, max(depth_bound[index], 1e3 * CHAIN * u))
        if not explained_by_moved_values(grid, volume, renderer.GetActiveCamera(), renderer, x, y,
                                         gpu[index], gpu_t[index], CHAIN * u * F, bounds):
            unexplained.append((x, y, color_error[index], depth_error[index], normal_error[index]))
    both = hit & (gpu_t >= 0)
    h_units = depth_error[both].max() / h
    print(f"{name} {'fp64' if double else 'fp32'} {'alone' if mode == ISO.ISOSURFACE_BLEND else 'in volume'}: "
          f"{both.sum()} hits, t error max {depth_error[both].max():.2e} ({h_units:.1e} cells), "
          f"median {np.median(depth_error[both]):.2e}; normal error max {normal_error[both].max():.2e}; "
          f"colour error max {color_error.max():.2e}; {off.sum()} pixels decided by rounding, "
          f"{len(unexplained)} unexplained")
    assert not unexplained, f"{name}: pixels off the bounds and not within rounding of the iso values: {unexplained[:5]}"
    return depth_error[both].max() / h, normal_error[both].max(), off.sum()


@pytest.mark.parametrize("name", ["hexa", "bluntfin", "comb", "disk"])
@pytest.mark.parametrize("mode", [ISO.ISOSURFACE_BLEND, ISO.COMPOSITE_ISOSURFACE_BLEND], ids=["alone", "in-volume"])
def test_surfaces_match_reference(name, mode):
    check_surfaces(name, mode, False)


def test_decisions_by_rounding_are_within_rounding_of_the_values():
    """At 128^2 from this view, one of hexa.vtk's rays meets the 0.6 surface
    within single-precision rounding of the mesh's boundary, right at the
    ray's exit: fp32 counts it, double does not. That pixel must be the exact
    result for iso values moved within that rounding."""
    _, _, decided = check_surfaces("hexa", ISO.ISOSURFACE_BLEND, False, size=(128, 128),
                                   view=(30.0, 20.0, 1.0))
    assert decided >= 1, "the scene should have a pixel decided by rounding"


@pytest.mark.parametrize("name", ["hexa", "bluntfin", "disk"])
def test_double_precision_hits_within_a_millionth_of_a_cell(name):
    cells, normal, _ = check_surfaces(name, ISO.ISOSURFACE_BLEND, True)
    assert cells <= 1e-6, f"{name}: fp64 hits off by {cells:.2e} cells"
    assert normal <= 1e-6


def test_normals_follow_the_gradient_through_the_volume_matrix():
    """A lattice with f = x + 2y + 3z, scaled by (2, 1, 0.5) and turned:
    the world normal is the transformed gradient, M^-T (1, 2, 3), normalised."""
    grid = lattice((3, 3, 3), lambda x, y, z: x + 2 * y + 3 * z)
    volume = vtkVolume()
    volume.SetProperty(surface_property([6.0], opacity=1.0))
    volume.SetScale(2.0, 1.0, 0.5)
    volume.RotateZ(30.0)
    volume.SetPosition(1.0, -2.0, 0.5)
    mapper = ISO()
    mapper.SetRequestedRenderModeToGPU()
    mapper.SetInputData(grid)
    mapper.SetBlendModeToIsoSurface()
    mapper.CaptureFloatImageOn()
    volume.SetMapper(mapper)
    shared_data.render_volume(volume, scenes.make_camera(volume.GetBounds(), 20.0, 30.0, 1.0), WIDTH, HEIGHT)
    depth, normals = shared_data.point_arrays(mapper.GetFloatImage(), ["SurfaceDepth", "SurfaceNormal"])
    m = np.array([[volume.GetMatrix().GetElement(i, j) for j in range(3)] for i in range(3)])
    expected = np.linalg.solve(m.T, np.array([1.0, 2.0, 3.0]))
    expected /= np.linalg.norm(expected)
    hit = depth >= 0
    assert hit.sum() > 100
    assert np.abs(normals[hit] - expected).max() < 1e-5


@pytest.mark.parametrize("mode,baseline", [(ISO.ISOSURFACE_BLEND, "TestIsoSurfaces_alone"),
                                           (ISO.COMPOSITE_ISOSURFACE_BLEND, "TestIsoSurfaces_inVolume")])
def test_regression_images(mode, baseline, tmp_path):
    grid, volume, camera = scenes.default_scene()
    low, high = grid.GetPointData().GetScalars().GetRange()
    prop = volume.GetProperty()
    for i, fraction in enumerate((0.25, 0.5, 0.75)):
        prop.GetIsoSurfaceValues().SetValue(i, low + fraction * (high - low))
    prop.ShadeOn()
    if mode == ISO.ISOSURFACE_BLEND:
        # Opaque surfaces: VTK's comparison ignores differences under 105/255.
        opaque = vtkPiecewiseFunction()
        opaque.AddPoint(low, 1.0)
        opaque.AddPoint(high, 1.0)
        prop.SetScalarOpacity(opaque)
    mapper = ISO()
    mapper.SetRequestedRenderModeToGPU()
    mapper.SetInputData(grid)
    mapper.SetBlendMode(mode)
    volume.SetMapper(mapper)
    window, _ = shared_data.render_volume(volume, camera, WIDTH * 2, HEIGHT * 2)
    assert regression_test(window, baseline, tmp_path)


def test_variants_follow_the_blend_mode():
    """Shader variants are built for the parts in use, and only on change."""
    grid, volume, mapper, window, renderer = mesh_surfaces("hexa", ISO.COMPOSITE_BLEND, False)
    window.Render()
    builds = mapper.GetNumberOfShaderBuilds()
    window.Render()
    assert mapper.GetNumberOfShaderBuilds() == builds
    no_surfaces = mapper.GetFloatImage().GetPointData().GetArray("SurfaceDepth")
    assert no_surfaces is None, "COMPOSITE_BLEND shows no surfaces"
    mapper.SetBlendModeToIsoSurface()
    window.Render()
    assert mapper.GetNumberOfShaderBuilds() == builds + 1
    alone = shared_data.point_arrays(mapper.GetFloatImage(), ["RGBA"])[0]
    mapper.SetBlendModeToCompositeIsoSurface()
    window.Render()
    assert mapper.GetNumberOfShaderBuilds() == builds + 2
    inside = shared_data.point_arrays(mapper.GetFloatImage(), ["RGBA"])[0]
    assert inside[:, 3].sum() > alone[:, 3].sum(), "the volume adds to the surfaces"
    volume.GetProperty().GetIsoSurfaceValues().SetNumberOfContours(0)
    window.Render()
    assert mapper.GetFloatImage().GetPointData().GetArray("SurfaceDepth") is None, \
        "no values: the volume variant again"


def test_hydrogen_surfaces_against_marching_cubes():
    """The seed's experiment (Utilities/Benchmarks/HydrogenIsoSurfaces.py, a
    smaller image): this mapper's hits lie on the exact trilinear surface to
    rounding (fp64 within 1e-6 of a voxel, as asked; fp32 within 1e-4, the
    largest the single-precision bound of test_surfaces_match_reference
    reaches on the shared meshes), while the polygonal surfaces of marching
    cubes and of the tetrahedralised grid are off by a good part of a voxel."""
    import sys

    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "Utilities", "Benchmarks"))
    import HydrogenIsoSurfaces as study

    results, images = study.run(rate=4, size=128)
    methods = results["methods"]
    assert methods["this mapper, fp64"][0]["max"] <= 1e-6
    assert methods["this mapper, fp32"][0]["max"] <= 1e-4
    assert methods["this mapper, fp32"][0]["unprojected"] == 0
    for name in ("marching cubes", "tetrahedra"):
        for s in methods[name]:
            assert s["rms"] > 1e-2, f"{name}: its triangles cut across the trilinear surface"
    assert all(a > 0 for a in results["ambiguous"]), "the values go through ambiguous faces"
    for name, per_value in methods.items():
        print(name, ", ".join(f"max {s['max']:.2e} RMS {s['rms']:.2e}" for s in per_value))


def quadratic_lattice(n=8, half=2.0):
    """n^3 cubes over [-half, half]^3 with f = x^2 + y^2 + z^2 at the points:
    each cell's trilinear field has its own gradient, which jumps across
    faces."""
    return lattice((n, n, n), lambda x, y, z: x * x + y * y + z * z, (-half,) * 3, 2.0 * half / n)


def shaded_surface_volume(value, scalar_range=(0.0, 12.0)):
    volume = scenes.volume_from_nodes([(scalar_range[0], (0.8, 0.8, 0.8)), (scalar_range[1], (0.8, 0.8, 0.8))],
                                      [(scalar_range[0], 1.0), (scalar_range[1], 1.0)])
    volume.GetProperty().GetIsoSurfaceValues().SetValue(0, value)
    volume.GetProperty().ShadeOn()
    return volume


def surface_normal(mapper, volume, origin, direction):
    rgba = [0.0] * 4
    mapper.IntegrateRay(volume, origin, direction, 0.0, 100.0, rgba)
    assert mapper.GetLastRaySurfaceDistance() > 0.0
    return np.array(mapper.GetLastRaySurfaceNormal())


def test_smooth_normals_are_continuous_across_faces():
    """f = r^2 sampled on a lattice of cubes (0.5 wide), the surface r^2 = 2,
    two rays down z on either side of the face x = 0.5: the exact gradients
    of the two cells differ (the chords of x^2 over [0, 0.5] and [0.5, 1]
    have slopes 0.5 and 1.5), the smooth normals (the point gradients
    interpolated, stored in float) agree to 1e-4. On a linear field both are
    the field's gradient."""
    grid = quadratic_lattice()
    volume = shaded_surface_volume(2.0)
    normals = {}
    for mode in ("Exact", "Smooth"):
        mapper = hexraycast.vtkHexahedralReferenceMapper()
        mapper.SetInputData(grid)
        mapper.SetBlendModeToIsoSurface()
        getattr(mapper, "SetSurfaceNormalModeTo" + mode)()
        normals[mode] = [surface_normal(mapper, volume, (0.5 + d, 0.3, 5.0), (0.0, 0.0, -1.0))
                         for d in (-1e-7, 1e-7)]
    exact, smooth = normals["Exact"], normals["Smooth"]
    assert np.abs(exact[0] - exact[1]).max() > 0.05, "the exact gradient jumps at the face"
    assert np.abs(smooth[0] - smooth[1]).max() < 1e-4, "the smooth normal does not"
    # Near the true normal of the sphere there (the point / its length).
    point = np.array([0.5, 0.3, math.sqrt(2.0 - 0.25 - 0.09)])
    assert np.dot(smooth[0], point / np.linalg.norm(point)) > 0.99
    # A linear field: every cell's gradient and every point gradient is (1, 2, 3).
    linear = lattice((8, 8, 8), lambda x, y, z: x + 2.0 * y + 3.0 * z, (-2.0,) * 3, 0.5)
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(linear)
    mapper.SetBlendModeToIsoSurface()
    mapper.SetSurfaceNormalModeToSmooth()
    n = surface_normal(mapper, shaded_surface_volume(0.7, (-12.0, 12.0)), (0.3, 0.1, 5.0), (0.0, 0.0, -1.0))
    assert n == pytest.approx(np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0), abs=1e-6)


@pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs an X server (Xvfb)")
def test_smooth_normals_on_both_paths_and_their_bytes():
    """hydrogen, shaded surfaces with smooth normals: the GPU path's float
    image and normals against the CPU path's (float rounding of the stored
    point gradients and of the shading); the point gradients' 12 B per point
    are uploaded, and counted, only while smooth normals light surfaces."""
    grid = shared_data.load("hydrogen")
    low, high = grid.GetPointData().GetScalars().GetRange()
    volume = shaded_surface_volume(low + 0.1 * (high - low), (low, high))
    camera = scenes.make_camera(grid.GetBounds(), 30.0, 20.0, 1.3)
    captured, bytes_per_cell = {}, {}
    for path in ("GPU", "CPU"):
        for mode in ("Smooth", "Exact"):
            mapper = hexraycast.vtkHexahedralRayCastMapper()
            mapper.SetInputData(grid)
            getattr(mapper, "SetRequestedRenderModeTo" + path)()
            getattr(mapper, "SetSurfaceNormalModeTo" + mode)()
            mapper.SetBlendModeToIsoSurface()
            mapper.CaptureFloatImageOn()
            volume.SetMapper(mapper)
            shared_data.render_volume(volume, camera, 96, 96)
            captured[(path, mode)] = shared_data.point_arrays(mapper.GetFloatImage(),
                                                              ("RGBA", "SurfaceNormal", "SurfaceDepth"))
            bytes_per_cell[(path, mode)] = mapper.GetLastBytesPerCell()
    (g_rgba, g_normal, g_depth), (c_rgba, c_normal, c_depth) = captured[("GPU", "Smooth")], captured[("CPU", "Smooth")]
    hit = (g_depth >= 0) & (c_depth >= 0) & (np.abs(g_depth - c_depth) < 1e-4)
    assert hit.mean() > 0.1
    assert np.abs(g_normal[hit] - c_normal[hit]).max() < 1e-4
    assert np.abs(g_rgba - c_rgba).max() < 64 * 2.0 ** -24 * 4
    assert np.abs(captured[("CPU", "Smooth")][1][hit] - captured[("CPU", "Exact")][1][hit]).max() > 1e-3
    mesh = hexraycast.vtkHexahedralRayCastMapper()
    mesh.SetInputData(grid)
    packed = mesh.UpdateMesh()
    gradient_bytes = 12.0 * packed.GetNumberOfPoints() / packed.GetNumberOfCells()
    assert bytes_per_cell[("GPU", "Smooth")] - bytes_per_cell[("GPU", "Exact")] == pytest.approx(gradient_bytes)
    print(f"smooth normals: GPU - CPU normals {np.abs(g_normal[hit] - c_normal[hit]).max():.2e}, "
          f"{gradient_bytes:.1f} B per cell on the GPU path")
