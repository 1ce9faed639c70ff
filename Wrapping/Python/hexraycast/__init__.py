"""Exact volume rendering of unstructured hexahedral meshes for VTK.

Importing this package loads VTK's rendering modules it builds on, then the
wrapped C++ classes:

- ``vtkHexahedralMesh``: hexahedra packed for ray casting.
- ``vtkHexahedralReferenceMapper``: the double-precision CPU reference.
- ``vtkHexahedralRayCastMapper``: the GPU mapper.
- ``vtkHexahedralEXRWriter``: float images as 32-bit OpenEXR.
- ``vtkHexahedralLatticeSource``: synthetic hexahedral grids with analytic fields.
"""

# The wrapped classes derive from these; load them first so that objects come
# back with their full Python type.
from vtkmodules import vtkCommonCore, vtkCommonDataModel, vtkRenderingCore  # noqa: F401
from vtkmodules import vtkRenderingVolume  # noqa: F401
from vtkmodules import vtkRenderingOpenGL2, vtkRenderingVolumeOpenGL2  # noqa: F401 (factories)

from .vtkRenderingHexRayCast import *  # noqa: F401,F403

__all__ = [
    "vtkHexahedralEXRWriter",
    "vtkHexahedralLatticeSource",
    "vtkHexahedralMesh",
    "vtkHexahedralRayCastMapper",
    "vtkHexahedralReferenceMapper",
]
