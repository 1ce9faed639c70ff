"""The GPU path against the CPU path for the Python tests: both forced on one
scene, their float images compared within the float32 bound of
test_gpu_mapper.py."""

import numpy as np

import hexraycast
from hexraycast import scenes
import shared_data
from hexraycast.numpy_support import image_to_rgba
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkImageData


def gpu_and_cpu_images(grid, volume, camera, width, height, configure=lambda mapper: None):
    """The GPU path's float capture (drawn in the shared window) and the CPU
    reference's image of `grid`, each mapper set up by `configure`; with the
    cells each CPU ray visited and the GPU mapper."""
    gpu = hexraycast.vtkHexahedralRayCastMapper()
    gpu.SetRequestedRenderModeToGPU()
    cpu = hexraycast.vtkHexahedralReferenceMapper()
    for mapper in (gpu, cpu):
        mapper.SetInputData(grid)
        configure(mapper)
    gpu.CaptureFloatImageOn()
    volume.SetMapper(gpu)
    shared_data.render_volume(volume, camera, width, height)
    assert gpu.GetLastUsedRenderMode() == gpu.GPURenderMode
    gpu_image = image_to_rgba(gpu.GetFloatImage()).astype(np.float64)
    image = vtkImageData()
    cpu.RenderImage(volume, camera, width, height, image)
    cpu_image = image_to_rgba(image).astype(np.float64)
    cells = vtk_to_numpy(image.GetPointData().GetArray("Cells")).reshape(height, width)
    return gpu_image, cpu_image, cells, gpu


def assert_within_float32_bound(gpu_image, cpu_image, cells, name, covered_at_least):
    """64 roundings of 2^-24 per cell on the ray (test_gpu_mapper.py's bound);
    rays grazing a silhouette may see a sliver more or less of a boundary
    cell in float32: at most 0.5 % of the covered pixels over it."""
    covered = (cpu_image[..., 3] > 0) | (gpu_image[..., 3] > 0)
    assert covered.mean() > covered_at_least, "the mesh is in view"
    error = np.abs(gpu_image - cpu_image).max(axis=2)
    over = error > 64 * 2.0 ** -24 * (1.0 + cells)
    assert over.sum() <= 0.005 * covered.sum(), (over.sum(), error.max())
    print(f"{name}: max |GPU - CPU| {error.max():.2e}, {over.sum()} pixels over")
