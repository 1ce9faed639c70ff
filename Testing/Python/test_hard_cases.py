"""Hard cases for hexahedral ray casting, each with its expected image (a
closed form, or the CPU reference in adaptive mode) and the measured error of
the CPU reference's Gauss mode, the GPU in single precision and the GPU in
double precision.

    DISPLAY=... /usr/bin/python3 Testing/Python/test_hard_cases.py   # prints the table

Bounds: the CPU's Gauss mode against its adaptive mode is held to its a
priori Gauss bound (checked ray by ray elsewhere; here 1e-6 with 5 points),
the GPU to m u (1 + N) with m = 64, u = 2^-24 (fp32) or 2^-53 plus 2^-24 per
peeling pass for its float32 target (fp64), N the cells on the ray, as in
test_gpu_mapper.py; silhouette and edge pixels may differ on at most 0.5 %.
"""

import math
import os
import sys

import numpy as np
import pytest

import hexraycast
from hexraycast import scenes
import shared_data
from hexraycast.numpy_support import image_to_rgba
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkRenderingCore import vtkCamera

SIZE = 48


def lattice(n=6, rotation=0.0, offset=0.0, field=hexraycast.vtkHexahedralLatticeSource.WAVE,
            length=(1.0, 1.0, 1.0)):
    source = hexraycast.vtkHexahedralLatticeSource()
    source.SetDimensions(n, n, n)
    source.SetLength(*length)
    source.SetRotationZ(rotation)
    source.SetTranslation(offset, offset, offset)
    source.SetField(field)
    source.Update()
    return source.GetOutput()


def volume_with(nodes, unit_distance=0.2):
    """nodes: (scalar, (r, g, b), opacity)."""
    return scenes.volume_from_nodes([(x, rgb) for x, rgb, _ in nodes], [(x, a) for x, _, a in nodes],
                                    unit_distance)


def ramp(low=0.0, high=1.0, opacity=0.6):
    return volume_with([(low, (0.2, 0.3, 0.9), 0.05), (0.5 * (low + high), (0.9, 0.9, 0.9), opacity),
                        (high, (0.9, 0.1, 0.1), 0.3)])


def camera_looking_at(centre, direction, distance=3.0, up=(0.0, 0.0, 1.0), parallel=None):
    camera = vtkCamera()
    camera.SetFocalPoint(centre)
    camera.SetPosition([c - distance * d for c, d in zip(centre, direction)])
    camera.SetViewUp(up)
    camera.SetClippingRange(0.05 * distance, 3.0 * distance)
    if parallel:
        camera.ParallelProjectionOn()
        camera.SetParallelScale(parallel)
    return camera


def cpu(grid, volume, camera, adaptive=False, points=5):
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    mapper.SetEarlyTerminationOpacity(1.0)
    mapper.SetNumberOfGaussPoints(points)
    if adaptive:
        mapper.SetIntegrationModeToAdaptive()
    image = vtkImageData()
    mapper.RenderImage(volume, camera, SIZE, SIZE, image)
    assert mapper.GetNumberOfTruncatedRays() == 0, "a ray was trapped"
    cells = vtk_to_numpy(image.GetPointData().GetArray("Cells")).reshape(SIZE, SIZE)
    return image_to_rgba(image), cells


def gpu(grid, volume, camera, double, points=5):
    mapper = hexraycast.vtkHexahedralRayCastMapper()
    mapper.SetRequestedRenderModeToGPU()
    mapper.SetInputData(grid)
    mapper.SetEarlyTerminationOpacity(1.0)
    mapper.SetNumberOfGaussPoints(points)
    mapper.SetUseDoublePrecision(double)
    mapper.CaptureFloatImageOn()
    volume.SetMapper(mapper)
    shared_data.render_volume(volume, camera, SIZE, SIZE)
    result = image_to_rgba(mapper.GetFloatImage()).astype(np.float64)
    passes = mapper.GetLastNumberOfPasses()
    return result, passes, mapper.GetLastNumberOfTruncatedRays()


def case_rotated_matches_plain():
    """The 45-degree lattice seen by a camera turned with it equals the plain one."""
    plain = lattice()
    camera = camera_looking_at((0.5, 0.5, 0.5), (0.6, 0.7, -0.39))
    expected, _ = cpu(plain, ramp(), camera, adaptive=True)
    c, s = math.cos(math.radians(45.0)), math.sin(math.radians(45.0))
    d = (0.6, 0.7, -0.39)
    turned = camera_looking_at((0.5, 0.5, 0.5), (c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]))
    return lattice(rotation=45.0), ramp(), turned, expected


def case_offset():
    """The lattice moved by 1e6 on every axis, camera moved with it."""
    plain = lattice()
    camera = camera_looking_at((0.5, 0.5, 0.5), (0.6, 0.7, -0.39))
    expected, _ = cpu(plain, ramp(), camera, adaptive=True)
    moved = camera_looking_at((0.5 + 1e6, 0.5 + 1e6, 0.5 + 1e6), (0.6, 0.7, -0.39))
    return lattice(offset=1e6), ramp(), moved, expected


def case_flat():
    """Cells of aspect 1e-6 (a slab 1e-6 thick in z), seen at an angle."""
    grid = lattice(n=5, length=(1.0, 1.0, 1e-6))
    return grid, ramp(0.0, 1.0, opacity=1.0), camera_looking_at((0.5, 0.5, 0.0), (0.3, 0.2, -0.93)), None


def case_grid_lines():
    """Axis-aligned parallel rays, every pixel centre on a grid line of a
    constant-field lattice: each must see exactly the box's depth once."""
    n = 8
    grid = lattice(n=n, field=hexraycast.vtkHexahedralLatticeSource.CONSTANT)
    volume = volume_with([(0.0, (0.3, 0.6, 0.9), 0.4), (2.0, (0.3, 0.6, 0.9), 0.4)], 0.5)
    # Parallel scale s spans 2 s over SIZE pixels; pixel centres at (i + 1/2) 2 s / SIZE - s.
    # With s = SIZE / (2 n) ... choose s so that the spacing is 1 / (2 n): centres on lines
    # and half-way between them.
    scale = SIZE / (4.0 * n)
    camera = camera_looking_at((0.5 + 0.5 / SIZE * 2 * scale, 0.5 + 0.5 / SIZE * 2 * scale, 0.5),
                               (0.0, 0.0, -1.0), up=(0.0, 1.0, 0.0), parallel=scale)
    sigma = 0.4 / 0.5
    expected = np.zeros((SIZE, SIZE, 4))
    y, x = np.mgrid[0:SIZE, 0:SIZE]
    px = (x + 0.5) * 2 * scale / SIZE - scale + 0.5 + 0.5 / SIZE * 2 * scale
    py = (y + 0.5) * 2 * scale / SIZE - scale + 0.5 + 0.5 / SIZE * 2 * scale
    inside = (px > 1e-9) & (px < 1 - 1e-9) & (py > 1e-9) & (py < 1 - 1e-9)
    alpha = 1.0 - math.exp(-sigma * 1.0)
    expected[inside] = [0.3 * alpha, 0.6 * alpha, 0.9 * alpha, alpha]
    # A ray along the box's own outer faces may count as in or out: not compared.
    on_boundary = np.isclose(px, 0.0) | np.isclose(px, 1.0) | np.isclose(py, 0.0) | np.isclose(py, 1.0)
    expected[on_boundary & (px > -1e-9) & (px < 1 + 1e-9) & (py > -1e-9) & (py < 1 + 1e-9)] = np.nan
    return grid, volume, camera, expected


def case_thick():
    """Optical depth above 1e3: saturates to alpha 1 with no NaN."""
    grid = lattice(field=hexraycast.vtkHexahedralLatticeSource.CONSTANT)
    volume = volume_with([(0.0, (0.5, 0.5, 0.5), 1.0), (2.0, (0.5, 0.5, 0.5), 1.0)], 1e-3)
    return grid, volume, camera_looking_at((0.5, 0.5, 0.5), (0.6, 0.7, -0.39)), None


def case_thin():
    """Optical depth under 1e-8: the small contribution is kept."""
    grid = lattice(field=hexraycast.vtkHexahedralLatticeSource.CONSTANT)
    volume = volume_with([(0.0, (0.5, 0.5, 0.5), 1e-9), (2.0, (0.5, 0.5, 0.5), 1e-9)], 1.0)
    return grid, volume, camera_looking_at((0.5, 0.5, 0.5), (0.6, 0.7, -0.39)), None


def case_step():
    """A transfer function with a step (two nodes at one scalar)."""
    volume = volume_with([(0.0, (0.1, 0.1, 0.8), 0.05), (0.5, (0.1, 0.1, 0.8), 0.05),
                          (0.5, (0.9, 0.4, 0.1), 0.8), (1.0, (0.9, 0.4, 0.1), 0.8)])
    return lattice(), volume, camera_looking_at((0.5, 0.5, 0.5), (0.6, 0.7, -0.39)), None


def case_many_nodes():
    """300 transfer-function nodes, many inside each cell's range."""
    rng = np.random.default_rng(7)
    nodes = [(v, tuple(rng.random(3)), 0.5 * rng.random()) for v in np.linspace(0.0, 1.0, 300)]
    return lattice(), volume_with(nodes), camera_looking_at((0.5, 0.5, 0.5), (0.6, 0.7, -0.39)), None


def case_twisted():
    """Twisted cells with strongly non-planar faces (interior points moved by
    up to 0.4 of a cell)."""
    source = hexraycast.vtkHexahedralLatticeSource()
    source.SetDimensions(6, 6, 6)
    source.SetJitter(0.4)
    source.Update()
    return source.GetOutput(), ramp(), camera_looking_at((0.5, 0.5, 0.5), (0.6, 0.7, -0.39)), None


def case_parallel_to_faces():
    """Rays parallel to the x faces (direction in the y-z plane), through a
    lattice whose x grid planes fall between and on pixel centres."""
    return lattice(n=8), ramp(), camera_looking_at((0.5, 0.5, 0.5), (0.0, 0.6, -0.8), up=(1.0, 0.0, 0.0),
                                                  parallel=0.75), None


def case_camera_on_face():
    """The camera exactly on the top boundary face, looking down into the mesh.
    (In single precision the pixel rays come from unprojecting the near and
    far planes, whose error grows with far / near: 300 here. With a near
    plane at 1e-4 of the far one, errors reach 1e-4 in single precision; use
    double precision for such cameras.)"""
    camera = camera_looking_at((0.5, 0.5, 0.0), (0.1, 0.05, -1.0), distance=1.0)
    camera.SetPosition(0.4, 0.45, 1.0)
    camera.SetClippingRange(1e-2, 3.0)
    camera.SetViewAngle(50.0)
    return lattice(), ramp(), camera, None


def case_near_plane_cuts():
    """The camera outside, its near plane inside the mesh."""
    camera = camera_looking_at((0.5, 0.5, 0.5), (0.6, 0.7, -0.39), distance=1.6)
    camera.SetClippingRange(1.2, 4.0)
    return lattice(), ramp(), camera, None


def case_node_at_vertex_values():
    """Transfer-function nodes exactly at vertex scalars (the LINEAR field on a
    4-lattice takes the values (i + 2 j + 3 k) / 4)."""
    nodes = [(v / 4.0, (0.2 + 0.1 * (v % 7), 0.5, 0.9 - 0.1 * (v % 5)), 0.1 + 0.05 * (v % 3))
             for v in range(0, 25)]
    grid = lattice(n=4, field=hexraycast.vtkHexahedralLatticeSource.LINEAR)
    return grid, volume_with(nodes), camera_looking_at((0.5, 0.5, 0.5), (0.6, 0.7, -0.39)), None


def with_field(grid, field):
    """The grid with its point scalars replaced by field(x, y, z)."""
    from vtkmodules.util.numpy_support import numpy_to_vtk

    xyz = vtk_to_numpy(grid.GetPoints().GetData()).astype(np.float64)
    scalars = numpy_to_vtk(np.ascontiguousarray(field(xyz[:, 0], xyz[:, 1], xyz[:, 2])), deep=True)
    scalars.SetName("field")
    grid.GetPointData().SetScalars(scalars)
    return grid


def case_zero_volume_and_inverted():
    """A lattice with a layer of zero-volume cells (one plane of points moved
    onto the next) and a layer of inverted cells (another plane moved past
    its neighbour): no ray may be trapped (none reaches the step bound), and
    the GPU integrates what the reference does."""
    from vtkmodules.vtkCommonCore import vtkPoints

    grid = lattice(n=6, field=hexraycast.vtkHexahedralLatticeSource.LINEAR)
    xyz = vtk_to_numpy(grid.GetPoints().GetData()).astype(np.float64).copy()
    xyz[np.isclose(xyz[:, 0], 0.6), 0] = 0.4   # cells between x = 0.4 and 0.6: zero volume
    xyz[np.isclose(xyz[:, 1], 0.4), 1] = 0.7   # cells between y = 0.4 and 0.6: inverted
    points = vtkPoints()
    from vtkmodules.util.numpy_support import numpy_to_vtk

    points.SetData(numpy_to_vtk(xyz, deep=True))
    grid.SetPoints(points)
    return grid, ramp(0.0, 1.0), camera_looking_at((0.5, 0.5, 0.5), (0.6, 0.7, -0.39)), None


def case_constant_between_nodes():
    """A constant field between two colour and opacity nodes (the seed's
    formulas divide by f(t_back) - f(t_front) there); the adaptive reference
    is then C (1 - exp(-sigma L)) along each ray's length L in the box."""
    grid = with_field(lattice(n=5), lambda x, y, z: 0.3 + 0.0 * x)
    return grid, ramp(0.0, 1.0), camera_looking_at((0.5, 0.5, 0.5), (0.6, 0.7, -0.39)), None


def case_no_cubic_term():
    """c7 = 0 (a bilinear field, f = xy + z): the cubic along every ray is a
    quadratic."""
    grid = with_field(lattice(n=5), lambda x, y, z: x * y + z)
    return grid, ramp(0.0, 2.0), camera_looking_at((0.5, 0.5, 0.5), (0.6, 0.7, -0.39)), None


def case_tiny_cubic_term():
    """A leading coefficient 1e-9 of the others (f = x + y + z + 1e-9 xyz):
    the cubic nearly degenerates, its extremum runs off to infinity."""
    grid = with_field(lattice(n=5), lambda x, y, z: x + y + z + 1e-9 * x * y * z)
    return grid, ramp(0.0, 3.0), camera_looking_at((0.5, 0.5, 0.5), (0.6, 0.7, -0.39)), None


CASES = {
    "lattice turned 45 degrees (vs plain, camera turned)": case_rotated_matches_plain,
    "lattice offset by 1e6 (vs plain, camera moved)": case_offset,
    "cells of aspect 1e-6": case_flat,
    "rays along grid lines (closed form)": case_grid_lines,
    "optical depth over 1e3": case_thick,
    "optical depth under 1e-8": case_thin,
    "transfer function with a step": case_step,
    "300 transfer-function nodes": case_many_nodes,
    "twisted cells, non-planar faces": case_twisted,
    "rays parallel to faces": case_parallel_to_faces,
    "camera exactly on a boundary face": case_camera_on_face,
    "near plane cutting the mesh": case_near_plane_cuts,
    "nodes exactly at vertex values": case_node_at_vertex_values,
    "zero-volume and inverted cells": case_zero_volume_and_inverted,
    "constant field between two nodes": case_constant_between_nodes,
    "no cubic term (c7 = 0)": case_no_cubic_term,
    "leading coefficient 1e-9": case_tiny_cubic_term,
}


def measure(name):
    grid, volume, camera, expected = CASES[name]()
    gauss, cells = cpu(grid, volume, camera)
    truth = expected if expected is not None else cpu(grid, volume, camera, adaptive=True)[0]
    judged = ~np.isnan(truth).any(axis=2)  # pixels the case does not judge are NaN
    truth = np.where(np.isnan(truth), gauss, truth)
    rows = {"CPU reference, Gauss 5": (np.abs(gauss - truth).max(axis=2), None)}
    if os.environ.get("DISPLAY"):
        for double in (False, True):
            image, passes, truncated = gpu(grid, volume, camera, double)
            assert truncated == 0, f"{name}: {truncated} rays trapped"
            u = 2.0 ** -53 if double else 2.0 ** -24
            bound = 64 * u * (1 + cells) + (2.0 ** -24 * (1 + passes) if double else 0.0)
            error = np.where(judged, np.abs(image - gauss).max(axis=2), 0.0)
            rows["GPU fp64" if double else "GPU fp32"] = (error, bound)
    return truth, rows


@pytest.mark.parametrize("name", list(CASES))
def test_hard_case(name):
    truth, rows = measure(name)
    assert np.isfinite(truth).all()
    error, _ = rows["CPU reference, Gauss 5"]
    assert error.max() < 1e-6, f"{name}: the Gauss mode is off by {error.max()}"
    for label, (error, bound) in rows.items():
        if bound is None:
            continue
        assert np.isfinite(error).all(), f"{name}, {label}: NaN"
        over = (error > bound).sum()
        assert over <= 0.005 * error.size, (
            f"{name}, {label}: {over} pixels over the bound, worst {error.max():.3g}")
    if "under 1e-8" in name:
        # The tiny contribution is kept, to relative accuracy. In single
        # precision a span's length is a difference of two t of the order of
        # the camera distance D, so it carries a relative error of u D / h for
        # cells of size h, on top of the chain of roundings.
        # (Silhouette pixels may differ, as everywhere: 0.5 % of them.)
        covered = truth[..., 3] > 0
        assert truth[..., 3].max() > 1e-10
        for label in ("GPU fp32", "GPU fp64"):
            if label in rows:
                u = 2.0 ** -24  # both end in a float32 render target
                relative = rows[label][0][covered] / truth[..., 3][covered]
                over = (relative > 64 * u * (1 + 6 * 3 ** 0.5) * 3.0 * 6).sum()
                assert over <= 0.005 * covered.sum(), (label, over, relative.max())


def main():
    print(f"Errors over {SIZE} x {SIZE} pixels: maximum, and for the GPU also the 99.5th")
    print("percentile (silhouette pixels aside). Regenerate with")
    print("`DISPLAY=... /usr/bin/python3 Testing/Python/test_hard_cases.py`.")
    print()
    print("| case | CPU Gauss 5 vs expected | GPU fp32 vs CPU (99.5 % / max) | GPU fp64 vs CPU (99.5 % / max) |")
    print("|---|---|---|---|")
    for name in CASES:
        truth, rows = measure(name)
        cells = [f"{rows['CPU reference, Gauss 5'][0].max():.1e}"]
        for key in ("GPU fp32", "GPU fp64"):
            if key in rows:
                error = rows[key][0]
                cells.append(f"{np.percentile(error, 99.5):.1e} / {error.max():.1e}")
            else:
                cells.append("n/a")
        print(f"| {name} | " + " | ".join(cells) + " |")


# -- the walk in non-convex cells, against point location ----------------------

def point_location_integral(grid, mesh, volume, origin, direction, length, samples):
    """The ray's colour and opacity without a walk: the cell at each of
    `samples` midpoints found by a cell locator, the packed cell's own field
    there (vtkHexahedralMesh.EvaluateField), emission and absorption summed
    by the midpoint rule."""
    from vtkmodules.vtkCommonDataModel import vtkGenericCell, vtkStaticCellLocator

    locator = vtkStaticCellLocator()
    locator.SetDataSet(grid)
    locator.BuildLocator()
    packed = {mesh.GetInputCellId(c): c for c in range(mesh.GetNumberOfCells())}
    prop = volume.GetProperty()
    ctf, pwf = prop.GetRGBTransferFunction(0), prop.GetScalarOpacity(0)
    unit = prop.GetScalarOpacityUnitDistance(0)
    cell, pcoords, weights = vtkGenericCell(), [0.0] * 3, [0.0] * 8
    dt = length / samples
    color, transmittance = np.zeros(3), 1.0
    rgb = [0.0] * 3
    for i in range(samples):
        p = origin + direction * ((i + 0.5) * dt)
        found = locator.FindCell(p, 1e-12, cell, pcoords, weights)
        if found < 0 or found not in packed:
            continue
        s = mesh.EvaluateField(packed[found], p)
        alpha = 1.0 - math.exp(-pwf.GetValue(s) / unit * dt)
        ctf.GetTable(s, s, 1, rgb)
        color += transmittance * alpha * np.array(rgb)
        transmittance *= 1.0 - alpha
    return np.append(color, 1.0 - transmittance)


HEX_FACES = np.array([[0, 4, 7, 3], [1, 2, 6, 5], [0, 1, 5, 4], [3, 7, 6, 2], [0, 3, 2, 1], [4, 5, 6, 7]])


def count_non_convex_cells(grid, tolerance=1e-6):
    """Hexahedra with a vertex outside one of their own triangle planes (each
    face split along the diagonal through its lowest point id) by more than
    `tolerance` of their size."""
    from vtkmodules.util.numpy_support import vtk_to_numpy

    points = vtk_to_numpy(grid.GetPoints().GetData()).astype(np.float64)
    types = vtk_to_numpy(grid.GetCellTypesArray())
    ids = vtk_to_numpy(grid.GetCells().GetConnectivityArray())
    offsets = vtk_to_numpy(grid.GetCells().GetOffsetsArray())
    hexes = np.array([ids[offsets[c]:offsets[c] + 8] for c in np.nonzero(types == 12)[0]])
    p = points[hexes]                                   # cells x 8 x 3
    centre = p.mean(axis=1)
    size = np.linalg.norm(p.max(axis=1) - p.min(axis=1), axis=1)
    outside = np.zeros(len(hexes), dtype=bool)
    for face in HEX_FACES:
        corners = hexes[:, face]
        lowest = np.argmin(corners, axis=1) % 2
        for k in range(2):
            split = np.where(lowest[:, None] == 0, [[0, 1, 2], [0, 2, 3]][k], [[0, 1, 3], [1, 2, 3]][k])
            q = np.take_along_axis(p[:, face], split[:, :, None], axis=1)
            n = np.cross(q[:, 1] - q[:, 0], q[:, 2] - q[:, 0])
            n *= np.sign(np.einsum("ij,ij->i", n, q.mean(axis=1) - centre))[:, None]
            n /= np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]
            height = np.einsum("ijk,ik->ij", p - q[:, :1], n)
            outside |= height.max(axis=1) > tolerance * size
    return int(outside.sum())


def pixel_rays(camera, width, height, pixels):
    from vtkmodules.vtkCommonMath import vtkMatrix4x4

    matrix = camera.GetCompositeProjectionTransformMatrix(width / height, -1.0, 1.0)
    inverse = vtkMatrix4x4()
    vtkMatrix4x4.Invert(matrix, inverse)
    for x, y in pixels:
        ends = []
        for z in (-1.0, 1.0):
            p = inverse.MultiplyPoint([2.0 * (x + 0.5) / width - 1.0, 2.0 * (y + 0.5) / height - 1.0, z, 1.0])
            ends.append(np.array(p[:3]) / p[3])
        d = ends[1] - ends[0]
        yield (x, y), ends[0], d / np.linalg.norm(d), np.linalg.norm(d)


# Rays that the nearest-plane walk once sent off the mesh through non-convex
# cells (the disk's inner block, 1791 of its cells, seen as in the ParaView
# test at 400 x 300). Not the crushed can: its tangled cells overlap, so
# that a point can lie in two cells, and VTK's cell location (isoparametric,
# with bilinear faces) and the walk (every cell crossed, triangulated faces)
# do not describe the same volume there.
NON_CONVEX_RAYS = [
    ("disk", (30.0, 20.0, 1.3), (400, 300), [(208, 210), (231, 197), (228, 209)]),
]


@pytest.mark.parametrize("name,view,size,pixels", NON_CONVEX_RAYS, ids=[r[0] for r in NON_CONVEX_RAYS])
def test_non_convex_cells_are_left_through_the_triangle_crossed(name, view, size, pixels):
    """In a non-convex cell the nearest plane the ray leaves through can lie
    beyond its face; the walk must leave through the triangle it crosses.
    Each ray's reference integral (Gauss, 5 points, no early termination) is
    compared with point location at n and 2n samples: the midpoint rule's
    error, second order, is about |B(n) - B(2n)| / 3 at 2n, so the walk must be
    within |B(n) - B(2n)| (plus rounding) of B(2n). The GPU, at the same
    pixels, within m u (1 + N) of the reference."""
    grid = shared_data.load(name)
    volume = scenes.data_volume(grid)
    camera = scenes.make_camera(grid.GetBounds(), *view)
    reference = hexraycast.vtkHexahedralReferenceMapper()
    reference.SetInputData(grid)
    reference.SetEarlyTerminationOpacity(1.0)
    reference.SetNumberOfGaussPoints(5)
    mesh = reference.UpdateMesh()
    assert count_non_convex_cells(grid) > 1000
    gpu_image = None
    if os.environ.get("DISPLAY"):
        mapper = hexraycast.vtkHexahedralRayCastMapper()
        mapper.SetRequestedRenderModeToGPU()
        mapper.SetInputData(grid)
        mapper.SetEarlyTerminationOpacity(1.0)
        mapper.SetNumberOfGaussPoints(5)
        mapper.CaptureFloatImageOn()
        volume.SetMapper(mapper)
        shared_data.render_volume(volume, camera, *size)
        gpu_image = image_to_rgba(mapper.GetFloatImage())
    volume.SetMapper(reference)
    for (x, y), origin, direction, length in pixel_rays(camera, size[0], size[1], pixels):
        rgba = [0.0] * 4
        reference.IntegrateRay(volume, origin, direction, 0.0, length, rgba)
        cells = reference.GetLastRayNumberOfCells()
        coarse = point_location_integral(grid, mesh, volume, origin, direction, length, 20000)
        fine = point_location_integral(grid, mesh, volume, origin, direction, length, 40000)
        tolerance = np.abs(coarse - fine).max() + 1e-6
        error = np.abs(np.array(rgba) - fine).max()
        print(f"{name} pixel {x},{y}: walk {np.round(rgba, 4)}, point location {np.round(fine, 4)}, "
              f"difference {error:.1e} (midpoint rule's {tolerance:.1e})")
        assert rgba[3] > 0.05, "the ray crosses the mesh"
        assert error <= tolerance, f"{name} pixel {x},{y}: the walk is off the ray"
        if gpu_image is not None:
            gpu_error = np.abs(gpu_image[y, x] - np.array(rgba)).max()
            assert gpu_error <= 64 * 2.0 ** -24 * (1 + cells), f"{name} pixel {x},{y}: GPU {gpu_error:.2e}"



def single_and_double_ray(grid, volume, origin, direction, length):
    """The reference's 2-point integral of one ray with the mesh in single and
    in double precision: {double: (rgba, cells, entries)}."""
    results = {}
    for double in (False, True):
        reference = hexraycast.vtkHexahedralReferenceMapper()
        reference.SetInputData(grid)
        reference.SetUseDoublePrecision(double)
        reference.SetNumberOfGaussPoints(2)
        volume.SetMapper(reference)
        rgba = [0.0] * 4
        reference.IntegrateRay(volume, list(origin), list(direction), 0.0, length, rgba)
        results[double] = (np.array(rgba), reference.GetLastRayNumberOfCells(),
                           reference.GetLastRayNumberOfEntries())
    return results


def test_nearly_flat_faces_in_single_precision():
    """A non-convex cell's face is flat when its off-diagonal corners lie on
    each other's triangle plane within 1e-6 of its size; stored in float, a
    face far from the mesh's centre is flat to rounding only, and the test
    must allow that rounding (8 units of the stored precision of the plane's
    offset and the corners) or it picks one triangle by noise and the ray
    leaves by a plane beyond the face. This combustor ray (the benchmark's
    view at 1024 x 1024) lost 3 of its 43 cells that way in single precision:
    it must cross the cells the double-precision walk crosses, to the float32
    bound m u (1 + N) of test_gpu_mapper."""
    grid = shared_data.load("comb")
    volume = scenes.data_volume(grid)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    [(_, origin, direction, length)] = pixel_rays(camera, 1024, 1024, [(715, 712)])
    results = single_and_double_ray(grid, volume, origin, direction, length)
    (single, cells_single, _), (exact, cells, _) = results[False], results[True]
    assert cells_single == cells == 43, f"{cells_single} cells in single precision, {cells} in double"
    assert np.abs(single - exact).max() <= 64 * 2.0 ** -24 * (1 + cells)


def test_boundary_hierarchy_boxes_hold_the_line_of_the_triangle_test():
    """The boundary triangles are tested against the ray's line in the stored
    precision (vtkHexahedralWalk's watertight test); in single precision that
    line is the ray rounded to float, off the ray by more than the boxes'
    padding. The boxes must be tested against the same line, or a box the ray
    misses can hold the triangle the line enters through, and the ray misses
    the mesh. These two blunt-fin rays (the benchmark's view at 1024 x 1024,
    as a window grab re-rendered them) missed it in single precision that
    way: they must enter once and give the double-precision integral, to the
    float32 bound m u (1 + N) of test_gpu_mapper."""
    grid = shared_data.load("bluntfin")
    volume = scenes.data_volume(grid)
    rays = [  # origin, direction, length (world)
        ((16.253323797435904, -2.5029392680894005, 3.1399947170088143),
         (-9.0288287146018114, 18.806632607216638, -14.903688279936183), 25.63843018450914),
        ((13.7988007510238, -3.9405647069777432, 4.1617493780023835),
         (-11.272580439364368, 17.492456900949239, -13.969672285977746), 25.064095075847472),
    ]
    for origin, direction, length in rays:
        results = single_and_double_ray(grid, volume, origin, direction, length)
        (single, cells_single, entries_single), (exact, cells, entries) = results[False], results[True]
        print(f"single: {cells_single} cells, {entries_single} entries; double: {cells}, {entries}")
        assert entries_single == entries == 1, "the ray enters the mesh once"
        assert exact[3] > 1e-3
        assert np.abs(single - exact).max() <= 64 * 2.0 ** -24 * (1 + cells)



def test_boundary_boxes_hold_the_rounding_of_the_triangle_test():
    """The triangle test places the points across the line in the stored
    precision, so in single precision its line is off the exact one by a few
    float roundings of the offsets, far more than the boxes' padding of 1e-9
    of their extent. Where the ray passes within that rounding of an edge of
    an axis-aligned boundary face, whose box is flat, the test can claim the
    triangle on one side while the exact line misses its box and the
    triangle on the other side is not claimed: the ray missed the mesh. This
    ray of the 22^3 lattice (the speed-against-error report's view, pixel
    (42, 96) at 256 x 256) entered it in double precision and missed it in
    single until the boxes were padded by that rounding too."""
    grid = shared_data.load("lattice22")
    volume = scenes.data_volume(grid)
    origin = (0.7814563292220105, -0.36828940852438097, 0.755290517497332)
    direction = (-0.6893305307747295, 0.5479972035914645, -0.4738380358284514)
    results = single_and_double_ray(grid, volume, origin, direction, 1.780910357396939)
    (single, cells_single, entries_single), (exact, cells, entries) = results[False], results[True]
    print(f"single: {cells_single} cells, {entries_single} entries; double: {cells}, {entries}")
    assert entries_single == entries == 1, "the ray enters the mesh once"
    assert exact[3] > 0.5
    assert np.abs(single - exact).max() <= 64 * 2.0 ** -24 * (1 + cells)


if __name__ == "__main__":
    sys.exit(main())
