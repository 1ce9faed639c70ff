"""The field models (SetFieldModel): the fitted field, and VTK's own
isoparametric interpolation (Documentation/FieldModels.md).

VTK interpolates trilinearly in a cell's parametric coordinates; the fitted
field equals that only in parallelepipeds, affine wedges and tetrahedra. In
the isoparametric model the field along the ray is held by cubics within
FieldTolerance of VTK's. The tests check it against VTK's interpolation
(vtkUnstructuredGrid.FindCell's weights, as vtkProbeFilter interpolates)
at the extremes the projections find and along whole rays, against a
brute-force integral of VTK's field, and that nothing changes where the
two models agree.
"""

import os

import numpy as np
import pytest

import hexraycast
from hexraycast import scenes
import shared_data
from hexraycast.numpy_support import image_to_rgba
from vtkmodules.vtkCommonDataModel import vtkImageData

COLOR_NODES = [(0.0, (0.1, 0.2, 0.9)), (0.5, (0.9, 0.9, 0.2)), (1.0, (0.8, 0.1, 0.1))]
OPACITY_NODES = [(0.0, 0.05), (0.4, 0.6), (1.0, 0.3)]
UNIT_DISTANCE = 0.5


def jittered(jitter, n=8, mixed=False):
    source = hexraycast.vtkHexahedralLatticeSource()
    source.SetDimensions(n, n, n)
    source.SetJitter(jitter)
    source.SetMixedCells(mixed)
    source.SetRotationZ(20.0)
    source.Update()
    return source.GetOutput()


def volume_for(grid):
    low, high = grid.GetPointData().GetScalars().GetRange()
    at = lambda x: low + x * (high - low)  # noqa: E731
    return scenes.volume_from_nodes([(at(x), c) for x, c in COLOR_NODES],
                                    [(at(x), a) for x, a in OPACITY_NODES], UNIT_DISTANCE)


def vtk_interpolation(grid, point):
    """VTK's interpolation at a point (shared_data.vtk_interpolation, as
    vtkProbeFilter takes it), None outside the mesh; and whether the point
    is inside the cell found (no negative weight: VTK's cells also take
    points up to 1e-3 of their parametric size outside them, and then
    extrapolate)."""
    value, cell, weights = shared_data.vtk_interpolation(grid, point)
    if cell < 0:
        return None, False
    return value, min(weights) >= 0.0


def vtk_value(grid, point):
    value, _ = vtk_interpolation(grid, point)
    assert value is not None
    return value


def random_rays(grid, count, seed):
    rng = np.random.default_rng(seed)
    b = np.array(grid.GetBounds()).reshape(3, 2)
    length = 2.0 * np.linalg.norm(b[:, 1] - b[:, 0])
    for _ in range(count):
        target = b[:, 0] + rng.random(3) * (b[:, 1] - b[:, 0])
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        yield target - 0.5 * length * direction, direction, length


def mapper_for(grid, model, double=True):
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    mapper.SetUseDoublePrecision(double)
    mapper.SetFieldModel(model)
    mapper.SetEarlyTerminationOpacity(1.0)
    return mapper


def test_cells_that_need_it_are_flagged_at_packing():
    """Parallelepipeds, affine wedges and tetrahedra are exact in the fitted
    model; twisted hexahedra and every pyramid are not."""
    counts = {}
    for label, grid in (("plain", jittered(0.0)), ("twisted", jittered(0.25)),
                        ("mixed", jittered(0.0, mixed=True))):
        mesh = hexraycast.vtkHexahedralMesh()
        mesh.Update(grid, grid.GetPointData().GetScalars(), 0, False)
        counts[label] = (mesh.GetNumberOfIsoparametricCells(), mesh.GetNumberOfCells())
    assert counts["plain"][0] == 0
    assert counts["twisted"][0] == counts["twisted"][1]
    mixed = jittered(0.0, mixed=True)
    from vtkmodules.vtkCommonDataModel import VTK_PYRAMID
    pyramids = sum(mixed.GetCellType(c) == VTK_PYRAMID for c in range(mixed.GetNumberOfCells()))
    assert counts["mixed"][0] == pyramids > 0


@pytest.mark.parametrize("mixed", [False, True], ids=["hexahedra", "mixed cells"])
@pytest.mark.parametrize("blend", ["MaximumIntensity", "MinimumIntensity"])
def test_projected_extreme_is_vtk_interpolation_there(blend, mixed):
    """The projection's value is VTK's interpolation at the point it is
    found (within the field tolerance, 1e-6 of the range, and VTK's own
    Newton, which stops at a parametric step of 1e-3 and so is within about
    1e-6 there), and no dense sample of VTK's field along the ray, at points
    VTK places inside a cell, beats it by more than the sampling misses
    (slope times half the step). The fitted field misses by up to 1e-2
    here."""
    grid = jittered(0.25, mixed=mixed)
    low, high = grid.GetPointData().GetScalars().GetRange()
    span = high - low
    volume = volume_for(grid)
    errors = {}
    for model in (0, 1):
        mapper = mapper_for(grid, model)
        getattr(mapper, "SetBlendModeTo" + blend)()
        sign = 1.0 if blend == "MaximumIntensity" else -1.0
        worst_there = worst_beaten = 0.0
        rgba = [0.0] * 4
        for origin, direction, length in random_rays(grid, 12, 3):
            mapper.IntegrateRay(volume, origin, direction, 0.0, length, rgba)
            if mapper.GetLastRayProjectedDistance() < 0:
                continue
            value = mapper.GetLastRayProjectedValue()
            at = origin + mapper.GetLastRayProjectedDistance() * direction
            worst_there = max(worst_there, abs(value - vtk_value(grid, at)))
            t = np.linspace(0.0, length, 4001)
            samples, valid = shared_data.probe(grid, origin + t[:, None] * direction)
            slope = np.abs(np.diff(samples[valid > 0])).max() / (t[1] - t[0])
            inside = [vtk_interpolation(grid, p) for p in origin + t[valid > 0][:, None] * direction]
            samples = np.array([v for v, unambiguous in inside if unambiguous])
            beaten = sign * (samples.max() if sign > 0 else samples.min()) - sign * value
            worst_beaten = max(worst_beaten, beaten - slope * 0.5 * (t[1] - t[0]))
        errors[model] = (worst_there / span, worst_beaten / span)
    print(blend, "mixed" if mixed else "hexahedra", errors)
    tolerance = mapper.GetFieldTolerance() + 1e-6
    assert errors[1][0] <= tolerance, errors
    assert errors[1][1] <= tolerance, errors
    assert errors[0][0] > 1e-4, "the fitted field is not VTK's in these cells"


@pytest.mark.parametrize("mixed", [False, True], ids=["hexahedra", "mixed cells"])
def test_isosurface_hits_lie_on_vtk_interpolation(mixed):
    """Iso-surfaces alone along random rays: where the ray meets the first
    surface, VTK's interpolation is the iso value, within the tolerance and
    VTK's own Newton (as above). The fitted field's surface lies elsewhere."""
    grid = jittered(0.25, mixed=mixed)
    low, high = grid.GetPointData().GetScalars().GetRange()
    span = high - low
    iso_value = low + 0.45 * span
    volume = volume_for(grid)
    volume.GetProperty().GetIsoSurfaceValues().SetValue(0, iso_value)
    worst = {}
    for model in (0, 1):
        mapper = mapper_for(grid, model)
        mapper.SetBlendModeToIsoSurface()
        worst[model], hits = 0.0, 0
        rgba = [0.0] * 4
        for origin, direction, length in random_rays(grid, 16, 7):
            mapper.IntegrateRay(volume, origin, direction, 0.0, length, rgba)
            t = mapper.GetLastRaySurfaceDistance()
            if t < 0:
                continue
            hits += 1
            worst[model] = max(worst[model], abs(vtk_value(grid, origin + t * direction) - iso_value) / span)
        assert hits >= 8, hits
    print("iso-surface hits, |VTK's field - value| / range:", worst)
    assert worst[1] <= mapper.GetFieldTolerance() + 1e-6, worst
    assert worst[0] > 1e-4, "the fitted field's surfaces are not VTK's"


def brute_force(grid, origin, direction, length, samples):
    """The emission-absorption integral of VTK's field (vtkProbeFilter) by
    the midpoint rule: first order in the step."""
    step = length / samples
    t = (np.arange(samples) + 0.5) * step
    f, valid = shared_data.probe(grid, origin + t[:, None] * direction)
    low, high = grid.GetPointData().GetScalars().GetRange()
    x = (f - low) / (high - low)
    color = np.stack([np.interp(x, [n for n, _ in COLOR_NODES], [c[i] for _, c in COLOR_NODES])
                      for i in range(3)], axis=1)
    sigma = np.interp(x, [n for n, _ in OPACITY_NODES], [a for _, a in OPACITY_NODES]) / UNIT_DISTANCE
    sigma = sigma * (valid > 0)
    absorbed = -np.expm1(-sigma * step)
    transmittance = np.exp(-(np.cumsum(sigma * step) - sigma * step))
    rgb = (transmittance * absorbed)[:, None] * color
    return np.array(list(rgb.sum(axis=0)) + [1.0 - np.exp(-(sigma * step).sum())])


def test_ground_truth_is_the_integral_of_vtk_interpolation():
    """Single rays through the twisted lattice: the adaptive ground truth of
    the isoparametric model against a brute-force integral of VTK's field at
    n and 4n samples. The brute force is first order, so the 4n result is
    within about a third of the two's difference of the integral: the
    ground truth lies within that difference of it, and the fitted model's
    ground truth, on most rays, does not."""
    grid = jittered(0.25)
    volume = volume_for(grid)
    iso, fitted = mapper_for(grid, 1), mapper_for(grid, 0)
    for mapper in (iso, fitted):
        mapper.SetIntegrationModeToAdaptive()
    fitted_outside = 0
    rays = list(random_rays(grid, 6, 5))
    for origin, direction, length in rays:
        coarse = brute_force(grid, origin, direction, length, 10000)
        fine = brute_force(grid, origin, direction, length, 40000)
        bound = np.abs(fine - coarse).max() + 1e-9
        results = {}
        for name, mapper in (("iso", iso), ("fitted", fitted)):
            rgba = [0.0] * 4
            mapper.IntegrateRay(volume, origin, direction, 0.0, length, rgba)
            results[name] = np.abs(np.array(rgba) - fine).max()
        print(f"brute-force bound {bound:.1e}: isoparametric {results['iso']:.1e}, fitted {results['fitted']:.1e}")
        assert results["iso"] <= bound, (results, bound)
        fitted_outside += results["fitted"] > bound
    assert fitted_outside >= len(rays) // 2


def test_cells_the_models_share_draw_the_same_image():
    """Where no cell is flagged (a turned plain lattice, hexa.vtk's
    parallelepipeds) the isoparametric model's image is the fitted one's,
    bit for bit."""
    for grid in (jittered(0.0), shared_data.load("hexa")):
        camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
        volume = scenes.data_volume(grid)
        images = []
        for model in (0, 1):
            image = vtkImageData()
            mapper_for(grid, model, double=False).RenderImage(volume, camera, 48, 40, image)
            images.append(image_to_rgba(image))
        assert (images[0][..., 3] > 0).mean() > 0.2
        assert np.array_equal(images[0], images[1])


def test_cells_within_half_the_tolerance_take_the_fitted_field():
    """A cell whose VTK interpolation is within half the field tolerance of
    its fitted field (vtkHexahedralMesh::GetCellModelDifferences, at 5^3
    parametric points) keeps the fitted cubic: where every cell is, the
    isoparametric image is the fitted one, bit for bit; where about half
    are, the image is nearer VTK's than the fitted one is."""
    grid = jittered(0.05)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    volume = volume_for(grid)
    mesh = mapper_for(grid, 1).UpdateMesh()
    low, high = mesh.GetScalarRange()
    cells = mesh.GetNumberOfCells()
    assert mesh.GetNumberOfIsoparametricCells() == cells
    assert mesh.GetNumberOfCellsWhereModelsDiffer(0.0) == cells
    half = [f for f in 10.0 ** np.arange(-9.0, -1.0, 0.25)
            if 0.25 * cells < mesh.GetNumberOfCellsWhereModelsDiffer(0.5 * f * (high - low)) < 0.75 * cells]
    assert half, "a tolerance that keeps about half the cells"

    def render(model, tolerance=1e-6, exact=False):
        mapper = mapper_for(grid, model, double=True)
        mapper.SetFieldTolerance(tolerance)
        if exact:
            mapper.SetIntegrationModeToAdaptive()
        image = vtkImageData()
        mapper.RenderImage(volume, camera, 48, 40, image)
        return image_to_rgba(image).astype(np.float64)

    fitted, truth = render(0), render(1, exact=True)
    assert np.array_equal(render(1, tolerance=1e-2), fitted)
    some = render(1, tolerance=half[0])
    rmse = lambda a, b: np.sqrt(((a - b) ** 2).mean())  # noqa: E731
    print(f"tolerance {half[0]:.1e}: {mesh.GetNumberOfCellsWhereModelsDiffer(0.5 * half[0] * (high - low))} "
          f"of {cells} cells isoparametric; RMSE against VTK's {rmse(some, truth):.1e}, "
          f"fitted {rmse(fitted, truth):.1e}")
    assert not np.array_equal(some, fitted)
    assert rmse(some, truth) < rmse(fitted, truth)


def test_gauss_image_is_within_its_tolerance_of_the_ground_truth():
    """The mapper as created, but with the isoparametric model, on the
    twisted mixed lattice in single precision: its float image against the
    isoparametric ground truth (adaptive, double), at the level the fitted
    model's image has against its own ground truth (the 2-point rule and
    float storage), not at the 1e-4 between the two models."""
    grid = jittered(0.25, mixed=True)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    volume = volume_for(grid)
    images = {}
    for model in (0, 1):
        for exact in (False, True):
            mapper = mapper_for(grid, model, double=exact)
            mapper.SetNumberOfGaussPoints(2)
            if exact:
                mapper.SetIntegrationModeToAdaptive()
            image = vtkImageData()
            mapper.RenderImage(volume, camera, 48, 40, image)
            images[model, exact] = image_to_rgba(image).astype(np.float64)
    rmse = lambda a, b: np.sqrt(((a - b) ** 2).mean())  # noqa: E731
    models = rmse(images[0, True], images[1, True])
    fitted = rmse(images[0, False], images[0, True])
    iso = rmse(images[1, False], images[1, True])
    print(f"RGBA RMSE: fitted against its truth {fitted:.1e}, isoparametric against its truth "
          f"{iso:.1e}, between the truths {models:.1e}")
    assert models > 10 * fitted, "the models differ by more than the integration errs"
    assert iso <= 2 * fitted + 1e-7


@pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs an X server (Xvfb)")
@pytest.mark.parametrize("double", [False, True])
def test_gpu_path_isoparametric_rays_over_the_loop_budget_go_on(double):
    """On a twisted 12^3 lattice of mixed cells Newton's method in every cell
    of a ray spends llvmpipe's loop budget (65,535 iterations an invocation):
    there the shader's count of a ray's iterations (8 for each of the
    isoparametric field's) stops a ray as it comes to a cell, or inside one,
    whose part is then dropped, and the next pass goes on from that cell.
    No ray may stop, and the GPU path's image is the CPU path's within the
    float32 bound (the 5^3 lattice of the test below has no ray that long).
    At 9db2005, which counted each iteration once and stopped a ray inside a
    cell, 296 rays were reported truncated here in single precision."""
    from paths import assert_within_float32_bound, gpu_and_cpu_images

    grid = jittered(0.25, n=12, mixed=True)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)

    def configure(mapper):
        mapper.SetUseDoublePrecision(double)
        mapper.SetFieldModel(1)
        mapper.SetNumberOfGaussPoints(2)
        mapper.SetEarlyTerminationOpacity(1.0)
    gpu_image, cpu_image, cells, gpu = gpu_and_cpu_images(grid, volume_for(grid), camera, 48, 40, configure)
    print(f"{'fp64' if double else 'fp32'}: {gpu.GetLastNumberOfPasses()} passes, "
          f"{gpu.GetLastNumberOfTruncatedRays()} truncated")
    assert gpu.GetLastNumberOfTruncatedRays() == 0
    assert_within_float32_bound(gpu_image, cpu_image, cells, "twisted 12^3 mixed lattice", 0.2)


@pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs an X server (Xvfb)")
@pytest.mark.parametrize("blend, double, mixed", [("composite", False, False), ("composite", True, False),
                                                  ("isosurface", False, False), ("maximum", True, False),
                                                  ("composite", False, True), ("composite", True, True)])
def test_gpu_path_draws_the_isoparametric_field(blend, double, mixed):
    """The GPU twin (vtkHexahedralIsoparametric.glsl) against the CPU path,
    both forced, on the twisted lattice of hexahedra, and of mixed cells
    (near a wedge's collapsed edge or a pyramid's apex, where Newton's
    method converges slowly): within test_gpu_mapper.py's float32 bound
    (paths.py), while each path's isoparametric image differs from its
    fitted one by far more, so that the test fails if the GPU path draws
    the fitted field. 5^3 cells, up to 12 on a ray: on llvmpipe a ray
    through many more isoparametric cells reaches its loop budget and stops,
    reported as truncated."""
    from paths import assert_within_float32_bound, gpu_and_cpu_images

    grid = jittered(0.25, n=5, mixed=mixed)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    volume = volume_for(grid)
    if blend == "isosurface":
        low, high = grid.GetPointData().GetScalars().GetRange()
        volume.GetProperty().GetIsoSurfaceValues().SetValue(0, 0.5 * (low + high))
    images = {}
    for model in (0, 1):
        def configure(mapper):
            mapper.SetUseDoublePrecision(double)
            mapper.SetFieldModel(model)
            mapper.SetNumberOfGaussPoints(2)
            mapper.SetEarlyTerminationOpacity(1.0)
            {"composite": mapper.SetBlendModeToComposite, "isosurface": mapper.SetBlendModeToIsoSurface,
             "maximum": mapper.SetBlendModeToMaximumIntensity}[blend]()
        gpu_image, cpu_image, cells, gpu = gpu_and_cpu_images(grid, volume, camera, 48, 40, configure)
        assert gpu.GetLastNumberOfTruncatedRays() == 0
        images[model] = gpu_image, cpu_image
    gpu_image, cpu_image = images[1]
    assert_within_float32_bound(gpu_image, cpu_image, cells,
                                f"isoparametric {blend}{', mixed' if mixed else ''}", 0.2)
    for path in (0, 1):
        apart = np.abs(images[1][path] - images[0][path]).max()
        assert apart > 1e-3, ("the models draw alike", path, apart)
