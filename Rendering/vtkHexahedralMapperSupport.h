// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file   vtkHexahedralMapperSupport.h
 * @brief  What the module's mappers share: their input as a packed mesh.
 *
 * Internal to the module (not wrapped, not installed).
 */

#ifndef vtkHexahedralMapperSupport_h
#define vtkHexahedralMapperSupport_h

class vtkHexahedralMesh;
class vtkUnstructuredGridVolumeMapper;

namespace vtkHexahedralMapperSupport
{
/**
 * Bring the mapper's input up to date, select its scalars the way VTK's
 * mappers do (scalar mode, array name or id; point data only, with an error
 * naming vtkCellDataToPointData otherwise) and repack `mesh` if anything
 * changed. `component` -1 takes the magnitude of a multi-component array.
 * Returns true if the mesh was packed.
 */
bool UpdateMesh(vtkUnstructuredGridVolumeMapper* mapper, vtkHexahedralMesh* mesh, int component);
}

#endif
// VTK-HeaderTest-Exclude: vtkHexahedralMapperSupport.h
