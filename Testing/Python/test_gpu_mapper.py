"""vtkHexahedralRayCastMapper (the GPU mapper) against the CPU reference, pixel
by pixel on its float capture, on the shared meshes and on hard scenes.

Error bound (single precision). Both sides run the same method (Gauss rule,
same spans, no early termination); they differ by rounding only. The GPU
stores positions and coefficients in float32, computes each cell's frame
from its points as the single precision packing does, and computes in
float32: each cell's contribution comes out of a chain of at most m = 64
dependent roundings (cubic from 8 coefficients, extrema, crossings, the
quadrature, the exponential), each of relative size u = 2^-24, so by the
usual forward analysis it carries a relative error of at most m u; the
compositing of the N cells on a ray adds one chain per cell. With colours and
opacities at most 1, a pixel's error is at most m u (1 + N), N from the
reference. Rays that graze a silhouette can see a sliver more or less of a
boundary cell in float32 than in double; the test allows that on at most
0.5 % of the covered pixels. The crushed can's cells are far from convex
(condition numbers near 3000); both walks leave a non-convex cell through
the triangle they cross, so that float32 and double take the same path there
too.

In double precision (UseDoublePrecision) the arithmetic bound uses u = 2^-53,
but the result is still stored in a float32 render target and blended there
once per peeling pass, which adds 2^-24 per pass; that term dominates.
"""

import math
import os

import numpy as np
import pytest

import hexraycast
from regression import regression_test
from hexraycast import scenes
import shared_data
from hexraycast.numpy_support import image_to_rgba
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkCommand, vtkFloatArray, vtkIdList, vtkPoints
from vtkmodules.vtkCommonDataModel import VTK_HEXAHEDRON, vtkImageData, vtkUnstructuredGrid
from vtkmodules.vtkFiltersSources import vtkSphereSource
from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper, vtkWindowToImageFilter
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401

pytestmark = pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs an X server (Xvfb)")

WIDTH, HEIGHT = 96, 72
UNIT_ROUNDOFF = 2.0 ** -24
CHAIN = 64


class Scene:
    def __init__(self, grid, volume, camera, double=False):
        self.grid, self.volume, self.camera = grid, volume, camera
        self.mapper = hexraycast.vtkHexahedralRayCastMapper()
        self.mapper.SetRequestedRenderModeToGPU()
        self.mapper.SetInputData(grid)
        self.mapper.SetEarlyTerminationOpacity(1.0)
        self.mapper.CaptureFloatImageOn()
        self.mapper.SetUseDoublePrecision(double)
        self.volume.SetMapper(self.mapper)
        self.window, self.renderer = shared_data.shared_offscreen_window(WIDTH, HEIGHT)
        self.renderer.RemoveAllViewProps()
        self.renderer.AddVolume(self.volume)
        self.renderer.SetActiveCamera(camera)

    def render(self):
        self.window.Render()
        return image_to_rgba(self.mapper.GetFloatImage()).astype(np.float64)

    def reference(self):
        mapper = hexraycast.vtkHexahedralReferenceMapper()
        mapper.SetInputData(self.grid)
        mapper.SetEarlyTerminationOpacity(1.0)
        mapper.SetNumberOfGaussPoints(self.mapper.GetNumberOfGaussPoints())
        image = vtkImageData()
        mapper.RenderImage(self.volume, self.camera, WIDTH, HEIGHT, image)
        cells = vtk_to_numpy(image.GetPointData().GetArray("Cells")).reshape(HEIGHT, WIDTH)
        return image_to_rgba(image), cells


def mesh_scene(name, azimuth=40.0, elevation=25.0, zoom=1.2, double=False):
    grid = shared_data.load(name)
    camera = scenes.make_camera(grid.GetBounds(), azimuth, elevation, zoom)
    return Scene(grid, scenes.data_volume(grid), camera, double)


def check_within_bound(error, bound, covered, allowed, what, name):
    """At most `allowed` of the covered pixels with `error` over `bound`
    (`name` says which bound, for the message); the mesh in view."""
    over = error > bound
    assert covered.sum() > 0.03 * covered.size, f"{what}: the mesh should be in view"
    assert over.sum() <= allowed, (
        f"{what}: {over.sum()} of {covered.sum()} pixels over the {name} (at most {allowed:.0f}); "
        f"worst error {error.max():.3g}, bound there {bound.flat[error.argmax()]:.3g}")
    print(f"{what}: max error {error.max():.2e}, median bound {np.median(bound[covered]):.2e}, "
          f"{over.sum()} pixels over")
    return error


def check_against_reference(scene, gpu, what, other_paths=0.005):
    cpu, cells = scene.reference()
    error = np.abs(gpu - cpu).max(axis=2)
    if scene.mapper.GetUseDoublePrecision():
        passes = scene.mapper.GetLastNumberOfPasses()
        bound = CHAIN * 2.0 ** -53 * (1.0 + cells) + 2.0 ** -24 * (1 + passes)
    else:
        bound = CHAIN * UNIT_ROUNDOFF * (1.0 + cells)
    covered = (cpu[..., 3] > 0) | (gpu[..., 3] > 0)
    return check_within_bound(error, bound, covered, other_paths * covered.sum(), what, "float32 bound")


@pytest.mark.parametrize("name", ["hexa", "bluntfin", "comb", "disk", "can"])
def test_shared_meshes_match_reference(name):
    scene = mesh_scene(name)
    gpu = scene.render()
    check_against_reference(scene, gpu, name)
    if name == "can":
        assert scene.mapper.GetLastNumberOfPasses() >= 2, "the crushed can is not convex"
    assert scene.mapper.GetLastNumberOfTruncatedRays() == 0


@pytest.mark.parametrize("name", ["hexa", "bluntfin", "disk"])
def test_double_precision_matches_reference(name):
    scene = mesh_scene(name, double=True)
    check_against_reference(scene, scene.render(), name + " (fp64)")


def test_rays_enter_again_through_folded_boundary_faces():
    """A ray that leaves the mesh through one triangle of a boundary quad
    folded along its diagonal can enter again at once through the other.
    Rasterisation misses that entry where the fold's sliver is thinner than
    its sub-pixel grid (one ray of SampleStructGrid at 256^2 under the
    report's camera, on llvmpipe), so the walk looks for it itself; a ray
    that missed it lost everything behind, an error of the order of its
    alpha (0.92 there). Roundings and silhouette slivers stay far below 1e-2
    (3.6e-4 measured); pixels on the silhouette are left out."""
    grid = shared_data.load("structgrid")
    volume = scenes.data_volume(grid)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    images = {}
    for mode in ("GPU", "CPU"):
        mapper = hexraycast.vtkHexahedralRayCastMapper()
        getattr(mapper, "SetRequestedRenderModeTo" + mode)()
        mapper.SetInputData(grid)
        mapper.CaptureFloatImageOn()
        volume.SetMapper(mapper)
        shared_data.render_volume(volume, camera, 256, 256)
        assert mapper.GetLastUsedRenderMode() == getattr(mapper, mode + "RenderMode")
        images[mode] = image_to_rgba(mapper.GetFloatImage()).astype(np.float64)
    covered = images["CPU"][..., 3] > 0
    interior = covered.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            interior &= np.roll(np.roll(covered, dy, axis=0), dx, axis=1)
    error = np.abs(images["GPU"] - images["CPU"]).max(axis=2)[interior]
    assert interior.sum() > 1000, "the mesh should be in view"
    assert error.max() < 1e-2, f"{(error >= 1e-2).sum()} rays lost behind an exit, worst {error.max():.3g}"
    volume.SetMapper(None)


def test_blocks_appended_without_merging_render_as_one():
    """Two lattice blocks side by side, appended without merging the points
    of the face between them (vtkAppendFilter's default): each ray crosses
    that face as any other. Both paths draw what they draw for the merged
    mesh: the CPU the same cells and spans, within rounding; without the
    match rays stopped there (about a tenth of the pixels off by up to 0.96)."""
    from vtkmodules.vtkFiltersCore import vtkAppendFilter
    from vtkmodules.vtkCommonTransforms import vtkTransform
    from vtkmodules.vtkFiltersGeneral import vtkTransformFilter
    from vtkmodules.util.numpy_support import numpy_to_vtk

    def block(x):
        source = hexraycast.vtkHexahedralLatticeSource()
        source.SetDimensions(8, 8, 8)
        transform = vtkTransform()
        transform.Translate(x, 0.0, 0.0)
        moved = vtkTransformFilter()
        moved.SetInputConnection(source.GetOutputPort())
        moved.SetTransform(transform)
        moved.Update()
        return moved.GetOutput()

    first = block(0.0)
    width = first.GetBounds()[1] - first.GetBounds()[0]
    grids = []
    for merge in (False, True):
        append = vtkAppendFilter()
        append.AddInputData(first)
        append.AddInputData(block(width))
        append.SetMergePoints(merge)
        append.Update()
        grid = append.GetOutput()
        p = vtk_to_numpy(grid.GetPoints().GetData())
        field = numpy_to_vtk(np.sin(0.7 * p[:, 0]) + 0.3 * np.cos(0.5 * p[:, 1]) * p[:, 2], deep=1)
        field.SetName("f")
        grid.GetPointData().SetScalars(field)
        grids.append(grid)
    assert grids[0].GetNumberOfPoints() > grids[1].GetNumberOfPoints()
    camera = scenes.make_camera(grids[1].GetBounds(), 40.0, 25.0, 1.2)
    volume = scenes.data_volume(grids[1])
    merged = Scene(grids[1], volume, camera).reference()[0]
    scene = Scene(grids[0], volume, camera)
    apart = scene.reference()[0]
    assert np.abs(apart - merged).max() < 1e-6
    check_against_reference(scene, scene.render(), "two blocks", other_paths=0.0)
    assert scene.mapper.GetMesh().GetNumberOfMergedPoints() == 9 * 9  # the face's points


def test_default_scene_needs_peeling():
    grid, volume, camera = scenes.default_scene()
    scene = Scene(grid, volume, camera)
    gpu = scene.render()
    check_against_reference(scene, gpu, "annulus")
    assert scene.mapper.GetLastNumberOfPasses() == 2


@pytest.mark.parametrize("elevation", [60.0, -60.0])
def test_entry_triangles_past_16_bits(elevation):
    """The entry pass keeps each pixel's boundary triangle for the
    integration pass as two 16-bit halves (hrcEntryTriangleRecord): a flat
    lattice with more than 2^16 boundary triangles, its top and its bottom
    face each in view, draws as the CPU path does. (With the upper half
    dropped, the triangles past 2^16 start their rays in the wrong cells.)"""
    source = hexraycast.vtkHexahedralLatticeSource()
    source.SetDimensions(130, 130, 2)
    source.Update()
    grid = source.GetOutput()
    camera = scenes.make_camera(grid.GetBounds(), 30.0, elevation, 1.0)
    scene = Scene(grid, scenes.data_volume(grid), camera)
    gpu = scene.render()
    assert scene.mapper.GetMesh().GetNumberOfBoundaryTriangles() > 2 ** 16
    check_against_reference(scene, gpu, f"flat lattice, elevation {elevation:g}")


def test_turned_scaled_and_moved_volume():
    scene = moved_volume_scene()
    check_against_reference(scene, scene.render(), "turned volume")


def sphere_actor(centre, radius):
    sphere = vtkSphereSource()
    sphere.SetCenter(centre)
    sphere.SetRadius(radius)
    sphere.SetThetaResolution(48)
    sphere.SetPhiResolution(48)
    mapper = vtkPolyDataMapper()
    mapper.SetInputConnection(sphere.GetOutputPort())
    actor = vtkActor()
    actor.SetMapper(mapper)
    return actor


def depth_to_t(camera, depth):
    """The world distance from each pixel's near-plane point to its depth."""
    matrix = camera.GetCompositeProjectionTransformMatrix(WIDTH / HEIGHT, -1.0, 1.0)
    inverse = np.linalg.inv(np.array([[matrix.GetElement(i, j) for j in range(4)] for i in range(4)]))
    y, x = np.mgrid[0:HEIGHT, 0:WIDTH]
    ndc = np.stack([2.0 * (x + 0.5) / WIDTH - 1.0, 2.0 * (y + 0.5) / HEIGHT - 1.0], axis=-1)

    def unproject(z):
        p = np.concatenate([ndc, np.full(ndc.shape[:2] + (1,), 0.0), np.ones(ndc.shape[:2] + (1,))], -1)
        p[..., 2] = z
        q = p @ inverse.T
        return q[..., :3] / q[..., 3:]

    near, far = unproject(-1.0), unproject(1.0)
    hit = unproject(2.0 * depth - 1.0)
    direction = far - near
    return near, direction, np.linalg.norm(hit - near, axis=-1), np.linalg.norm(direction, axis=-1)


def reference_to_depth(scene, depth, double=True):
    """(RGBA, cells per ray) of the reference (its mesh in double precision,
    or in single), each pixel's ray stopped at the scene's `depth` (window
    depth, 1: nothing there)."""
    near, direction, t_scene, t_far = depth_to_t(scene.camera, depth)
    reference = hexraycast.vtkHexahedralReferenceMapper()
    reference.SetInputData(scene.grid)
    reference.SetUseDoublePrecision(double)
    reference.SetEarlyTerminationOpacity(scene.mapper.GetEarlyTerminationOpacity())
    image = np.zeros((HEIGHT, WIDTH, 4))
    cells = np.zeros((HEIGHT, WIDTH))
    rgba = [0.0] * 4
    for y in range(HEIGHT):
        for x in range(WIDTH):
            t_max = t_far[y, x] if depth[y, x] >= 1.0 else t_scene[y, x]
            reference.IntegrateRay(scene.volume, near[y, x], direction[y, x], 0.0, t_max, rgba)
            image[y, x] = rgba
            cells[y, x] = reference.GetLastRayNumberOfCells()
    return image, cells


def sphere_in_hexa(mode=None):
    """hexa.vtk with an opaque sphere inside: (scene, the mapper's capture,
    the sphere's window depth). Checks that the volume writes no depth."""
    scene = mesh_scene("hexa")
    if mode is not None:
        scene.mapper.SetRequestedRenderMode(mode)
    bounds = scene.grid.GetBounds()
    scene.renderer.AddActor(sphere_actor(
        [0.5 * (bounds[2 * i] + bounds[2 * i + 1]) for i in range(3)], 0.3 * (bounds[1] - bounds[0])))
    image = scene.render()
    with_volume = vtkFloatArray()
    scene.window.GetZbufferData(0, 0, WIDTH - 1, HEIGHT - 1, with_volume)

    # The sphere's depth, from a window that draws it alone.
    scene.renderer.RemoveVolume(scene.volume)
    scene.window.Render()
    zbuffer = vtkFloatArray()
    scene.window.GetZbufferData(0, 0, WIDTH - 1, HEIGHT - 1, zbuffer)
    assert (vtk_to_numpy(with_volume) == vtk_to_numpy(zbuffer)).all(), "the volume writes no depth"
    return scene, image, vtk_to_numpy(zbuffer).astype(np.float64).reshape(HEIGHT, WIDTH)


def test_opaque_sphere_stops_rays():
    scene, gpu, depth = sphere_in_hexa()
    near, direction, t_scene, t_far = depth_to_t(scene.camera, depth)
    cpu, cells = reference_to_depth(scene, depth)
    stopped = depth < 1.0
    assert stopped.sum() > 0.05 * stopped.size, "the sphere should cover part of the view"
    error = np.abs(gpu - cpu).max(axis=2)
    # Depth is quantised (24 or 32 bits) and reconstructed in float: allow
    # the colour of that much path on top of the arithmetic bound.
    sigma = max(scene.volume.GetProperty().GetScalarOpacity().GetValue(v)
                for v in np.linspace(*scene.grid.GetPointData().GetScalars().GetRange(), 64))
    sigma /= scene.volume.GetProperty().GetScalarOpacityUnitDistance()
    depth_slack = sigma * 1e-5 * t_far
    bound = CHAIN * UNIT_ROUNDOFF * (1.0 + cells) + depth_slack
    over = error > bound
    assert over.sum() <= 0.005 * stopped.sum(), f"{over.sum()} pixels off, worst {error.max():.3g}"
    # And the sphere does stop them: without it the pixel would be brighter.
    full = scene.reference()[0]
    assert (full[..., 3][stopped] >= cpu[..., 3][stopped] - 1e-9).all()
    assert (full[..., 3][stopped] - cpu[..., 3][stopped]).max() > 0.05


def test_window_shows_the_capture_over_the_scene():
    scene = mesh_scene("bluntfin")
    gpu = scene.render()
    grab = vtkWindowToImageFilter()
    grab.SetInput(scene.window)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    grab.Update()
    shown = vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars()).reshape(HEIGHT, WIDTH, 3)
    expected = np.clip(gpu[..., :3], 0.0, 1.0) * 255.0  # black background
    assert np.abs(shown - expected).max() <= 1.0


def test_uploads_follow_changes_only():
    scene = mesh_scene("hexa")
    mapper = scene.mapper
    scene.render()
    builds = mapper.GetNumberOfShaderBuilds()
    assert (mapper.GetNumberOfCellUploads(), mapper.GetNumberOfTransferFunctionUploads()) == (1, 1)
    scene.camera.Azimuth(25.0)
    scene.render()
    assert (mapper.GetNumberOfCellUploads(), mapper.GetNumberOfTransferFunctionUploads()) == (1, 1)
    scene.volume.GetProperty().GetScalarOpacity().AddPoint(
        sum(scene.grid.GetPointData().GetScalars().GetRange()) / 2, 0.8)
    scene.render()
    assert (mapper.GetNumberOfCellUploads(), mapper.GetNumberOfTransferFunctionUploads()) == (1, 2)
    scene.grid.GetPointData().GetScalars().Modified()
    scene.render()
    assert mapper.GetNumberOfCellUploads() == 2
    assert mapper.GetNumberOfShaderBuilds() == builds, "no option changed"
    mapper.SetNumberOfGaussPoints(4)
    scene.render()
    assert mapper.GetNumberOfShaderBuilds() == builds + 1


def test_step_bound_stops_rays_and_warns():
    scene = mesh_scene("hexa")
    scene.mapper.SetMaximumStepsPerRay(3)
    warnings = []
    scene.mapper.AddObserver(vtkCommand.WarningEvent, lambda obj, event: warnings.append(event))
    gpu = scene.render()
    assert scene.mapper.GetLastNumberOfTruncatedRays() > 0
    assert len(warnings) == 1, "one warning per frame"
    assert np.isfinite(gpu).all()


def test_camera_inside_the_mesh():
    scene = camera_inside_scene()  # inside the fin's grid, looking along its length
    gpu = scene.render()
    error = check_against_reference(scene, gpu, "camera inside")
    assert gpu[..., 3].min() > 0.0, "every ray starts inside the mesh and sees some of it"


@pytest.mark.parametrize("double", [False, True], ids=["fp32", "fp64"])
@pytest.mark.parametrize("ratio", [1e-2, 1e-4, 1e-6, 1e-7])
def test_camera_inside_with_any_near_plane(ratio, double):
    """The camera inside the mesh with near / far down to 1e-7: the same
    float32 bound as any other view. (Rays from unprojecting the far plane in
    float, and entries ordered by window depth, drew wrong images below about
    1e-5: the rays' near points and spans now come from the CPU in double,
    and the entry pass orders crossings by their t along the ray.)"""
    scene = camera_inside_scene()
    scene.mapper.SetUseDoublePrecision(double)
    scene.camera.SetClippingRange(ratio * 100.0, 100.0)
    gpu = scene.render()
    check_against_reference(scene, gpu, f"camera inside, near / far {ratio:g}")
    assert gpu[..., 3].min() > 0.0


def test_regression_images(tmp_path):
    # The crushed can (peeling), and hexa.vtk cut by an opaque sphere.
    can = mesh_scene("can", zoom=1.5)
    can.mapper.SetEarlyTerminationOpacity(0.99)
    can.render()
    assert regression_test(can.window, "TestGPUMapper_can", tmp_path)
    hexa = mesh_scene("hexa", azimuth=-30.0)
    bounds = hexa.grid.GetBounds()
    hexa.renderer.AddActor(sphere_actor((bounds[1], bounds[3], bounds[5]), 0.5 * (bounds[1] - bounds[0])))
    hexa.render()
    assert regression_test(hexa.window, "TestGPUMapper_sphere", tmp_path)


@pytest.mark.skipif(not hasattr(hexraycast, "vtkHexahedralEXRWriter"), reason="built without OpenEXR")
def test_capture_writes_openexr(tmp_path):
    scene = mesh_scene("hexa")
    scene.render()
    writer = hexraycast.vtkHexahedralEXRWriter()
    path = tmp_path / "capture.exr"
    writer.SetFileName(str(path))
    writer.SetInputData(scene.mapper.GetFloatImage())
    writer.Write()
    assert writer.GetErrorCode() == 0
    # 4 float channels, uncompressed: at least the pixels' bytes.
    assert path.read_bytes()[:4] == b"\x76\x2f\x31\x01"
    assert path.stat().st_size >= WIDTH * HEIGHT * 16


def camera_inside_scene():
    scene = mesh_scene("bluntfin")
    bounds = scene.grid.GetBounds()
    centre = [0.5 * (bounds[2 * i] + bounds[2 * i + 1]) for i in range(3)]
    scene.camera.SetPosition(bounds[0] + 0.3 * (bounds[1] - bounds[0]), centre[1], centre[2])
    scene.camera.SetFocalPoint(bounds[1], centre[1], centre[2])
    scene.camera.SetViewUp(0.0, 0.0, 1.0)
    scene.camera.SetViewAngle(60.0)
    scene.camera.SetClippingRange(1e-3, 100.0)
    return scene


def moved_volume_scene():
    scene = mesh_scene("bluntfin")
    scene.volume.SetScale(1.5, 1.0, 0.7)
    scene.volume.RotateZ(30.0)
    scene.volume.SetPosition(0.3, -0.2, 0.1)
    scene.renderer.SetActiveCamera(scenes.make_camera(scene.volume.GetBounds(), 40.0, 25.0, 1.2))
    scene.camera = scene.renderer.GetActiveCamera()
    return scene


@pytest.mark.parametrize("name", ["hexa", "bluntfin", "comb", "disk", "inside", "moved"])
def test_regression_images_of_scenes(name, tmp_path):
    if name == "inside":
        scene = camera_inside_scene()
    elif name == "moved":
        scene = moved_volume_scene()
    else:
        scene = mesh_scene(name)
    scene.mapper.SetEarlyTerminationOpacity(0.99)
    scene.render()
    assert regression_test(scene.window, "TestGPUMapper_" + name, tmp_path)


def test_new_state_after_changes_between_frames():
    scene = mesh_scene("hexa")
    scene.render()
    # Another grid.
    fin = shared_data.load("bluntfin")
    scene.grid = fin
    scene.mapper.SetInputData(fin)
    scene.volume.SetProperty(scenes.data_volume(fin).GetProperty())
    scene.renderer.SetActiveCamera(scenes.make_camera(fin.GetBounds(), 40.0, 25.0, 1.2))
    scene.camera = scene.renderer.GetActiveCamera()
    check_against_reference(scene, scene.render(), "new grid")
    # Another array of the same grid, selected the VTK way.
    disk = shared_data.load("disk")
    scene.grid = disk
    scene.mapper.SetInputData(disk)
    scene.mapper.SetScalarModeToUsePointFieldData()
    scene.mapper.SelectScalarArray("Pres")
    disk.GetPointData().SetActiveScalars("Pres")
    scene.volume.SetProperty(scenes.data_volume(disk).GetProperty())
    scene.renderer.SetActiveCamera(scenes.make_camera(disk.GetBounds(), 40.0, 25.0, 1.2))
    scene.camera = scene.renderer.GetActiveCamera()
    before = scene.render()
    check_against_reference(scene, before, "new array")
    # Another transfer function.
    uploads = scene.mapper.GetNumberOfTransferFunctionUploads()
    scene.volume.GetProperty().GetRGBTransferFunction().AddRGBPoint(
        sum(disk.GetPointData().GetArray("Pres").GetRange()) / 2, 0.1, 0.9, 0.1)
    after = scene.render()
    assert scene.mapper.GetNumberOfTransferFunctionUploads() == uploads + 1
    assert np.abs(after - before).max() > 0.05, "the new colours show"
    check_against_reference(scene, after, "new colours")
    # The volume removed, its resources released, and added back.
    scene.renderer.RemoveVolume(scene.volume)
    scene.window.Render()
    scene.mapper.ReleaseGraphicsResources(scene.window)
    scene.renderer.AddVolume(scene.volume)
    check_against_reference(scene, scene.render(), "added back")


def separate_cubes(count):
    """`count` unit cubes that share no point: 8 points a cell."""
    points = vtkPoints()
    grid = vtkUnstructuredGrid()
    values = vtkFloatArray()
    values.SetName("f")
    for c in range(count):
        ids = vtkIdList()
        for i, (x, y, z) in enumerate([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0),
                                       (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]):
            ids.InsertNextId(points.InsertNextPoint(x + 2 * c, y, z))
            values.InsertNextValue(float(i))
        grid.InsertNextCell(VTK_HEXAHEDRON, ids)
    grid.SetPoints(points)
    grid.GetPointData().SetScalars(values)
    return grid


def test_texture_buffer_sizes_follow_the_layout():
    # The check Render() makes against GL_MAX_TEXTURE_BUFFER_SIZE
    # (vtkHexahedralMeshBuffers): at most 2 texels a cell (neighbours, point
    # indices, and the coefficients' halves in double precision), 1 a point
    # (2 in double precision), 1 a boundary triangle. On a lattice the cells
    # decide in single precision: GL_MAX_TEXTURE_BUFFER_SIZE / 2 cells, three
    # times as many as the layout that stored frames and face planes (6 texels
    # a cell); in double precision its points, about one a cell.
    source = hexraycast.vtkHexahedralLatticeSource()
    source.SetDimensions(20, 20, 20)
    source.Update()
    mesh = hexraycast.vtkHexahedralMesh()
    mesh.Update(source.GetOutput(), source.GetOutput().GetPointData().GetScalars(), 0)
    cells = mesh.GetNumberOfCells()
    assert cells == 20 * 20 * 20
    assert mesh.GetNumberOfPoints() == 21 * 21 * 21
    largest = hexraycast.vtkHexahedralRayCastMapper.GetLargestTextureBuffer
    assert largest(mesh, False) == 2 * cells
    assert largest(mesh, True) == 2 * mesh.GetNumberOfPoints()
    # Cells that share no point: the points decide.
    separate = hexraycast.vtkHexahedralMesh()
    grid = separate_cubes(10)
    separate.Update(grid, grid.GetPointData().GetScalars(), 0)
    assert separate.GetNumberOfPoints() == 80 and separate.GetNumberOfBoundaryTriangles() == 120
    assert largest(separate, False) == 120 and largest(separate, True) == 160


@pytest.mark.parametrize("double", [False, True], ids=["single", "double"])
def test_the_bytes_counted_are_the_bytes_uploaded(double):
    # GetBytesPerCell counts what Upload puts in the buffers, exactly.
    scene = mesh_scene("hexa", double=double)
    scene.render()
    mesh = scene.mapper.GetMesh()
    buffers = hexraycast.vtkHexahedralMeshBuffers()
    assert buffers.Upload(scene.window, mesh, double)
    counted = hexraycast.vtkHexahedralMeshBuffers.GetBytesPerCell(mesh, double) * mesh.GetNumberOfCells()
    assert buffers.GetUploadedBytes() == pytest.approx(counted, rel=1e-12)
    assert buffers.GetNumberOfBoundaryTriangles() == mesh.GetNumberOfBoundaryTriangles()
    assert scene.mapper.GetLastBytesPerCell() == pytest.approx(counted / mesh.GetNumberOfCells())
    buffers.ReleaseGraphicsResources(scene.window)


def test_a_mesh_over_the_texture_buffer_limit_is_refused_with_an_error():
    # The refusal itself, on a mesh that fits the context: the limit lowered
    # below what it needs (a mesh over GL_MAX_TEXTURE_BUFFER_SIZE, about 22
    # million cells here, does not fit in CI). Single precision fits a limit
    # that double precision, needing twice the texels, does not.
    scene = mesh_scene("hexa")
    errors = []
    scene.mapper.AddObserver(vtkCommand.ErrorEvent, lambda obj, event: errors.append(event))
    assert scene.renderer.GetBackground() == (0.0, 0.0, 0.0)
    full = scene.render()
    assert full[..., 3].max() > 0.1 and not errors
    largest = hexraycast.vtkHexahedralRayCastMapper.GetLargestTextureBuffer
    single, double = largest(scene.mapper.GetMesh(), False), largest(scene.mapper.GetMesh(), True)
    assert double > single, "double precision needs more texels (its points)"
    scene.mapper.SetMaximumTextureBufferSize(single)
    scene.mapper.SetUseDoublePrecision(True)
    scene.window.Render()
    assert len(errors) == 1, "one error for the refused frame"
    assert scene.mapper.GetFloatImage().GetNumberOfPoints() == 0, "nothing captured"
    grab = vtkWindowToImageFilter()
    grab.SetInput(scene.window)
    grab.ShouldRerenderOff()  # the frame just drawn, not another refused one
    grab.ReadFrontBufferOff()
    grab.Update()
    drawn = vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars())
    assert drawn.max() == 0, "nothing drawn over the black background"
    scene.mapper.SetUseDoublePrecision(False)
    again = scene.render()
    assert len(errors) == 1 and np.abs(again - full).max() == 0, "single precision fits"
    scene.mapper.SetMaximumTextureBufferSize(single - 1)
    scene.window.Render()
    assert len(errors) == 2 and scene.mapper.GetFloatImage().GetNumberOfPoints() == 0
    scene.mapper.SetMaximumTextureBufferSize(0)  # the context's limit again
    assert np.abs(scene.render() - full).max() == 0


def resident_bytes():
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_repeated_uploads_release_what_they_replace():
    # llvmpipe keeps buffers and textures in this process's memory, so a
    # leaked upload shows as resident memory: each one of this mesh is about
    # 2.6 MB, and 25 of them leaked would add 65 MB.
    scene = mesh_scene("hexa")
    scalars = scene.grid.GetPointData().GetScalars()
    for _ in range(5):
        scalars.Modified()
        scene.render()
    before = resident_bytes()
    for _ in range(25):
        scalars.Modified()
        scene.render()
    assert scene.mapper.GetNumberOfCellUploads() == 30
    growth = resident_bytes() - before
    assert growth < 16e6, f"resident memory grew by {growth / 1e6:.1f} MB over 25 uploads"


def test_discretized_colour_map_is_read_continuously():
    """A vtkDiscretizableColorTransferFunction (ParaView's colour maps, with
    Discretize on by default) gives the same image as the same nodes in a
    vtkColorTransferFunction: the node colours are read with GetTable, as
    VTK's volume mappers read them, not through the 8-bit discrete table."""
    from vtkmodules.vtkRenderingCore import vtkDiscretizableColorTransferFunction

    scene = mesh_scene("hexa")
    plain = scene.render()
    prop = scene.volume.GetProperty()
    continuous = prop.GetRGBTransferFunction(0)
    discrete = vtkDiscretizableColorTransferFunction()
    node = [0.0] * 6
    for i in range(continuous.GetSize()):
        continuous.GetNodeValue(i, node)
        discrete.AddRGBPoint(*node)
    discrete.DiscretizeOn()
    discrete.SetNumberOfValues(256)
    discrete.Build()
    middle = 0.5 * sum(continuous.GetRange())
    stepped, exact = [0.0] * 3, [0.0] * 3
    discrete.GetColor(middle, stepped)
    continuous.GetColor(middle, exact)
    assert stepped != exact, "GetColor of the discrete map is its 8-bit table"
    prop.SetColor(discrete)
    assert np.array_equal(scene.render(), plain)


@pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs an X server (Xvfb)")
def test_rays_over_the_loop_budget_go_on_in_the_next_pass():
    """Where OpenGL is a software rasterizer (llvmpipe ends the loops of a
    shader invocation after 65,535 iterations, without a word: down a column
    of cells, after 500 to 600 of them), a pass walks at most 256 cells of a
    ray and the next pass goes on from the cell where it stopped. Down 4 x 4
    columns of 300, 600 and 1,200 cells no ray stops, the image is the CPU
    path's within the float32 bound in both precisions (and with the
    maximum intensity projection, whose extreme so far each pass carries),
    and a software rasterizer takes one pass for every 256 cells. Elsewhere
    there is no cap and one pass."""
    from paths import assert_within_float32_bound, gpu_and_cpu_images

    window, _ = shared_data.shared_offscreen_window(16, 16)
    for length, double, maximum in ((300, False, False), (600, False, False), (600, True, False),
                                    (600, False, True), (1200, False, False)):
        grid, volume, camera = shared_data.column(length)
        camera.SetClippingRange(0.1, 4.0 * length)

        def configure(mapper):
            mapper.SetNumberOfGaussPoints(2)
            mapper.SetEarlyTerminationOpacity(1.0)
            mapper.SetUseDoublePrecision(double)
            if maximum:
                mapper.SetBlendModeToMaximumIntensity()
        gpu_image, cpu_image, cells, gpu = gpu_and_cpu_images(grid, volume, camera, 16, 16, configure)
        software = hexraycast.vtkHexahedralRayCastMapper.IsSoftwareRenderer(window)  # once drawn in
        truncated = gpu.GetLastNumberOfTruncatedRays()
        passes = gpu.GetLastNumberOfPasses()
        through = int((cells >= length).sum())  # CPU rays across every cell
        print(f"{length} cells{' (fp64)' if double else ''}{' (maximum)' if maximum else ''}: "
              f"{truncated} rays stopped, {passes} passes, "
              f"{through} cross the whole column")
        assert through > 0 and truncated == 0
        assert passes == (-(-length // 256) if software else 1)
        assert_within_float32_bound(gpu_image, cpu_image, cells, f"column of {length}", 0.5)
