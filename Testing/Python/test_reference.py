"""The Python face of the module: wrapped classes, single rays against closed
forms, whole images from a vtkCamera, and packing done once per data change."""

import math

import numpy as np
import pytest

import hexraycast
from hexraycast import scenes
import shared_data
from hexraycast.numpy_support import image_to_rgba
from vtkmodules.vtkCommonCore import vtkCommand, vtkIdList
from vtkmodules.vtkCommonDataModel import vtkImageData


def constant_box():
    source = hexraycast.vtkHexahedralLatticeSource()
    source.SetDimensions(4, 3, 3)
    source.SetLength(2.0, 1.0, 1.0)
    source.SetField(hexraycast.vtkHexahedralLatticeSource.CONSTANT)
    source.Update()
    return source.GetOutput()


def flat_volume(rgb, opacity, unit_distance):
    return scenes.volume_from_nodes([(0.0, rgb), (2.0, rgb)], [(0.0, opacity), (2.0, opacity)],
                                    unit_distance)


def test_classes_are_wrapped():
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    assert mapper.IsA("vtkUnstructuredGridVolumeMapper")
    assert isinstance(mapper.GetMesh(), hexraycast.vtkHexahedralMesh)
    assert "IntegrationMode" in str(mapper)


@pytest.mark.parametrize("mode", ["Gauss", "Adaptive"])
def test_single_ray_constant_field(mode):
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(constant_box())
    getattr(mapper, "SetIntegrationModeTo" + mode)()
    mapper.SetEarlyTerminationOpacity(1.0)
    rgba = [0.0] * 4
    volume = flat_volume((0.2, 0.5, 0.8), 0.3, 0.5)
    mapper.IntegrateRay(volume, (-1.0, 0.37, 0.61), (1.0, 0.0, 0.0), 0.0, 100.0, rgba)
    alpha = 1.0 - math.exp(-0.6 * 2.0)
    assert rgba == pytest.approx([0.2 * alpha, 0.5 * alpha, 0.8 * alpha, alpha], abs=1e-12)
    assert mapper.GetLastRayNumberOfEntries() == 1
    assert mapper.GetLastRayNumberOfCells() == 4


@pytest.mark.parametrize("double", [False, True], ids=["fp32", "fp64"])
def test_last_ray_cells_are_the_cells_crossed_in_order(double):
    """A ray along x through a 4 x 3 x 3 box crosses the 4 cells of its row,
    in order; each cell reported holds the ray's point at its middle."""
    grid = constant_box()
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    mapper.SetUseDoublePrecision(double)
    mapper.SetEarlyTerminationOpacity(1.0)
    rgba = [0.0] * 4
    mapper.IntegrateRay(flat_volume((0.2, 0.5, 0.8), 0.3, 0.5), (-1.0, 0.37, 0.61), (1.0, 0.0, 0.0),
                        0.0, 100.0, rgba)
    cells = vtkIdList()
    mapper.GetLastRayCells(cells)
    mesh = mapper.GetMesh()
    visited = [mesh.GetInputCellId(cells.GetId(i)) for i in range(cells.GetNumberOfIds())]
    assert len(visited) == mapper.GetLastRayNumberOfCells() == 4
    x0, x1 = grid.GetBounds()[0:2]
    for k, cell in enumerate(visited):
        lo, hi, ylo, yhi, zlo, zhi = grid.GetCell(cell).GetBounds()
        x = x0 + (k + 0.5) * (x1 - x0) / 4
        assert lo < x < hi and ylo < 0.37 < yhi and zlo < 0.61 < zhi, (k, cell)
    mapper.IntegrateRay(flat_volume((0.2, 0.5, 0.8), 0.3, 0.5), (-1.0, 0.37, 0.61), (-1.0, 0.0, 0.0),
                        0.0, 100.0, rgba)
    mapper.GetLastRayCells(cells)
    assert cells.GetNumberOfIds() == 0, "a ray that misses the mesh visits no cell"


def test_image_of_default_scene():
    grid, volume, camera = scenes.default_scene()
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    image = vtkImageData()
    mapper.RenderImage(volume, camera, 64, 48, image)
    rgba = image_to_rgba(image)
    assert rgba.shape == (48, 64, 4)
    assert np.isfinite(rgba).all()
    assert rgba[..., 3].max() > 0.5, "the scene should be visible"
    assert rgba[0, 0, 3] == 0.0, "the corner sees background"
    # Premultiplied colour never exceeds alpha (colours are in [0, 1]).
    assert (rgba[..., :3] <= rgba[..., 3:4] + 1e-6).all()
    assert mapper.GetNumberOfTruncatedRays() == 0


@pytest.mark.parametrize("double", [False, True])
def test_image_rays_are_the_single_rays(double):
    """RenderImage casts only the rays that can meet the mesh's box on the
    screen; each pixel must still be what IntegrateRay gives for its ray
    (the same walk and integral, from the pixel's centre on the near plane
    to the far plane), bit for bit, those it does not cast included: a
    moved, turned volume seen at an angle, the mesh in part of the image."""
    from vtkmodules.vtkCommonMath import vtkMatrix4x4

    grid = shared_data.load("notch")
    volume = scenes.data_volume(grid)
    volume.SetOrientation(10.0, 35.0, -20.0)
    volume.SetPosition(0.3 * grid.GetLength(), 0.0, 0.0)
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    mapper.SetUseDoublePrecision(double)
    volume.SetMapper(mapper)
    camera = scenes.make_camera(volume.GetBounds(), 40.0, 25.0, 1.2)
    width, height = 40, 32
    image = vtkImageData()
    mapper.RenderImage(volume, camera, width, height, image)
    rgba = image_to_rgba(image)
    covered = rgba[..., 3] > 0.0
    assert 0.05 < covered.mean() < 0.7, covered.mean()
    ndc_to_world = vtkMatrix4x4()
    vtkMatrix4x4.Invert(camera.GetCompositeProjectionTransformMatrix(width / height, -1.0, 1.0),
                        ndc_to_world)
    ray = [0.0] * 4
    for y in range(height):
        for x in range(width):
            ndc = (2.0 * (x + 0.5) / width - 1.0, 2.0 * (y + 0.5) / height - 1.0)
            near = ndc_to_world.MultiplyPoint((ndc[0], ndc[1], -1.0, 1.0))
            far = ndc_to_world.MultiplyPoint((ndc[0], ndc[1], 1.0, 1.0))
            origin = [near[i] / near[3] for i in range(3)]
            direction = [far[i] / far[3] - origin[i] for i in range(3)]
            length = math.sqrt(direction[0] * direction[0] + direction[1] * direction[1] +
                               direction[2] * direction[2])
            mapper.IntegrateRay(volume, origin, direction, 0.0, length, ray)
            assert list(rgba[y, x]) == ray, (x, y, list(rgba[y, x]), ray)


def test_pack_once_per_data_change():
    grid, volume, camera = scenes.default_scene()
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    progress = []
    mapper.GetMesh().AddObserver(
        vtkCommand.ProgressEvent, lambda obj, event: progress.append(event))
    image = vtkImageData()
    mapper.RenderImage(volume, camera, 8, 8, image)
    camera.Azimuth(40.0)
    mapper.RenderImage(volume, camera, 8, 8, image)
    volume.GetProperty().GetScalarOpacity().AddPoint(0.5, 0.7)
    mapper.RenderImage(volume, camera, 8, 8, image)
    assert mapper.GetMesh().GetPackCount() == 1, "camera and transfer function do not repack"
    assert len(progress) >= 3
    grid.GetPointData().GetScalars().Modified()
    mapper.RenderImage(volume, camera, 8, 8, image)
    assert mapper.GetMesh().GetPackCount() == 2, "a data change repacks"


def test_selects_array_like_vtk_mappers():
    grid = shared_data.load_hexa()
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectScalarArray("scalars")
    mesh = mapper.UpdateMesh()
    assert mesh.GetNumberOfCells() == 10648
    low, high = grid.GetPointData().GetArray("scalars").GetRange()
    assert mesh.GetScalarRange() == pytest.approx((low, high))


def test_early_termination_stops_the_ray():
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(constant_box())
    volume = flat_volume((1.0, 1.0, 1.0), 1.0, 0.1)  # sigma = 10: each 0.5-long cell is thick
    rgba = [0.0] * 4
    mapper.SetEarlyTerminationOpacity(0.5)
    mapper.IntegrateRay(volume, (-1.0, 0.37, 0.61), (1.0, 0.0, 0.0), 0.0, 100.0, rgba)
    assert mapper.GetLastRayNumberOfCells() == 1
    assert rgba[3] == pytest.approx(1.0 - math.exp(-5.0), abs=1e-12)
    mapper.SetEarlyTerminationOpacity(1.0)
    mapper.IntegrateRay(volume, (-1.0, 0.37, 0.61), (1.0, 0.0, 0.0), 0.0, 100.0, rgba)
    assert mapper.GetLastRayNumberOfCells() == 4
    assert rgba[3] == pytest.approx(1.0 - math.exp(-20.0), abs=1e-12)


# Renders the shared meshes with the reference mapper (both precisions, both
# field models) and saves the images and how many segments took the
# within-piece integration: run in a process of its own, since the switch
# HEXRAYCAST_NO_PIECE_SHORTCUT is read once a process.
PIECE_SHORTCUT_SCRIPT = """
import sys
import numpy as np
import hexraycast
import shared_data
from hexraycast import scenes
from hexraycast.numpy_support import image_to_rgba
from vtkmodules.vtkCommonDataModel import vtkImageData
images, counts = {}, {}
for name in ("bluntfin", "comb", "structgrid", "can"):
    grid = shared_data.load(name)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    volume = scenes.data_volume(grid)
    for double in (False, True):
        for isoparametric in (False, True):
            mapper = hexraycast.vtkHexahedralReferenceMapper()
            mapper.SetInputData(grid)
            mapper.SetNumberOfGaussPoints(2)
            mapper.SetUseDoublePrecision(double)
            mapper.SetFieldModel(mapper.ISOPARAMETRIC_FIELD if isoparametric else mapper.FITTED_FIELD)
            image = vtkImageData()
            mapper.RenderImage(volume, camera, 48, 48, image)
            key = f"{name}-{int(double)}-{int(isoparametric)}"
            images[key] = image_to_rgba(image)
            counts[key] = mapper.GetNumberOfSegmentsWithinPiece()
np.savez(sys.argv[1], counts=np.array([counts[k] for k in sorted(counts)]),
         **{k: images[k] for k in sorted(images)})
"""


def test_segments_within_one_piece_integrate_as_the_node_search_does(tmp_path):
    """IntegrateWithinPiece, taken where a segment's field stays strictly
    inside one piece of the transfer function, gives the spans and optics
    that SplitSegment's node search and PieceIndex would: the same images,
    bit for bit, as with HEXRAYCAST_NO_PIECE_SHORTCUT, which sends every
    segment through the search."""
    import os
    import subprocess
    import sys

    here = os.path.dirname(os.path.abspath(__file__))
    script = tmp_path / "render.py"
    script.write_text(PIECE_SHORTCUT_SCRIPT)
    results = {}
    for shortcut in (True, False):
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([here, env.get("PYTHONPATH", "")])
        env.pop("HEXRAYCAST_NO_PIECE_SHORTCUT", None)
        if not shortcut:
            env["HEXRAYCAST_NO_PIECE_SHORTCUT"] = "1"
        out = tmp_path / f"images-{int(shortcut)}.npz"
        subprocess.run([sys.executable, str(script), str(out)], env=env, check=True)
        results[shortcut] = np.load(out)
    with_shortcut, without = results[True], results[False]
    # Most segments of these scenes stay inside one piece: the comparison
    # covers the shortcut, and the switch turns it off.
    assert (with_shortcut["counts"] > 100).all(), with_shortcut["counts"]
    assert (without["counts"] == 0).all(), without["counts"]
    for key in with_shortcut.files:
        if key != "counts":
            assert np.array_equal(with_shortcut[key], without[key]), key


def test_default_early_termination_misses_at_most_1e_5():
    """A ray stopped at opacity a has at most 1 - a of its colour left to
    miss (the rest is behind a transmittance of 1 - a, and each channel of
    what it would add is at most 1). The default stop, 0.99999, keeps that
    within the 1e-5 the project aims at; on the opaque 22^3 lattice it stops
    rays, so the bound is what the comparison tests."""
    grid = shared_data.load("lattice22")
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    volume = scenes.data_volume(grid)
    images, steps = {}, {}
    for stop in (None, 1.0):
        mapper = hexraycast.vtkHexahedralReferenceMapper()
        mapper.SetInputData(grid)
        mapper.SetNumberOfGaussPoints(2)
        if stop is not None:
            mapper.SetEarlyTerminationOpacity(stop)
        default = hexraycast.vtkHexahedralReferenceMapper().GetEarlyTerminationOpacity()
        image = vtkImageData()
        mapper.RenderImage(volume, camera, 64, 64, image)
        images[stop], steps[stop] = image_to_rgba(image), mapper.GetNumberOfCellSteps()
    assert 1.0 - default <= 1e-5
    assert steps[None] < steps[1.0], "the default stop ends some rays early here"
    # The bound, and the double-precision rounding of the two compositions.
    assert np.abs(images[None][..., :3] - images[1.0][..., :3]).max() <= (1.0 - default) + 1e-12
