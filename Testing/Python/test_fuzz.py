"""Random valid and invalid meshes through both mappers: no crash, no hang,
no NaN pixel, and an error or warning wherever the input is bad.

CI runs a sample (HEXRAYCAST_FUZZ_COUNT, default 40 meshes); the long run is

    HEXRAYCAST_FUZZ_COUNT=1000 DISPLAY=... /usr/bin/python3 -m pytest -q Testing/Python/test_fuzz.py

Hangs are ruled out by construction (every loop is bounded); the test's
wall time shows it.
"""

import os

import numpy as np
import pytest

import hexraycast
from hexraycast import scenes
import shared_data
from hexraycast.numpy_support import image_to_rgba
from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray
from vtkmodules.vtkCommonCore import vtkCommand, vtkPoints
from vtkmodules.vtkCommonDataModel import (VTK_HEXAHEDRON, VTK_TRIANGLE, vtkCellArray, vtkImageData,
                                           vtkUnstructuredGrid)

COUNT = int(os.environ.get("HEXRAYCAST_FUZZ_COUNT", "40"))
KINDS = ["lattice", "twisted", "single", "pieces", "offset", "random", "empty", "bad ids",
         "nan points", "nan scalars", "triangles", "repeated", "flat", "mixed", "mixed twisted"]
BAD = {"empty", "bad ids", "nan points", "nan scalars", "triangles", "repeated", "flat"}


def lattice_arrays(rng, n, offset=0.0, jitter=0.0):
    ijk = np.stack(np.meshgrid(*[np.arange(k + 1) for k in n], indexing="ij"), -1).reshape(-1, 3)
    points = ijk / np.array(n, dtype=float) + offset
    interior = np.all((ijk > 0) & (ijk < np.array(n)), axis=1)
    points[interior] += jitter * (rng.random((interior.sum(), 3)) - 0.5) / max(n)
    index = lambda i, j, k: (i * (n[1] + 1) + j) * (n[2] + 1) + k  # noqa: E731
    cells = []
    for i in range(n[0]):
        for j in range(n[1]):
            for k in range(n[2]):
                cells.append([index(i, j, k), index(i + 1, j, k), index(i + 1, j + 1, k),
                              index(i, j + 1, k), index(i, j, k + 1), index(i + 1, j, k + 1),
                              index(i + 1, j + 1, k + 1), index(i, j + 1, k + 1)])
    return points, np.array(cells, dtype=np.int64)


def make_grid(points, cells, scalars, cell_type=VTK_HEXAHEDRON):
    grid = vtkUnstructuredGrid()
    vtk_points = vtkPoints()
    vtk_points.SetDataTypeToDouble()
    vtk_points.SetData(numpy_to_vtk(np.ascontiguousarray(points, dtype=np.float64), deep=True))
    grid.SetPoints(vtk_points)
    if len(cells):
        size = cells.shape[1]
        offsets = numpy_to_vtkIdTypeArray(np.arange(0, size * (len(cells) + 1), size), deep=True)
        connectivity = numpy_to_vtkIdTypeArray(cells.reshape(-1).copy(), deep=True)
        array = vtkCellArray()
        array.SetData(offsets, connectivity)
        grid.SetCells(cell_type, array)
    values = numpy_to_vtk(np.ascontiguousarray(scalars, dtype=np.float64), deep=True)
    values.SetName("scalars")
    grid.GetPointData().SetScalars(values)
    return grid


def random_mesh(rng, kind):
    n = tuple(rng.integers(1, 5, size=3))
    if kind == "empty":
        return vtkUnstructuredGrid()
    if kind == "single":
        n = (1, 1, 1)
    if kind.startswith("mixed"):
        # Hexahedra, wedges, pyramids and tetrahedra (valid input).
        source = hexraycast.vtkHexahedralLatticeSource()
        source.SetDimensions(*(int(k) for k in n))
        source.SetMixedCells(True)
        source.SetJitter(0.45 if kind == "mixed twisted" else 0.0)
        source.SetSeed(int(rng.integers(1, 10000)))
        source.SetRotationZ(float(rng.uniform(0.0, 90.0)))
        source.Update()
        return source.GetOutput()
    points, cells = lattice_arrays(rng, n, jitter=0.6 if kind == "twisted" else 0.0,
                                   offset=1e6 if kind == "offset" else 0.0)
    if kind == "pieces":
        more, more_cells = lattice_arrays(rng, n, offset=2.0)
        cells = np.concatenate([cells, more_cells + len(points)])
        points = np.concatenate([points, more])
    if kind == "random":
        points = rng.random((len(points), 3))  # arbitrary, tangled hexahedra
    scalars = rng.random(len(points))
    cell_type = VTK_HEXAHEDRON
    if kind == "bad ids":
        cells[rng.integers(len(cells)), rng.integers(8)] = len(points) + 7
    elif kind == "nan points":
        points[rng.integers(len(points))] = np.nan
    elif kind == "nan scalars":
        scalars[rng.integers(len(points))] = np.nan
    elif kind == "triangles":
        cells, cell_type = cells[:, :3], VTK_TRIANGLE  # not 3D cells: skipped
    elif kind == "repeated":
        cells[0, 7] = cells[0, 6]
    elif kind == "flat":
        cells[0, 4:] = cells[0, :4]
    return make_grid(points, cells, scalars, cell_type)


class Messages:
    def __init__(self, *objects):
        self.count = 0
        for obj in objects:
            obj.AddObserver(vtkCommand.ErrorEvent, self.seen)
            obj.AddObserver(vtkCommand.WarningEvent, self.seen)

    def seen(self, obj, event):
        self.count += 1


def property_for(grid):
    return scenes.data_volume(grid) if grid.GetNumberOfPoints() else scenes.default_scene()[1]


def camera_for(grid):
    bounds = grid.GetBounds() if grid.GetNumberOfPoints() else (0, 1, 0, 1, 0, 1)
    if not np.all(np.isfinite(bounds)):
        bounds = (0, 1, 0, 1, 0, 1)
    return scenes.make_camera(bounds, 30.0, 20.0, 1.0)


@pytest.mark.parametrize("index", range(COUNT))
def test_random_mesh(index):
    rng = np.random.default_rng(1000 + index)
    kind = KINDS[index % len(KINDS)]
    grid = random_mesh(rng, kind)
    volume = property_for(grid)
    camera = camera_for(grid)

    reference = hexraycast.vtkHexahedralReferenceMapper()
    reference.SetInputData(grid)
    reference_messages = Messages(reference, reference.GetMesh())
    image = vtkImageData()
    reference.RenderImage(volume, camera, 12, 12, image)
    cpu = image_to_rgba(image)
    assert np.isfinite(cpu).all(), kind

    if os.environ.get("DISPLAY"):
        mapper = hexraycast.vtkHexahedralRayCastMapper()
        mapper.SetRequestedRenderModeToGPU()
        mapper.SetInputData(grid)
        mapper.CaptureFloatImageOn()
        gpu_messages = Messages(mapper, mapper.GetMesh())
        volume.SetMapper(mapper)
        shared_data.render_volume(volume, camera, 16, 16)
        captured = mapper.GetFloatImage()
        if captured.GetNumberOfPoints():
            gpu = image_to_rgba(captured)
            assert np.isfinite(gpu).all(), kind
            assert (gpu[..., 3] <= 1.0 + 1e-6).all() and (gpu >= -1e-6).all(), kind
        if kind in BAD:
            assert gpu_messages.count > 0, f"{kind}: the GPU mapper said nothing"
    if kind in BAD:
        assert reference_messages.count > 0, f"{kind}: the reference said nothing"
