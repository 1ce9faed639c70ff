#!/usr/bin/env python3
"""The seed's iso-surface experiment on real data: hydrogen.vti subsampled to
a coarse grid of voxels, iso-surfaces through its saddles, rendered from the
exact roots by this mapper and compared with vtkContourFilter on the same
grid (marching cubes) and on its tetrahedralisation.

    /usr/bin/python3 Utilities/Benchmarks/HydrogenIsoSurfaces.py \\
        [--rate 4] [--size 512] [--output Documentation/IsoSurfaces]

Needs an X display (or Xvfb). The exact surface is {f = v} of the grid's
trilinear field f. Each method's surface is measured by its distance from
it: points on the surface (for the polygonal ones the triangles' vertices,
centroids and three random points per triangle; for the ray caster every
pixel's first hit) are projected onto {f = v} by Newton's method along the
gradient, and the distance travelled is reported in units of the coarse
voxel's edge. The iso values are chosen where the grid's faces are most
ambiguous for marching cubes: faces whose corners alternate above and below
the value, where the surface's topology is decided by the face's saddle.
"""

import argparse
import os
import platform
import subprocess
import sys

import numpy as np

import hexraycast
from hexraycast import scenes
from hexraycast.numpy_support import image_to_rgba, window_to_rgb, write_png
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
from vtkmodules.vtkFiltersCore import (vtkAppendFilter, vtkContourFilter,
                                       vtkPolyDataConnectivityFilter, vtkTriangleFilter)
from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter
from vtkmodules.vtkImagingCore import vtkExtractVOI
from vtkmodules.vtkIOXML import vtkXMLImageDataReader
from vtkmodules.vtkRenderingCore import (vtkActor, vtkColorTransferFunction, vtkPolyDataMapper,
                                         vtkVolume, vtkVolumeProperty)
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Testing", "Python"))
import shared_data  # noqa: E402  (the sample meshes, with the tests)


def coarse_grid(rate, data_dir=None):
    """hydrogen.vti's probability density, every `rate`-th point: an image."""
    reader = vtkXMLImageDataReader()
    reader.SetFileName(os.path.join(data_dir or shared_data.data_folder(), "hydrogen.vti"))
    reader.Update()
    reader.GetOutput().GetPointData().SetActiveScalars("probability_density")
    voi = vtkExtractVOI()
    voi.SetInputConnection(reader.GetOutputPort())
    voi.SetVOI(reader.GetOutput().GetExtent())
    voi.SetSampleRate(rate, rate, rate)
    voi.Update()
    image = voi.GetOutput()
    image.GetPointData().SetActiveScalars("probability_density")
    return image


def values_cube(image):
    nx, ny, nz = image.GetDimensions()
    f = vtk_to_numpy(image.GetPointData().GetScalars()).astype(np.float64)
    return f.reshape(nz, ny, nx).transpose(2, 1, 0)  # f[i, j, k]


def ambiguous_faces(f, v):
    """Faces whose corners alternate above and below v (marching cubes'
    ambiguous case), over the three face orientations."""
    g = f > v
    count = 0
    for axis in range(3):
        a = np.moveaxis(g, axis, 0)  # faces normal to `axis`: the other two vary
        c00, c10 = a[:, :-1, :-1], a[:, 1:, :-1]
        c01, c11 = a[:, :-1, 1:], a[:, 1:, 1:]
        count += int(np.sum((c00 == c11) & (c10 == c01) & (c00 != c10)))
    return count


def saddle_values(f, count=2):
    """`count` iso values, well apart, with the most ambiguous faces."""
    positive = f[f > 0]
    candidates = np.geomspace(np.percentile(positive, 50), positive.max() * 0.5, 60)
    scores = [ambiguous_faces(f, v) for v in candidates]
    chosen = []
    for i in np.argsort(scores)[::-1]:
        if all(abs(np.log(candidates[i] / c)) > 0.7 for c in chosen):
            chosen.append(candidates[i])
        if len(chosen) == count:
            break
    return sorted(chosen), {float(c): s for c, s in zip(candidates, scores)}


class Trilinear:
    """The image's trilinear field and its gradient at world points."""

    def __init__(self, image):
        self.f = values_cube(image)
        self.origin = np.array(image.GetOrigin())
        self.spacing = np.array(image.GetSpacing())
        self.shape = np.array(self.f.shape)

    def locate(self, p):
        q = (p - self.origin) / self.spacing
        cell = np.clip(np.floor(q).astype(int), 0, self.shape - 2)
        return cell, q - cell

    def corners(self, cell):
        i, j, k = cell[:, 0], cell[:, 1], cell[:, 2]
        return {(a, b, c): self.f[i + a, j + b, k + c] for a in (0, 1) for b in (0, 1) for c in (0, 1)}

    def value_and_gradient(self, p):
        cell, local = self.locate(p)
        u, v, w = local.T
        c = self.corners(cell)
        value = np.zeros(len(p))
        gradient = np.zeros((len(p), 3))
        for (a, b, d), fc in c.items():
            wu, wv, ww = (u if a else 1 - u), (v if b else 1 - v), (w if d else 1 - w)
            su, sv, sw = (1 if a else -1), (1 if b else -1), (1 if d else -1)
            value += fc * wu * wv * ww
            gradient[:, 0] += fc * su * wv * ww
            gradient[:, 1] += fc * wu * sv * ww
            gradient[:, 2] += fc * wu * wv * sw
        return value, gradient / self.spacing


def distance_to_surface(field, points, value, iterations=60):
    """How far each point is from {f = value}: Newton's method along the
    gradient, each step at most a quarter voxel so that it reaches the near
    side of the surface; world units, NaN where it does not converge."""
    p = points.copy()
    longest = 0.25 * field.spacing.min()
    for _ in range(iterations):
        f, g = field.value_and_gradient(p)
        g2 = np.sum(g * g, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = -((f - value) / g2)[:, None] * g
        length = np.linalg.norm(step, axis=1)
        scale = np.where(length > longest, longest / np.maximum(length, 1e-300), 1.0)
        p = p + np.nan_to_num(step * scale[:, None])
    f, _ = field.value_and_gradient(p)
    d = np.linalg.norm(p - points, axis=1)
    d[np.abs(f - value) > 1e-9 * abs(value)] = np.nan
    return d


def surface_samples(polydata, rng):
    """Vertices, centroids and three random points of every triangle."""
    triangles = vtkTriangleFilter()
    triangles.SetInputData(polydata)
    triangles.Update()
    mesh = triangles.GetOutput()
    points = vtk_to_numpy(mesh.GetPoints().GetData()).astype(np.float64)
    connectivity = vtk_to_numpy(mesh.GetPolys().GetConnectivityArray()).reshape(-1, 3)
    corners = points[connectivity]
    weights = rng.dirichlet((1.0, 1.0, 1.0), size=(len(connectivity), 3))
    random_points = np.einsum("tsk,tkd->tsd", weights, corners).reshape(-1, 3)
    return np.vstack([points, corners.mean(axis=1), random_points])


def contour(dataset, value):
    c = vtkContourFilter()
    c.SetInputData(dataset)
    c.SetValue(0, value)
    c.ComputeNormalsOn()
    c.Update()
    return c.GetOutput()


def components(polydata):
    connectivity = vtkPolyDataConnectivityFilter()
    connectivity.SetInputData(polydata)
    connectivity.SetExtractionModeToAllRegions()
    connectivity.Update()
    return connectivity.GetNumberOfExtractedRegions()


def colors(values, range_):
    ctf = vtkColorTransferFunction()
    ctf.AddRGBPoint(range_[0], 0.23, 0.30, 0.75)
    ctf.AddRGBPoint(0.5 * (range_[0] + range_[1]), 0.87, 0.87, 0.87)
    ctf.AddRGBPoint(range_[1], 0.71, 0.02, 0.15)
    return ctf


def ray_cast_image(grid, values, ctf, camera, size, double=False, smooth=False):
    """This mapper's surfaces alone, opaque, lit with the exact gradient or
    (`smooth`) with the interpolated point gradients; the float capture and
    first hits."""
    prop = vtkVolumeProperty()
    prop.SetColor(ctf)
    opaque = vtkPiecewiseFunction()
    opaque.AddPoint(0.0, 1.0)
    opaque.AddPoint(1.0, 1.0)
    prop.SetScalarOpacity(opaque)
    prop.ShadeOn()
    for i, v in enumerate(values):
        prop.GetIsoSurfaceValues().SetValue(i, v)
    volume = vtkVolume()
    volume.SetProperty(prop)
    mapper = hexraycast.vtkHexahedralRayCastMapper()
    mapper.SetInputData(grid)
    mapper.SetBlendModeToIsoSurface()
    mapper.SetUseDoublePrecision(double)
    mapper.SetSurfaceNormalMode(mapper.SMOOTH_NORMALS if smooth else mapper.EXACT_NORMALS)
    mapper.CaptureFloatImageOn()
    volume.SetMapper(mapper)
    window, renderer = shared_data.shared_offscreen_window(size, size)
    renderer.RemoveAllViewProps()
    renderer.SetBackground(0.0, 0.0, 0.0)
    renderer.AddVolume(volume)
    renderer.SetActiveCamera(camera)
    window.Render()
    image = mapper.GetFloatImage()
    rgba = image_to_rgba(image)
    depth = vtk_to_numpy(image.GetPointData().GetArray("SurfaceDepth")).astype(np.float64)
    return rgba, depth


def hit_points(camera, depth, size):
    """World points of the pixels' first hits (depth >= 0)."""
    from vtkmodules.vtkCommonMath import vtkMatrix4x4

    matrix = camera.GetCompositeProjectionTransformMatrix(1.0, -1.0, 1.0)
    inverse = vtkMatrix4x4()
    vtkMatrix4x4.Invert(matrix, inverse)
    m = np.array([[inverse.GetElement(i, j) for j in range(4)] for i in range(4)])
    y, x = np.divmod(np.arange(size * size), size)
    ndc = np.c_[2.0 * (x + 0.5) / size - 1.0, 2.0 * (y + 0.5) / size - 1.0]

    def unproject(z):
        h = np.c_[ndc, np.full(len(ndc), z), np.ones(len(ndc))] @ m.T
        return h[:, :3] / h[:, 3:]

    near, far = unproject(-1.0), unproject(1.0)
    direction = far - near
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    hit = depth >= 0
    return near[hit] + depth[hit][:, None] * direction[hit]


def polygon_image(surfaces, ctf, camera, size):
    """vtkPolyDataMapper's image of the triangle surfaces, lit like the ray caster's."""
    window, renderer = shared_data.shared_offscreen_window(size, size)
    renderer.RemoveAllViewProps()
    renderer.SetBackground(0.0, 0.0, 0.0)
    for polydata in surfaces:
        mapper = vtkPolyDataMapper()
        mapper.SetInputData(polydata)
        mapper.SetLookupTable(ctf)
        mapper.SetScalarModeToUsePointData()
        mapper.ScalarVisibilityOn()
        mapper.UseLookupTableScalarRangeOn()
        actor = vtkActor()
        actor.SetMapper(mapper)
        p = actor.GetProperty()
        p.SetAmbient(0.1)
        p.SetDiffuse(0.7)
        p.SetSpecular(0.2)
        p.SetSpecularPower(10.0)
        renderer.AddActor(actor)
    renderer.SetActiveCamera(camera)
    window.Render()
    rgb = window_to_rgb(window) / 255.0
    renderer.RemoveAllViewProps()
    return np.concatenate([rgb, np.ones((size, size, 1))], axis=2)


def statistics(distances, voxel):
    d = distances[np.isfinite(distances)] / voxel
    return {"points": int(d.size), "max": float(d.max()), "rms": float(np.sqrt(np.mean(d * d))),
            "p99": float(np.percentile(d, 99)), "unprojected": int(np.sum(~np.isfinite(distances)))}


def run(rate=4, size=512, data_dir=None, seed=1):
    """Every measurement of the experiment, and the three images."""
    rng = np.random.default_rng(seed)
    image = coarse_grid(rate, data_dir)
    f = values_cube(image)
    values, scores = saddle_values(f)
    field = Trilinear(image)
    voxel = float(image.GetSpacing()[0])
    append = vtkAppendFilter()
    append.AddInputData(image)
    append.Update()
    voxels = append.GetOutput()
    tetra = vtkDataSetTriangleFilter()
    tetra.SetInputData(image)
    tetra.Update()
    tets = tetra.GetOutput()
    ctf = colors(values, (values[0], values[-1]))
    camera = scenes.make_camera(image.GetBounds(), 30.0, 20.0, 1.3)

    results = {"values": values, "ambiguous": [ambiguous_faces(f, v) for v in values],
               "dimensions": image.GetDimensions(), "cells": voxels.GetNumberOfCells(),
               "tetrahedra": tets.GetNumberOfCells(), "voxel": voxel, "rate": rate, "methods": {}}
    surfaces = {"marching cubes": [contour(image, v) for v in values],
                "tetrahedra": [contour(tets, v) for v in values]}
    for name, polys in surfaces.items():
        per_value = []
        for v, poly in zip(values, polys):
            s = statistics(distance_to_surface(field, surface_samples(poly, rng), v), voxel)
            s["triangles"] = poly.GetNumberOfCells()
            s["components"] = components(poly)
            per_value.append(s)
        results["methods"][name] = per_value
    images = {"this mapper": None}
    for double in (False, True):
        rgba, depth = ray_cast_image(voxels, values, ctf, camera, size, double)
        points = hit_points(camera, depth, size)
        d = np.fmin.reduce([distance_to_surface(field, points, v) for v in values])
        results["methods"]["this mapper, " + ("fp64" if double else "fp32")] = [statistics(d, voxel)]
        if not double:
            images["this mapper"] = rgba
    images["this mapper, smooth normals"] = ray_cast_image(voxels, values, ctf, camera, size, smooth=True)[0]
    images["marching cubes"] = polygon_image(surfaces["marching cubes"], ctf, camera, size)
    images["tetrahedra"] = polygon_image(surfaces["tetrahedra"], ctf, camera, size)
    return results, images


def write_report(results, images, output):
    os.makedirs(output, exist_ok=True)
    side = np.concatenate([images["this mapper"], images["this mapper, smooth normals"],
                           images["marching cubes"], images["tetrahedra"]], axis=1)
    write_png(side, os.path.join(output, "hydrogen-side-by-side.png"))
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=os.path.dirname(os.path.abspath(__file__))).stdout.strip()
    from vtkmodules.vtkCommonCore import vtkVersion

    lines = [
        "# Iso-surfaces of hydrogen.vti on a coarse grid: exact roots against marching cubes",
        "",
        f"Made by `Utilities/Benchmarks/HydrogenIsoSurfaces.py --rate {results['rate']}` "
        f"(commit {commit}, VTK {vtkVersion.GetVTKVersion()}, {platform.node()}, Mesa llvmpipe).",
        "",
        f"`hydrogen.vti` (63^3) taken every {results['rate']}th point: a "
        f"{'x'.join(map(str, results['dimensions']))} grid, {results['cells']} voxels "
        f"({results['tetrahedra']} tetrahedra after `vtkDataSetTriangleFilter`). Iso values "
        + ", ".join(f"{v:.4g}" for v in results["values"])
        + " (" + ", ".join(f"{a} ambiguous faces" for a in results["ambiguous"]) + "), chosen where the "
        "grid's faces are most ambiguous: their corners alternate above and below the value, so the "
        "surface's topology there is decided by the face's saddle.",
        "",
        "![this mapper, with smooth normals, marching cubes, tetrahedra](hydrogen-side-by-side.png)",
        "",
        "From the left: this mapper (surfaces alone, opaque, from the exact roots of the trilinear "
        "field) lit with the field's exact gradient; the same surfaces lit with smooth normals "
        "(`SetSurfaceNormalModeToSmooth`: the point gradients interpolated at each hit); "
        "`vtkContourFilter` on the grid (marching cubes); `vtkContourFilter` on the "
        "tetrahedralised grid. Same camera, colours and lighting. The exact gradient of the "
        "trilinear field jumps across the voxels' faces, so the cells show; the smooth normals and "
        "the polygonal surfaces' normals, interpolated between their vertices, "
        "which hides that. The tetrahedra's surfaces are dented where the subdivision's diagonals "
        "cut the curved surface.",
        "",
        "## Distance from the exact trilinear surface, in voxel edges",
        "",
        "Points on each surface are projected onto {f = v} of the grid's trilinear field by Newton's "
        "method along the gradient; the table gives the distance they travel.",
        "",
        "| method | value | points | max | RMS | 99th percentile | triangles | components |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, per_value in results["methods"].items():
        for i, s in enumerate(per_value):
            value = f"{results['values'][i]:.4g}" if len(per_value) > 1 else "both"
            lines.append(f"| {name} | {value} | {s['points']} | {s['max']:.2e} | {s['rms']:.2e} | "
                         f"{s['p99']:.2e} | {s.get('triangles', '')} | {s.get('components', '')} |")
    lines += [
        "",
        "The ray caster's points are its pixels' first hits; their distance is the rounding of the "
        "roots (and of the ray), not a property of the method. The polygonal surfaces' vertices lie "
        "on the grid's edges, where trilinear interpolation is linear, so they are exact; between "
        "them each triangle cuts across the curved trilinear surface, and where a face is ambiguous "
        "the triangulation may join or split the surface differently from the trilinear field (the "
        "components column).",
        "",
    ]
    with open(os.path.join(output, "hydrogen.md"), "w") as out:
        out.write("\n".join(lines))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rate", type=int, default=4)
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--output", default=os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "..", "Documentation", "IsoSurfaces"))
    args = parser.parse_args()
    results, images = run(args.rate, args.size)
    write_report(results, images, os.path.normpath(args.output))
    for name, per_value in results["methods"].items():
        for s in per_value:
            print(f"{name}: max {s['max']:.2e} voxels, RMS {s['rms']:.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
