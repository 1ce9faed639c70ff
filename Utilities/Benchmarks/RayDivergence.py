#!/usr/bin/env python3
"""How unevenly neighbouring rays walk: the cells each pixel's ray crosses
(vtkHexahedralReferenceMapper::IntegrateRay, single precision, no early
termination) and what a SIMD group of W x H pixels that runs until its
longest ray ends would cost, against the sum of its rays' cells.

A GPU (and llvmpipe, which shades blocks of pixels in vector registers)
pays the group's longest walk for every lane; the CPU path pays each ray's
own. A ratio near 1 says that neighbouring rays cross about as many cells.
Each step of a group also runs every branch that one of its lanes takes: a
second column counts, at each step of each group, how many different cells
its walking lanes are in (the k-th cell of each lane's walk), averaged over
the group's steps: 1 where all lanes walk the same cells in step. A third
gives how many of a group's rays enter the mesh through one cell (the first
of their walks), over the groups and their entry cells: a rasteriser shades
a block of pixels from one triangle at a time, so a pass drawn over the
boundary triangles would have at most that many lanes of a block walk
together (less: a boundary cell has two triangles a face).

    /usr/bin/python3 Utilities/Benchmarks/RayDivergence.py [--mesh bluntfin] [--size 128]

The camera and transfer function are MapperBenchmark.py's (rays through the
pixels' centres of a size x size image).
"""

import argparse
import math
import os
import sys

import numpy as np

import hexraycast
from hexraycast import scenes
from vtkmodules.vtkCommonCore import vtkIdList
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Testing", "Python"))
import shared_data  # noqa: E402  (the sample meshes, with the tests)

GROUPS = [(2, 2), (4, 2), (4, 4), (8, 8)]


def pixel_cells(grid, size):
    """(cells crossed, boundary entries, the cells in order) of each pixel's
    ray, rows bottom up."""
    volume = scenes.data_volume(grid)
    camera = scenes.make_camera(grid.GetBounds(), 40.0, 25.0, 1.2)
    mapper = hexraycast.vtkHexahedralReferenceMapper()
    mapper.SetInputData(grid)
    mapper.SetUseDoublePrecision(False)
    mapper.SetEarlyTerminationOpacity(1.0)
    volume.SetMapper(mapper)
    position = np.array(camera.GetPosition())
    forward = np.array(camera.GetFocalPoint()) - position
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, camera.GetViewUp())
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    half = math.tan(math.radians(camera.GetViewAngle()) / 2.0)
    cells = np.zeros((size, size), dtype=int)
    entries = np.zeros((size, size), dtype=int)
    walks = [[None] * size for _ in range(size)]
    path = vtkIdList()
    rgba = [0.0] * 4
    for j in range(size):
        for i in range(size):
            x = (2.0 * (i + 0.5) / size - 1.0) * half
            y = (2.0 * (j + 0.5) / size - 1.0) * half
            direction = forward + x * right + y * up
            mapper.IntegrateRay(volume, list(position), list(direction), 0.0, 1e30, rgba)
            cells[j, i] = mapper.GetLastRayNumberOfCells()
            entries[j, i] = mapper.GetLastRayNumberOfEntries()
            mapper.GetLastRayCells(path)
            walks[j][i] = [path.GetId(k) for k in range(path.GetNumberOfIds())]
    return cells, entries, walks


def group_cost(cells, width, height):
    """Sum over the groups that hold a walking ray of (longest walk x pixels),
    over the sum of the walks."""
    rows, columns = cells.shape[0] // height * height, cells.shape[1] // width * width
    blocks = cells[:rows, :columns].reshape(rows // height, height, columns // width, width)
    longest = blocks.max(axis=(1, 3))
    total = blocks.sum(axis=(1, 3))
    walking = longest > 0
    return (longest[walking] * width * height).sum() / total[walking].sum()


def distinct_cells(walks, width, height):
    """Over the steps of the groups (a step: the k-th cell of each walking
    lane), the mean number of different cells the lanes are in."""
    size = len(walks)
    distinct, steps = 0, 0
    for j0 in range(0, size // height * height, height):
        for i0 in range(0, size // width * width, width):
            lanes = [walks[j][i] for j in range(j0, j0 + height) for i in range(i0, i0 + width)]
            for k in range(max(len(w) for w in lanes)):  # the longest lane walks at each k
                distinct += len({w[k] for w in lanes if k < len(w)})
                steps += 1
    return distinct / max(steps, 1)


def pixels_per_entry_cell(walks, width, height):
    """Rays meeting the mesh over the (group, first cell) pairs among them."""
    size = len(walks)
    pairs, rays = 0, 0
    for j0 in range(0, size // height * height, height):
        for i0 in range(0, size // width * width, width):
            first = [walks[j][i][0] for j in range(j0, j0 + height) for i in range(i0, i0 + width) if walks[j][i]]
            pairs += len(set(first))
            rays += len(first)
    return rays / max(pairs, 1)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", default="bluntfin", help="a shared mesh (shared_data.load)")
    parser.add_argument("--size", type=int, default=128)
    args = parser.parse_args()
    cells, entries, walks = pixel_cells(shared_data.load(args.mesh), args.size)
    hit = cells > 0
    print(f"{args.mesh} {args.size}^2: {hit.sum()} rays meet the mesh, {cells[hit].mean():.1f} cells "
          f"and {entries[hit].mean():.3f} entries a ray")
    print("| group | longest walk x pixels / cells walked | different cells a group step | "
          "rays a group enters through one cell |")
    print("|---|---|---|---|")
    for width, height in GROUPS:
        print(f"| {width} x {height} | {group_cost(cells, width, height):.3f} | "
              f"{distinct_cells(walks, width, height):.2f} | {pixels_per_entry_cell(walks, width, height):.2f} |")


if __name__ == "__main__":
    main()
