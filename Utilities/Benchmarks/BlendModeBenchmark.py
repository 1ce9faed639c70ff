"""Frame time of each blend mode next to composite on the same case.

The default mapper (the CPU path on a software rasterizer) on a shared mesh
with the benchmark's camera and transfer function, 2 Gauss points; the
iso-surfaces at 0.3 and 0.6 of the range, shaded; the median of 5 frames
after the first, cell steps counted, bytes per cell as the path keeps them.

    /usr/bin/python3 Utilities/Benchmarks/BlendModeBenchmark.py MESH SIZE
"""

import os
import sys

import numpy as np

import hexraycast
from hexraycast import scenes
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Testing", "Python"))
import shared_data  # noqa: E402  (the sample meshes, with the tests)
name = sys.argv[1]; size = int(sys.argv[2])
g = shared_data.load(name); vol = scenes.data_volume(g); prop = vol.GetProperty()
low, high = g.GetPointData().GetScalars().GetRange()
prop.GetIsoSurfaceValues().SetValue(0, low + 0.3 * (high - low)); prop.GetIsoSurfaceValues().SetValue(1, low + 0.6 * (high - low))
prop.ShadeOn()
cam = scenes.make_camera(g.GetBounds(), 40, 25, 1.2)
w, r = shared_data.shared_offscreen_window(size, size)
rows = []
for label, blend, normals in [("composite", 0, 1), ("maximum intensity", 1, 1), ("minimum intensity", 2, 1),
                               ("iso-surfaces, exact normals", 5, 0), ("iso-surfaces, smooth normals", 5, 1),
                               ("composite + iso-surfaces, smooth", 32, 1)]:
    m = hexraycast.vtkHexahedralRayCastMapper(); m.SetInputData(g); m.SetBlendMode(blend); m.SetSurfaceNormalMode(normals)
    m.SetNumberOfGaussPoints(2)
    vol.SetMapper(m); r.RemoveAllViewProps(); r.AddVolume(vol); r.SetActiveCamera(cam)
    t = [scenes.timed_render(w) for _ in range(6)]
    rows.append((label, np.median(t[1:]), m.GetLastNumberOfCellSteps(), m.GetLastBytesPerCell()))
print(f"{name} {size}x{size}, default path (CPU on llvmpipe), 2 Gauss points, medians of 5 frames")
print("| blend mode | median frame s | cell steps | B per cell |\n|---|---|---|---|")
for l, t, s, b in rows:
    print(f"| {l} | {t:.3f} | {s} | {b:.0f} |")
