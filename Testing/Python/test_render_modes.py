"""vtkHexahedralRayCastMapper's two paths, chosen by its render mode.

- Default takes the CPU path on a software rasterizer (this machine's
  llvmpipe) and says so in GetLastUsedRenderMode.
- The CPU path casts the rays of vtkHexahedralReferenceMapper::RenderImage
  through the same C++ walker and integrator, so its float capture equals
  RenderImage's double image up to float32 storage: 2^-24 per value at most,
  on every pixel (values are at most 1).
- Forced GPU against forced CPU: the GPU's float32 bound of test_gpu_mapper
  (64 u (1 + cells), 0.5 % of the pixels allowed other paths along
  silhouettes), with opaque geometry, the camera inside and a moved volume.
- Level of detail: a larger image sample distance casts fewer rays; an
  interactive frame (the window's desired update rate) adjusts it; a still
  frame is full resolution and equals the full image.
- Invisible cells: crossed without integrating, counted, and the image is
  the same as with every cell integrated; classified again on a transfer
  function change, never on a camera change.
"""

import os

import numpy as np
import pytest

import hexraycast
from hexraycast import scenes
from hexraycast.numpy_support import image_to_rgba
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkCommand
from vtkmodules.vtkCommonDataModel import vtkImageData
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401

from test_gpu_mapper import (HEIGHT, WIDTH, camera_inside_scene, check_against_reference, mesh_scene,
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
    scene.mapper.SetRequestedRenderModeToCPU()
    cpu = scene.render()
    return gpu, cpu


@pytest.mark.parametrize("name", ["hexa", "bluntfin", "comb", "can"])
def test_forced_paths_agree_on_shared_meshes(name):
    scene = mesh_scene(name)
    gpu, cpu = gpu_and_cpu(scene)
    # The CPU capture is the reference (test above): the GPU's bound against it.
    check_against_reference(scene, gpu, f"{name} GPU against CPU")
    assert np.abs(cpu - image_to_rgba(reference_image(scene))).max() <= FLOAT_STORAGE


@pytest.mark.parametrize("make", [moved_volume_scene, camera_inside_scene], ids=["moved", "inside"])
def test_forced_paths_agree_moved_and_inside(make):
    scene = make()
    gpu, cpu = gpu_and_cpu(scene)
    check_against_reference(scene, gpu, make.__name__)
    assert np.abs(cpu - image_to_rgba(reference_image(scene))).max() <= FLOAT_STORAGE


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


def test_bad_input_gets_the_same_error_on_both_paths():
    """A field-data array (one value for the whole data set, VTK's
    USE_FIELD_DATA) cannot colour a volume."""
    from vtkmodules.vtkRenderingCore import VTK_SCALAR_MODE_USE_FIELD_DATA

    scene = mesh_scene("hexa")
    time = numpy_to_vtk(np.array([1.0]), deep=True)
    time.SetName("time")
    scene.grid.GetFieldData().AddArray(time)
    scene.mapper.SetScalarMode(VTK_SCALAR_MODE_USE_FIELD_DATA)
    scene.mapper.SelectScalarArray("time")
    # The mapper's mesh then reports that it has no scalars: observed too, so
    # that its expected error is not printed (a test's printed error fails it).
    mesh_tag = scene.mapper.GetMesh().AddObserver(vtkCommand.ErrorEvent, lambda obj, event: None)
    messages = {}
    for mode in (MAPPER.GPURenderMode, MAPPER.CPURenderMode):
        errors = []
        tag = scene.mapper.AddObserver(
            vtkCommand.ErrorEvent, lambda obj, event, data=None: errors.append(1))
        scene.mapper.SetRequestedRenderMode(mode)
        scene.window.Render()
        scene.mapper.RemoveObserver(tag)
        messages[mode] = len(errors)
    scene.mapper.GetMesh().RemoveObserver(mesh_tag)
    assert messages[MAPPER.GPURenderMode] == messages[MAPPER.CPURenderMode] == 1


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
