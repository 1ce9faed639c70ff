"""Exact volume rendering of unstructured hexahedral meshes for VTK.

Importing this package loads VTK's rendering modules it builds on, then the
wrapped C++ classes:

- ``vtkHexahedralMesh``: hexahedra packed for ray casting.
- ``vtkHexahedralMeshBuffers``: that mesh in OpenGL buffers, as the GPU path reads it (its bytes per cell).
- ``vtkHexahedralVolumeMapper``: what the two mappers share (options, packed mesh, level of detail).
- ``vtkHexahedralRayCastMapper``: the mapper to use: the GPU or the CPU path, picked by its render mode.
- ``vtkHexahedralReferenceMapper``: the C++ ray caster (the CPU path) and the double-precision reference.
- ``vtkHexahedralEXRWriter``: float images as 32-bit OpenEXR (where the module was built with OpenEXR).
- ``vtkHexahedralLatticeSource``: synthetic hexahedral grids with analytic fields.
"""

# The wrapped classes derive from these; load them first so that objects come
# back with their full Python type.
from vtkmodules import vtkCommonCore, vtkCommonDataModel, vtkRenderingCore  # noqa: F401
from vtkmodules import vtkRenderingVolume  # noqa: F401
from vtkmodules import vtkRenderingOpenGL2, vtkRenderingVolumeOpenGL2  # noqa: F401 (factories)

from .vtkRenderingHexRayCast import *  # noqa: F401,F403

__all__ = [
    "vtkHexahedralLatticeSource",
    "vtkHexahedralMesh",
    "vtkHexahedralMeshBuffers",
    "vtkHexahedralRayCastMapper",
    "vtkHexahedralReferenceMapper",
    "vtkHexahedralVolumeMapper",
]
if "vtkHexahedralEXRWriter" in globals():
    __all__.append("vtkHexahedralEXRWriter")
