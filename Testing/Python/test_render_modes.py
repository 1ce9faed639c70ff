"""vtkHexahedralRayCastMapper's two paths, chosen by its render mode.

- Default takes the CPU path on a software rasterizer (this machine's
  llvmpipe) and says so in GetLastUsedRenderMode.
- The CPU path casts the rays of vtkHexahedralReferenceMapper::RenderImage
  through the same C++ walker and integrator, so its float capture equals
  RenderImage's double image up to float32 storage: 2^-24 per value at most,
  on every pixel (values are at most 1).
- Forced GPU against forced CPU, each against the reference: the GPU's
  float32 bound of test_gpu_mapper (64 u (1 + cells), 0.5 % of the pixels
  allowed other paths along silhouettes); and the two captures against each
  other directly, within the sum of the two paths' bounds against the double
  reference (check_gpu_against_cpu), on the shared meshes, with opaque
  geometry, the camera inside and a moved volume.
- Bad input: the same errors and warnings, naming the problem, from both
  paths, to the mapper's observers and printed; nothing drawn.
- Early termination and the step bound through the CPU path: fewer cell
  steps, and the image within what stopping a ray can miss.
- Level of detail: a larger image sample distance casts fewer rays; an
  interactive frame (the window's desired update rate) adjusts it; a still
  frame is full resolution and equals the full image.
- Invisible cells: crossed without integrating, counted, and the image is
  the same as with every cell integrated; classified again on a transfer
  function change, never on a camera change.
"""

import contextlib
import os
import re

import numpy as np
import pytest

import hexraycast
from hexraycast import scenes
from hexraycast.numpy_support import image_to_rgba
import shared_data
from vtkmodules.util.misc import calldata_type
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.util.vtkConstants import VTK_STRING
from vtkmodules.vtkCommonCore import (vtkCommand, vtkDoubleArray, vtkLogger, vtkOutputWindow, vtkPoints,
                                      vtkStringOutputWindow)
from vtkmodules.vtkCommonDataModel import VTK_TRIANGLE, vtkImageData, vtkUnstructuredGrid
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401

from test_gpu_mapper import (CHAIN, HEIGHT, UNIT_ROUNDOFF, WIDTH, Scene, camera_inside_scene,
                             check_against_reference, check_within_bound, depth_to_t, mesh_scene,
                             moved_volume_scene, reference_to_depth, sphere_in_hexa)

pytestmark = pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs an X server (Xvfb)")

MAPPER = hexraycast.vtkHexahedralRayCastMapper
FLOAT_STORAGE = 2.0 ** -24


def on_cpu(scene):
    scene.mapper.SetRequestedRenderModeToCPU()
    return scene


def same_reference(scene):
    """A vtkHexahedralReferenceMapper on the scene's grid whose mesh has the
    precision of the scene mapper's (the CPU path reads the mesh in it)."""
    reference = hexraycast.vtkHexahedralReferenceMapper()
    reference.SetInputData(scene.grid)
    reference.SetUseDoublePrecision(scene.mapper.GetUseDoublePrecision())
    return reference


def reference_image(scene):
    """RenderImage of the CPU reference, with the scene mapper's options."""
    reference = same_reference(scene)
    reference.SetEarlyTerminationOpacity(scene.mapper.GetEarlyTerminationOpacity())
    reference.SetNumberOfGaussPoints(scene.mapper.GetNumberOfGaussPoints())
    reference.SetBlendMode(scene.mapper.GetBlendMode())
    image = vtkImageData()
    reference.RenderImage(scene.renderer, scene.volume, image)
    return image


def test_default_picks_the_cpu_on_a_software_rasterizer():
    scene = mesh_scene("hexa")
    scene.mapper.SetRequestedRenderModeToDefault()
    assert scene.mapper.GetLastUsedRenderMode() == MAPPER.UndefinedRenderMode
    scene.render()
    renderer_name = scene.window.ReportCapabilities().split("OpenGL renderer string:")[1].split("\n")[0]
    software = any(name in renderer_name.lower() for name in ("llvmpipe", "softpipe", "swr"))
    assert MAPPER.IsSoftwareRenderer(scene.window) == software, renderer_name
    expected = MAPPER.CPURenderMode if software else MAPPER.GPURenderMode
    assert scene.mapper.GetLastUsedRenderMode() == expected, renderer_name
    scene.mapper.SetRequestedRenderModeToGPU()
    scene.render()
    assert scene.mapper.GetLastUsedRenderMode() == MAPPER.GPURenderMode
    assert scene.mapper.GetLastNumberOfPasses() >= 1
    scene.mapper.SetRequestedRenderModeToCPU()
    scene.render()
    assert scene.mapper.GetLastUsedRenderMode() == MAPPER.CPURenderMode


@pytest.mark.parametrize("double", [False, True], ids=["fp32", "fp64"])
@pytest.mark.parametrize("name", ["hexa", "bluntfin", "disk", "can"])
def test_cpu_path_is_the_reference_image(name, double):
    scene = on_cpu(mesh_scene(name, double=double))
    cpu = scene.render()
    reference = image_to_rgba(reference_image(scene))
    assert scene.mapper.GetLastUsedRenderMode() == MAPPER.CPURenderMode
    assert cpu.shape == reference.shape
    assert (reference[..., 3] > 0).mean() > 0.03, "the mesh should be in view"
    error = np.abs(cpu - reference).max()
    assert error <= FLOAT_STORAGE, f"{name}: {error:.3g}"
    assert scene.mapper.GetLastNumberOfRays() == WIDTH * HEIGHT
    assert scene.mapper.GetLastNumberOfCellSteps() > WIDTH * HEIGHT * 0.03


@pytest.mark.parametrize("name", ["hexa", "bluntfin", "comb", "disk", "can"])
def test_cpu_single_precision_against_double_reference(name):
    """The CPU path's default reads the mesh rounded once to float32 and
    computes in double: a perturbation of the same size as the GPU's float32
    storage with fewer roundings after it, so within the GPU's float32 bound
    (check_against_reference); and it takes at most 450 B per cell on the
    meshes of 10,000 cells or more, less than in double precision."""
    scene = on_cpu(mesh_scene(name))
    single = scene.render()
    check_against_reference(scene, single, f"{name} CPU fp32 against fp64")
    single_bytes = scene.mapper.GetLastBytesPerCell()
    scene.mapper.SetUseDoublePrecision(True)
    scene.render()
    double_bytes = scene.mapper.GetLastBytesPerCell()
    print(f"{name}: {single_bytes:.0f} B per cell in fp32, {double_bytes:.0f} in fp64")
    assert 0 < single_bytes < double_bytes
    if scene.grid.GetNumberOfCells() >= 10000:
        assert single_bytes <= 450.0, f"{name}: {single_bytes:.0f} B per cell"


def gpu_and_cpu(scene):
    scene.mapper.SetRequestedRenderModeToGPU()
    gpu = scene.render()
    assert scene.mapper.GetLastUsedRenderMode() == MAPPER.GPURenderMode
    scene.mapper.SetRequestedRenderModeToCPU()
    cpu = scene.render()
    assert scene.mapper.GetLastUsedRenderMode() == MAPPER.CPURenderMode
    return gpu, cpu


def check_gpu_against_cpu(gpu, cpu, cells, what, bound=None, gpu_other_paths=None):
    """The forced GPU capture against the forced CPU capture, pixel by pixel.

    Each path has a bound against the double reference R: the GPU's float32
    bound |GPU - R| <= 64 u (1 + N) (check_against_reference,
    test_gpu_mapper.test_shared_meshes_match_reference), and the CPU path's
    single precision bound |CPU - R| <= 64 u (1 + N), the same one
    (test_cpu_single_precision_against_double_reference), N the cells of R's
    ray, u = 2^-24; each path may leave it on 0.5 % of the covered pixels
    (silhouette slivers). So, by the triangle inequality, |GPU - CPU| <=
    2 x 64 u (1 + N), the sum of the two bounds, on all but 0.5 % + 0.5 % of
    the covered pixels. A scene whose per-path bounds have other terms
    (opaque geometry) passes their sum as `bound`, and the pixels the GPU's
    own bound allows over it as `gpu_other_paths`."""
    if bound is None:
        bound = 2 * CHAIN * UNIT_ROUNDOFF * (1.0 + cells)
    bound = np.broadcast_to(bound, cells.shape)
    error = np.abs(gpu - cpu).max(axis=2)
    covered = (gpu[..., 3] > 0) | (cpu[..., 3] > 0) | (cells > 0)
    allowed = 0.005 * covered.sum() + (0.005 * covered.sum() if gpu_other_paths is None else gpu_other_paths)
    return check_within_bound(error, bound, covered, allowed, what, "GPU + CPU bound")


@pytest.mark.parametrize("name", ["hexa", "bluntfin", "comb", "disk", "can"])
def test_forced_paths_agree_on_shared_meshes(name):
    scene = mesh_scene(name)
    gpu, cpu = gpu_and_cpu(scene)
    check_gpu_against_cpu(gpu, cpu, scene.reference()[1], f"{name} GPU against CPU")
    # The bound's two terms: each path against the double reference. (They
    # imply the check above, which comes first to report the paths' own
    # disagreement.)
    check_against_reference(scene, gpu, f"{name} GPU against the reference")
    check_against_reference(scene, cpu, f"{name} CPU against the reference")
    assert np.abs(cpu - image_to_rgba(reference_image(scene))).max() <= FLOAT_STORAGE


@pytest.mark.parametrize("make", [moved_volume_scene, camera_inside_scene], ids=["moved", "inside"])
def test_forced_paths_agree_moved_and_inside(make):
    scene = make()
    gpu, cpu = gpu_and_cpu(scene)
    check_gpu_against_cpu(gpu, cpu, scene.reference()[1], f"{make.__name__}: GPU against CPU")
    check_against_reference(scene, gpu, make.__name__)
    check_against_reference(scene, cpu, f"{make.__name__} CPU")
    assert np.abs(cpu - image_to_rgba(reference_image(scene))).max() <= FLOAT_STORAGE
    if make is camera_inside_scene:
        assert gpu[..., 3].min() > 0.0 and cpu[..., 3].min() > 0.0, "every ray starts inside"


def test_forced_paths_agree_on_iso_surfaces():
    scene = mesh_scene("bluntfin")
    low, high = scene.grid.GetPointData().GetScalars().GetRange()
    scene.volume.GetProperty().GetIsoSurfaceValues().SetValue(0, low + 0.4 * (high - low))
    scene.volume.GetProperty().ShadeOn()
    scene.mapper.SetBlendModeToCompositeIsoSurface()
    gpu, cpu = gpu_and_cpu(scene)
    capture = scene.mapper.GetFloatImage()
    depth = vtk_to_numpy(capture.GetPointData().GetArray("SurfaceDepth"))
    normal = vtk_to_numpy(capture.GetPointData().GetArray("SurfaceNormal"))
    reference = reference_image(scene)
    ref_depth = vtk_to_numpy(reference.GetPointData().GetArray("SurfaceDepth"))
    ref_normal = vtk_to_numpy(reference.GetPointData().GetArray("SurfaceNormal"))
    assert (ref_depth >= 0).mean() > 0.02, "the surface should be in view"
    assert np.abs(cpu - image_to_rgba(reference)).max() <= FLOAT_STORAGE
    assert np.abs(depth - ref_depth).max() == 0.0, "SurfaceDepth is kept in double"
    assert np.abs(normal - ref_normal).max() <= FLOAT_STORAGE
    # The GPU against the CPU: same surfaces found on all but silhouette pixels.
    assert np.abs(gpu[..., 3] - cpu[..., 3]).max(axis=None) < 1.0
    agree = np.abs(gpu - cpu).max(axis=2) <= 1e-3
    assert agree.mean() > 0.99, f"{(~agree).sum()} pixels differ by more than 1e-3"


def test_cpu_path_stops_at_opaque_geometry():
    scene, cpu, depth = sphere_in_hexa(MAPPER.CPURenderMode)
    expected, _ = reference_to_depth(scene, depth, double=scene.mapper.GetUseDoublePrecision())
    stopped = depth < 1.0
    assert stopped.mean() > 0.05, "the sphere should cover part of the view"
    # The same depth, unprojected in double here and in the mapper: the
    # ends differ by rounding only, far below 1e-9 of the colour.
    assert np.abs(cpu - expected).max() <= FLOAT_STORAGE + 1e-9
    full = on_cpu(mesh_scene("hexa")).render()
    assert (full[..., 3][stopped] - cpu[..., 3][stopped]).max() > 0.05, "the sphere stops the rays"


def test_forced_paths_agree_with_opaque_geometry():
    """The sphere in hexa.vtk drawn by each path, compared directly. The sum
    of the paths' bounds against the double reference R stopped at the
    sphere: the GPU's, 64 u (1 + N) plus the colour of the path that the
    depth's quantisation and float reconstruction can add, on all but 0.5 %
    of the stopped pixels (test_gpu_mapper.test_opaque_sphere_stops_rays);
    the CPU's, 2^-24 + 1e-9 against the reference of its own precision
    (test_cpu_path_stops_at_opaque_geometry), which is within 64 u (1 + N)
    of R on all but 0.5 % of the covered pixels (the single precision
    bound, test_cpu_single_precision_against_double_reference)."""
    scene, gpu, depth = sphere_in_hexa(MAPPER.GPURenderMode)
    assert scene.mapper.GetLastUsedRenderMode() == MAPPER.GPURenderMode
    cpu_scene, cpu, cpu_depth = sphere_in_hexa(MAPPER.CPURenderMode)
    assert cpu_scene.mapper.GetLastUsedRenderMode() == MAPPER.CPURenderMode
    assert np.array_equal(depth, cpu_depth), "the same sphere in both windows"
    stopped = depth < 1.0
    assert stopped.mean() > 0.05, "the sphere should cover part of the view"
    _, cells = reference_to_depth(scene, depth)
    t_far = depth_to_t(scene.camera, depth)[3]
    # test_opaque_sphere_stops_rays's depth slack: the largest extinction
    # times 1e-5 of the ray's length.
    sigma = max(scene.volume.GetProperty().GetScalarOpacity().GetValue(v)
                for v in np.linspace(*scene.grid.GetPointData().GetScalars().GetRange(), 64))
    sigma /= scene.volume.GetProperty().GetScalarOpacityUnitDistance()
    depth_slack = sigma * 1e-5 * t_far
    bound = (CHAIN * UNIT_ROUNDOFF * (1.0 + cells) + depth_slack            # GPU against R
             + CHAIN * UNIT_ROUNDOFF * (1.0 + cells) + FLOAT_STORAGE + 1e-9)  # CPU against R
    check_gpu_against_cpu(gpu, cpu, cells, "opaque sphere: GPU against CPU", bound,
                          gpu_other_paths=0.005 * stopped.sum())
    # And both stop there: the same rays lose what lies behind the sphere.
    full = on_cpu(mesh_scene("hexa")).render()
    for image in (gpu, cpu):
        assert (full[..., 3][stopped] - image[..., 3][stopped]).max() > 0.05


def forced(scene, mode):
    scene.mapper.SetRequestedRenderMode(MAPPER.CPURenderMode if mode == "cpu" else MAPPER.GPURenderMode)
    return scene


def reference_at(scene, width, height):
    reference = same_reference(scene)
    reference.SetEarlyTerminationOpacity(scene.mapper.GetEarlyTerminationOpacity())
    reference.SetNumberOfGaussPoints(scene.mapper.GetNumberOfGaussPoints())
    image = vtkImageData()
    reference.RenderImage(scene.volume, scene.camera, width, height, image)
    cells = vtk_to_numpy(image.GetPointData().GetArray("Cells")).reshape(height, width)
    return image_to_rgba(image), cells


@pytest.mark.parametrize("mode", ["cpu", "gpu"])
def test_image_sample_distance_casts_fewer_rays(mode):
    scene = forced(mesh_scene("bluntfin"), mode)
    full = scene.render()
    assert scene.mapper.GetLastNumberOfRays() == WIDTH * HEIGHT
    full_steps = scene.mapper.GetLastNumberOfCellSteps()
    scene.mapper.SetImageSampleDistance(2.0)
    coarse = scene.render()
    assert scene.mapper.GetLastImageSampleDistance() == 2.0
    assert scene.mapper.GetLastNumberOfRays() == (WIDTH // 2) * (HEIGHT // 2)
    assert coarse.shape == (HEIGHT // 2, WIDTH // 2, 4)
    # The rays through the centres of the coarse image's pixels: the
    # reference at that size (same aspect), within each path's bound.
    expected, cells = reference_at(scene, WIDTH // 2, HEIGHT // 2)
    assert (expected[..., 3] > 0).mean() > 0.03
    error = np.abs(coarse - expected).max(axis=2)
    if mode == "cpu":
        assert error.max() <= FLOAT_STORAGE
        assert scene.mapper.GetLastNumberOfCellSteps() < 0.3 * full_steps
    else:
        over = error > 64 * 2.0 ** -24 * (1.0 + cells)
        assert over.mean() <= 0.005, f"{over.sum()} pixels over the float32 bound"
    scene.mapper.SetImageSampleDistance(1.0)
    again = scene.render()
    assert np.abs(again - full).max() == 0.0


@pytest.mark.parametrize("mode", ["cpu", "gpu"])
def test_interactive_frames_adjust_and_still_frames_are_full(mode):
    scene = forced(mesh_scene("bluntfin"), mode)
    mapper = scene.mapper
    full = scene.render()
    mapper.AutoAdjustSampleDistancesOn()
    mapper.SetMaximumImageSampleDistance(4.0)
    scene.window.SetDesiredUpdateRate(5000.0)  # 0.2 ms a frame: as coarse as allowed
    distances = []
    for _ in range(3):
        scene.render()
        distances.append(mapper.GetLastImageSampleDistance())
    assert distances[-1] == 4.0, distances
    assert mapper.GetLastNumberOfRays() == (WIDTH // 4) * (HEIGHT // 4)
    scene.window.SetDesiredUpdateRate(0.0001)  # a still render
    still = scene.render()
    assert mapper.GetLastImageSampleDistance() == 1.0
    assert mapper.GetLastNumberOfRays() == WIDTH * HEIGHT
    assert np.abs(still - full).max() == 0.0, "the still frame is the full image"


def test_first_interactive_frame_is_full_resolution():
    scene = on_cpu(mesh_scene("hexa"))
    scene.mapper.AutoAdjustSampleDistancesOn()
    scene.window.SetDesiredUpdateRate(5000.0)
    scene.render()
    assert scene.mapper.GetLastImageSampleDistance() == 1.0, "no frame time measured yet"


def thresholded(scene, fraction=0.5):
    """Opacity zero below `fraction` of the range, then a ramp: many cells invisible."""
    low, high = scene.grid.GetPointData().GetScalars().GetRange()
    opacity = scene.volume.GetProperty().GetScalarOpacity()
    opacity.RemoveAllPoints()
    opacity.AddPoint(low, 0.0)
    opacity.AddPoint(low + fraction * (high - low), 0.0)
    opacity.AddPoint(high, 0.8)
    return scene


@pytest.mark.parametrize("name,fraction", [("bluntfin", 0.25), ("comb", 0.5)])
def test_invisible_cells_are_crossed_without_integrating(name, fraction):
    scene = on_cpu(thresholded(mesh_scene(name), fraction))
    skipped = scene.render()
    steps = scene.mapper.GetLastNumberOfCellSteps()
    avoided = scene.mapper.GetLastNumberOfSkippedCells()
    assert avoided > 0.2 * steps, f"{avoided} of {steps} cell steps skipped"
    reference = same_reference(scene)
    reference.SetNumberOfGaussPoints(scene.mapper.GetNumberOfGaussPoints())
    reference.SetEarlyTerminationOpacity(scene.mapper.GetEarlyTerminationOpacity())
    reference.SetSkipInvisibleCells(False)
    image = vtkImageData()
    reference.RenderImage(scene.renderer, scene.volume, image)
    assert reference.GetNumberOfSkippedCells() == 0
    assert reference.GetNumberOfCellSteps() == steps
    assert (image_to_rgba(image)[..., 3] > 0.01).mean() > 0.02, "something visible"
    # Early termination sees the same opacities: the images are equal.
    assert np.abs(skipped - image_to_rgba(image)).max() <= FLOAT_STORAGE
    print(f"{name}: {avoided} of {steps} cell steps crossed without integrating")


def iso_scene():
    """The combustor with surfaces at 0.3 and 0.6 of its range, visible
    (opacity zero only below 0.2): shown alone, every cell without a surface
    value is invisible; inside the volume, those below 0.2. Its fields jump at
    faces (not parallelograms), where a surface is counted across the face."""
    scene = thresholded(mesh_scene("comb"), 0.2)
    low, high = scene.grid.GetPointData().GetScalars().GetRange()
    iso = scene.volume.GetProperty().GetIsoSurfaceValues()
    iso.SetValue(0, low + 0.3 * (high - low))
    iso.SetValue(1, low + 0.6 * (high - low))
    return scene


def test_invisible_cells_with_iso_surfaces_keep_every_crossing():
    scene = on_cpu(iso_scene())
    for mode in (MAPPER.ISOSURFACE_BLEND, MAPPER.COMPOSITE_ISOSURFACE_BLEND):
        scene.mapper.SetBlendMode(mode)
        skipped = scene.render()
        assert scene.mapper.GetLastNumberOfSkippedCells() > 0
        reference = same_reference(scene)
        reference.SetBlendMode(mode)
        reference.SetEarlyTerminationOpacity(scene.mapper.GetEarlyTerminationOpacity())
        reference.SetSkipInvisibleCells(False)
        image = vtkImageData()
        reference.RenderImage(scene.renderer, scene.volume, image)
        assert np.abs(skipped - image_to_rgba(image)).max() <= FLOAT_STORAGE, mode


def test_cells_are_classified_on_transfer_function_changes_only():
    reference = hexraycast.vtkHexahedralReferenceMapper()
    scene = thresholded(mesh_scene("bluntfin"))
    reference.SetInputData(scene.grid)
    scene.volume.SetMapper(reference)
    image = vtkImageData()
    reference.RenderImage(scene.renderer, scene.volume, image)
    assert reference.GetNumberOfCellClassifications() == 1
    scene.camera.Azimuth(30.0)
    reference.RenderImage(scene.renderer, scene.volume, image)
    assert reference.GetNumberOfCellClassifications() == 1, "a camera change classifies nothing"
    before = reference.GetNumberOfSkippedCells()
    thresholded(scene, 0.2)
    reference.RenderImage(scene.renderer, scene.volume, image)
    assert reference.GetNumberOfCellClassifications() == 2
    assert reference.GetNumberOfSkippedCells() < before, "fewer cells invisible"


# -- Bad input ----------------------------------------------------------------

# A VTK error or warning as vtkErrorMacro and vtkWarningMacro word it:
# "ERROR: In <file>, line <n>\n<class> (<address>): <text>\n\n".
VTK_MESSAGE = re.compile(r"(ERROR|Warning): In [^\n]*, line \d+\n(\w+) \(0x[0-9a-fA-F]+\): (.*?)\n\n", re.S)


def vtk_messages(text):
    """(kind, the sender's class, text) of each VTK error and warning in
    `text`, the objects' addresses in the text left out (two mappers' differ)."""
    return [(kind, sender, re.sub(r" \(0x[0-9a-fA-F]+\)", "", body))
            for kind, sender, body in VTK_MESSAGE.findall(text)]


class ObservedMessages:
    """The errors and warnings that reach observers on `objects`. Observed,
    they are not printed (a printed error fails the test)."""

    def __init__(self, *objects):
        self.text = []

        @calldata_type(VTK_STRING)
        def keep(obj, event, message):
            self.text.append(message)

        self.keep = keep
        for obj in objects:
            obj.AddObserver(vtkCommand.ErrorEvent, keep)
            obj.AddObserver(vtkCommand.WarningEvent, keep)

    def take(self):
        """The messages since the last take, as vtk_messages."""
        messages = vtk_messages("".join(self.text))
        self.text.clear()
        return messages


@contextlib.contextmanager
def printed_messages():
    """What VTK prints while the block runs, as vtk_messages in the list this
    yields (filled at the block's end), instead of printed: a
    vtkStringOutputWindow in place of the output window, and vtkLogger's own
    copy to stderr off meanwhile (its stderr verbosity is the cutoff: these
    tests add no other sink)."""
    previous = vtkOutputWindow.GetInstance()
    verbosity = vtkLogger.GetCurrentVerbosityCutoff()
    window = vtkStringOutputWindow()
    vtkOutputWindow.SetInstance(window)
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_OFF)
    messages = []
    try:
        yield messages
    finally:
        vtkLogger.SetStderrVerbosity(verbosity)
        vtkOutputWindow.SetInstance(previous)
        messages.extend(vtk_messages(window.GetOutput()))


def lattice_scene(mode):
    """A 3^3 lattice of hexahedra (27 cells, 64 points, point scalars
    "scalars"), its volume and camera, on a new mapper forced to `mode`: each
    path packs the mesh itself (the mesh reports its problems when it packs)."""
    grid = shared_data.lattice(3)
    scene = Scene(grid, scenes.data_volume(grid), scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2))
    scene.mapper.SetRequestedRenderMode(mode)
    return scene


def with_array(grid, data, name, values):
    array = numpy_to_vtk(np.asarray(values, dtype=np.float64), deep=True)
    array.SetName(name)
    getattr(grid, data)().AddArray(array)
    return grid


def no_input(mapper):
    mapper.RemoveAllInputConnections(0)


def empty_grid(mapper):
    mapper.SetInputData(vtkUnstructuredGrid())


def no_scalars(mapper):
    grid = shared_data.lattice(3)
    grid.GetPointData().RemoveArray("scalars")
    mapper.SetInputData(grid)


def unknown_array(mapper):
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectScalarArray("no such array")


def only_triangles(mapper):
    grid = vtkUnstructuredGrid()
    points = vtkPoints()
    for point in ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)):
        points.InsertNextPoint(point)
    grid.SetPoints(points)
    grid.InsertNextCell(VTK_TRIANGLE, 3, [0, 1, 2])
    scalars = vtkDoubleArray()
    scalars.SetName("s")
    scalars.SetNumberOfTuples(3)
    scalars.Fill(0.5)
    grid.GetPointData().SetScalars(scalars)
    mapper.SetInputData(grid)


def field_data(mapper):
    """A field-data array (one value for the whole data set, VTK's
    USE_FIELD_DATA) cannot colour a volume."""
    from vtkmodules.vtkRenderingCore import VTK_SCALAR_MODE_USE_FIELD_DATA

    mapper.SetInputData(with_array(shared_data.lattice(3), "GetFieldData", "time", [1.0]))
    mapper.SetScalarMode(VTK_SCALAR_MODE_USE_FIELD_DATA)
    mapper.SelectScalarArray("time")


def short_cell_array(mapper):
    mapper.SetInputData(with_array(shared_data.lattice(3), "GetCellData", "short", [0.0, 1.0, 2.0]))
    mapper.SetScalarModeToUseCellFieldData()
    mapper.SelectScalarArray("short")


def unsupported_blend_mode(mapper):
    mapper.SetBlendMode(3)  # vtkVolumeMapper's ADDITIVE_BLEND


def nan_scalars(mapper):
    grid = shared_data.lattice(3)
    grid.GetPointData().GetScalars().SetTuple1(1 + 4 * (1 + 4 * 1), float("nan"))  # interior point
    mapper.SetInputData(grid)


# What is wrong: (the change to a good mapper, the messages it gets, each as
# (kind, words of its text or a tuple of them), whether the frame is
# refused). The messages are the mapper's own (vtkHexahedralVolumeMapper's,
# and its packed mesh's, vtkHexahedralMesh) and, without input, the
# executive's: what the mapper reports, as TestHexahedralBadInput.cxx reads
# it from the C++ reference mapper.
BAD_INPUTS = {
    "no-input": (no_input, [("ERROR", ("Input port 0 of algorithm vtkHexahedralRayCastMapper",
                                       "has 0 connections but is not optional"))], True),
    "empty-grid": (empty_grid, [("ERROR", "No input grid, or it has no cells")], True),
    "no-scalars": (no_scalars, [("ERROR", "No scalars selected")], True),
    "unknown-array": (unknown_array, [("ERROR", "The input has no point array named 'no such array'"),
                                      ("ERROR", "No scalars selected")], True),
    "no-3d-cells": (only_triangles, [
        ("ERROR", "The grid has no cells that can be rendered"),
        ("Warning", "1 cells are not hexahedra, voxels, wedges, pyramids or tetrahedra")], True),
    "field-data": (field_data, [("ERROR", "The selected array 'time' is field data"),
                                ("ERROR", "No scalars selected")], True),
    "short-cell-array": (short_cell_array, [("ERROR", ("'short' has 3 tuples for 27 cells",
                                                       "as cell data it needs one per cell"))], True),
    "blend-mode": (unsupported_blend_mode, [("ERROR", "Blend mode 3 is not supported")], False),
    "nan-scalars": (nan_scalars, [("Warning", "8 cells have NaN or infinite scalars")], False),
}

PATHS = {"gpu": MAPPER.GPURenderMode, "cpu": MAPPER.CPURenderMode}

def check_messages_name_the_problem(messages, expected, what):
    """Exactly the messages expected, each of its kind and with its words."""
    assert len(messages) == len(expected), f"{what}: {messages}"
    for kind, words in expected:
        words = (words,) if isinstance(words, str) else words
        assert any(k == kind and all(w in text for w in words) for k, text in messages), (
            f"{what}: no {kind} with {words} in {messages}")


@pytest.mark.parametrize("bad,expected", [case[:2] for case in BAD_INPUTS.values()], ids=BAD_INPUTS.keys())
def test_bad_input_gets_the_same_errors_on_both_paths(bad, expected):
    """Each path on a mapper of its own, two frames: the same errors and
    warnings, frame by frame, reach the observers of the mapper, its packed
    mesh (whose messages are its own) and its executive, and they name the
    problem. The mesh reports when it packs, in the first frame only; the
    mapper's own errors come every frame."""
    frames = {}
    for name, mode in PATHS.items():
        scene = lattice_scene(mode)
        bad(scene.mapper)
        observed = ObservedMessages(scene.mapper, scene.mapper.GetMesh(), scene.mapper.GetExecutive())
        frames[name] = []
        for _ in range(2):
            scene.window.Render()
            frames[name].append([(kind, text) for kind, _, text in observed.take()])
        # Without input the mapper never renders: no path is taken.
        used = MAPPER.UndefinedRenderMode if bad is no_input else mode
        assert scene.mapper.GetLastUsedRenderMode() == used, name
        scene.renderer.RemoveAllViewProps()
    check_messages_name_the_problem(frames["gpu"][0], expected, "GPU path")
    assert frames["cpu"] == frames["gpu"], "the same messages, frame by frame"


@pytest.mark.parametrize("bad,expected", [case[:2] for case in BAD_INPUTS.values()], ids=BAD_INPUTS.keys())
def test_bad_input_prints_the_same_errors_on_both_paths(bad, expected):
    """Without an observer (VTK's default), what each path prints: the same
    messages, from the same classes, naming the problem."""
    printed = {}
    for name, mode in PATHS.items():
        scene = lattice_scene(mode)
        bad(scene.mapper)
        with printed_messages() as messages:
            scene.window.Render()
        printed[name] = messages
        scene.renderer.RemoveAllViewProps()
    check_messages_name_the_problem([(kind, text) for kind, _, text in printed["gpu"]], expected, "GPU path")
    assert printed["cpu"] == printed["gpu"], "the same messages from the same classes"


def shown(scene):
    """The window's back buffer as drawn by the last frame (not drawn again)."""
    from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter

    grab = vtkWindowToImageFilter()
    grab.SetInput(scene.window)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    grab.ShouldRerenderOff()
    grab.Update()
    return vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars())


@pytest.mark.parametrize("mode", ["gpu", "cpu"])
def test_refused_input_draws_and_captures_nothing(mode):
    """After a good frame, input that the mapper refuses (an error, no cells
    packed): nothing drawn over the black background, and nothing captured
    (an empty capture, or rays that met nothing), on either path. (Without
    input the mapper is not called at all: left out.)"""
    for name, (bad, _, refused) in BAD_INPUTS.items():
        if not refused or bad is no_input:
            continue
        scene = lattice_scene(PATHS[mode])
        assert scene.render()[..., 3].max() > 0.1, "the good frame draws"
        bad(scene.mapper)
        observed = ObservedMessages(scene.mapper, scene.mapper.GetMesh())
        scene.window.Render()
        assert any(kind == "ERROR" for kind, _, _ in observed.take()), name
        assert shown(scene).max() == 0, f"{name}: something drawn"
        capture = scene.mapper.GetFloatImage()
        rgba = capture.GetPointData().GetArray("RGBA") if capture.GetNumberOfPoints() else None
        values = vtk_to_numpy(rgba) if rgba is not None else np.zeros(0)
        assert np.isfinite(values).all()
        assert not values.any(), f"{name}: the last good frame's capture is kept"
        scene.renderer.RemoveAllViewProps()


def opaque_hexa():
    """hexa.vtk on the CPU path with 4 times its opacity per unit length:
    half the view reaches an opacity of 0.99 (never stopped: mesh_scene's
    EarlyTerminationOpacity of 1)."""
    scene = on_cpu(mesh_scene("hexa"))
    prop = scene.volume.GetProperty()
    prop.SetScalarOpacityUnitDistance(0.25 * prop.GetScalarOpacityUnitDistance())
    return scene


def test_cpu_path_stops_rays_at_the_early_termination_opacity():
    """EarlyTerminationOpacity through the mapper's CPU path (its options
    handed to the C++ ray caster): fewer cell steps as it goes down, and the
    image within what it implies. A ray stops once its opacity reaches the
    threshold T; what lies behind adds at most its transmittance, 1 - alpha
    <= 1 - T, to each premultiplied channel (values at most 1): so
    |stopped - full| <= (1 - T) + 2^-24 for each capture's float storage. A
    ray whose opacity never reaches T is not stopped: the same arithmetic,
    the same value. A stopped ray's opacity is at least T."""
    scene = opaque_hexa()
    assert scene.mapper.GetEarlyTerminationOpacity() == 1.0
    full = scene.render()
    assert scene.mapper.GetLastUsedRenderMode() == MAPPER.CPURenderMode
    steps = [scene.mapper.GetLastNumberOfCellSteps()]
    for stop in (0.99, 0.9):
        assert (full[..., 3] >= stop).mean() > 0.2, "opaque enough for early termination"
        scene.mapper.SetEarlyTerminationOpacity(stop)
        image = scene.render()
        assert scene.mapper.GetLastUsedRenderMode() == MAPPER.CPURenderMode
        steps.append(scene.mapper.GetLastNumberOfCellSteps())
        error = np.abs(image - full).max(axis=2)
        assert error.max() <= (1.0 - stop) + 2 * FLOAT_STORAGE, f"T {stop}: {error.max():.6g}"
        assert error.max() > 0.1 * (1.0 - stop), f"T {stop}: the stopped rays miss something"
        never = full[..., 3] < stop - FLOAT_STORAGE
        assert error[never].max() == 0.0, f"T {stop}: a ray below the threshold changed"
        assert image[..., 3][~never].min() >= stop - FLOAT_STORAGE, f"T {stop}: stopped below it"
        print(f"EarlyTerminationOpacity {stop}: {steps[-1]} cell steps of {steps[0]}, "
              f"largest change {error.max():.3g}")
    assert steps[0] > steps[1] > steps[2], f"fewer steps as the threshold goes down: {steps}"
    scene.mapper.SetEarlyTerminationOpacity(1.0)
    assert np.array_equal(scene.render(), full)
    assert scene.mapper.GetLastNumberOfCellSteps() == steps[0]


class ObservedWarnings(ObservedMessages):
    def texts(self):
        return [text for kind, _, text in self.take() if kind == "Warning"]


def test_cpu_step_bound_cuts_the_steps_and_stops_the_rays():
    """MaximumStepsPerRay through the mapper's CPU path (as
    test_gpu_mapper.test_step_bound_stops_rays_and_warns on the GPU path): a
    bound of 3 on hexa.vtk, which each ray enters once, so that its cell
    steps are the cells it crosses (those of the same precision's
    reference). Each ray walks at most 3 of them: the frame's steps are
    sum(min(cells, 3)); a ray with 3 cells or fewer is unchanged; one with
    more stops there, the cells behind lost (its opacity never more than the
    full ray's: the same first cells composited); rays that lose cells are
    counted as truncated, with one warning a frame."""
    bound = 3
    scene = on_cpu(mesh_scene("hexa"))
    observed = ObservedWarnings(scene.mapper)
    full = scene.render()
    _, cells = reference_at(scene, WIDTH, HEIGHT)
    assert scene.mapper.GetLastNumberOfCellSteps() == cells.sum(), "one step a cell, one entry a ray"
    assert scene.mapper.GetLastNumberOfTruncatedRays() == 0 and not observed.texts()
    assert (cells > bound).mean() > 0.3, "most rays in view cross more cells than the bound"
    scene.mapper.SetMaximumStepsPerRay(bound)
    bounded = scene.render()
    assert scene.mapper.GetLastUsedRenderMode() == MAPPER.CPURenderMode
    steps = scene.mapper.GetLastNumberOfCellSteps()
    assert steps == np.minimum(cells, bound).sum(), f"{steps} steps"
    assert steps <= bound * scene.mapper.GetLastNumberOfRays()
    assert scene.mapper.GetLastNumberOfTruncatedRays() >= (cells > bound).sum() > 0
    warnings = observed.texts()
    assert len(warnings) == 1 and f"stopped at MaximumStepsPerRay ({bound})" in warnings[0], warnings
    assert np.isfinite(bounded).all()
    complete = cells <= bound
    assert np.abs(bounded - full).max(axis=2)[complete].max() == 0.0, "rays within the bound unchanged"
    assert (bounded[..., 3] <= full[..., 3]).all()
    assert (full[..., 3] - bounded[..., 3])[~complete].max() > 0.1, "the rays stop: the rest is lost"
    print(f"MaximumStepsPerRay {bound}: {steps} cell steps of {cells.sum()}, "
          f"{scene.mapper.GetLastNumberOfTruncatedRays()} rays truncated, {(cells > bound).sum()} "
          f"with more than {bound} cells")
    scene.mapper.SetMaximumStepsPerRay(10000)
    assert np.array_equal(scene.render(), full) and scene.mapper.GetLastNumberOfTruncatedRays() == 0
    assert not observed.texts()


def test_cpu_step_bound_counts_the_rays_it_stops():
    """The rays counted as truncated are those the bound stopped: those with
    more cells than it (on the GPU path, 3,592 of them here)."""
    bound = 3
    scene = on_cpu(mesh_scene("hexa"))
    ObservedWarnings(scene.mapper)  # the bound's warning observed, not printed
    scene.mapper.SetMaximumStepsPerRay(bound)
    scene.render()
    _, cells = reference_at(scene, WIDTH, HEIGHT)
    assert scene.mapper.GetLastNumberOfTruncatedRays() == (cells > bound).sum()


def test_cpu_path_prints_its_step_bound_warning():
    """Without an observer, the step bound's warning is printed, from the
    mapper, on the CPU path as on the GPU path (its own vtkWarningMacro)."""
    scene = on_cpu(mesh_scene("hexa"))
    scene.mapper.SetMaximumStepsPerRay(3)
    with printed_messages() as printed:
        scene.render()
    assert scene.mapper.GetLastNumberOfTruncatedRays() > 0
    assert [sender for kind, sender, text in printed if "MaximumStepsPerRay (3)" in text] == [
        "vtkHexahedralRayCastMapper"], printed


def window_rgb(scene):
    from hexraycast.numpy_support import window_to_rgb
    return window_to_rgb(scene.window).astype(np.float64)


def test_cpu_window_shows_the_capture_over_the_scene():
    scene = on_cpu(mesh_scene("bluntfin"))
    cpu = scene.render()
    expected = np.clip(cpu[..., :3], 0.0, 1.0) * 255.0  # black background
    assert np.abs(window_rgb(scene) - expected).max() <= 1.0, "each pixel shows its own ray"


@pytest.mark.parametrize("mode", ["cpu", "gpu"])
def test_window_stretches_a_coarse_image(mode):
    scene = forced(mesh_scene("bluntfin"), mode)
    full = np.clip(scene.render()[..., :3], 0.0, 1.0) * 255.0
    scene.mapper.SetImageSampleDistance(2.0)
    scene.render()
    shown = window_rgb(scene)
    covered = full.max(axis=2) > 8.0
    assert covered.mean() > 0.05
    # Bilinear between rays two pixels apart: close to the full image where
    # the field is smooth, and never brighter than the brightest ray near it.
    assert np.median(np.abs(shown - full).max(axis=2)[covered]) <= 8.0
    assert shown.max() <= full.max() + 1.0


def gpu_with_and_without_skip(scene, frames=2):
    """The GPU path's capture with invisible cells skipped (the last of
    `frames` frames, each of which must skip) and with every cell integrated."""
    scene.mapper.SetRequestedRenderModeToGPU()
    scene.mapper.SkipInvisibleCellsOn()
    for _ in range(frames):
        skipped = scene.render()
        assert scene.mapper.GetLastNumberOfInvisibleCells() > 0
    scene.mapper.SkipInvisibleCellsOff()
    full = scene.render()
    assert scene.mapper.GetLastNumberOfInvisibleCells() == 0
    scene.mapper.SkipInvisibleCellsOn()
    return skipped, full


@pytest.mark.parametrize("name,fraction", [("bluntfin", 0.25), ("comb", 0.5)])
def test_gpu_crosses_invisible_cells_without_integrating(name, fraction):
    """The GPU path's composite frames: the invisible cells classified (as the
    CPU path classifies them), the image the same as with every cell
    integrated (same precision, same arithmetic on the cells it does
    integrate), and the CPU path's exact one within the GPU's float32 bound."""
    scene = thresholded(mesh_scene(name), fraction)
    scene.mapper.SetRequestedRenderModeToCPU()
    cpu = scene.render()
    gpu, full = gpu_with_and_without_skip(scene)
    assert np.abs(gpu - full).max() == 0.0
    scene.render()
    invisible = scene.mapper.GetLastNumberOfInvisibleCells()
    ranges = vtk_to_numpy(scene.grid.GetPointData().GetScalars())
    assert 0 < invisible < scene.mapper.GetMesh().GetNumberOfCells()
    check_against_reference(scene, gpu, f"{name} GPU with invisible cells")
    assert (cpu[..., 3] > 0.01).mean() > 0.02, "something visible"
    # A transfer function change classifies again: with opacity everywhere, none.
    scene.volume.GetProperty().GetScalarOpacity().AddPoint(ranges.min(), 0.1)
    scene.render()
    assert scene.mapper.GetLastNumberOfInvisibleCells() == 0


@pytest.mark.parametrize("mode", [MAPPER.ISOSURFACE_BLEND, MAPPER.COMPOSITE_ISOSURFACE_BLEND],
                         ids=["alone", "in-volume"])
def test_gpu_invisible_cells_with_iso_surfaces_keep_every_crossing(mode):
    """The GLSL twin of PassSegment: with iso-surfaces, the GPU walk carries
    the surface track through the cells it skips, and the image is the one
    with every cell integrated (the combustor, whose fields jump at faces)."""
    scene = iso_scene()
    scene.mapper.SetBlendMode(mode)
    skipped, full = gpu_with_and_without_skip(scene)
    assert (full[..., 3] > 0.01).mean() > 0.02, "the surfaces are in view"
    assert np.abs(skipped - full).max() == 0.0
