"""Run with a clean environment: the installed package imports and renders."""
import sys

import hexraycast
from hexraycast import scenes
from vtkmodules.vtkCommonDataModel import vtkImageData

prefix = sys.argv[1] if len(sys.argv) > 1 else "/usr/local"
if not hexraycast.__file__.startswith(prefix):
    sys.exit(f"imported {hexraycast.__file__}, not the copy installed under {prefix}")
grid, volume, camera = scenes.default_scene()
mapper = hexraycast.vtkHexahedralReferenceMapper()
mapper.SetInputData(grid)
image = vtkImageData()
mapper.RenderImage(volume, camera, 16, 16, image)
alpha = image.GetPointData().GetArray("RGBA").GetRange(3)
if not alpha[1] > 0.1:
    sys.exit(f"the default scene rendered empty (alpha range {alpha})")
print("installed hexraycast OK:", hexraycast.__file__)
