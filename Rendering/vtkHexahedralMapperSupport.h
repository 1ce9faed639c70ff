// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file   vtkHexahedralMapperSupport.h
 * @brief  What the module's mappers share: their input as a packed mesh,
 *         what a blend mode renders, and the lighting of iso-surfaces.
 *
 * Internal to the module (not wrapped, not installed).
 */

#ifndef vtkHexahedralMapperSupport_h
#define vtkHexahedralMapperSupport_h

#include "vtkHexahedralRayIntegration.h"

class vtkHexahedralMesh;
class vtkRenderer;
class vtkUnstructuredGridVolumeMapper;
class vtkVolumeProperty;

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

/// What a frame renders: the volume's emission, its iso-surfaces, or both.
struct BlendParts
{
  bool Volume = true;
  bool Surfaces = false;
};

/**
 * The parts the mapper's blend mode renders (COMPOSITE_BLEND = 0, VTK's
 * ISOSURFACE_BLEND = 5, and `compositeIsoSurface`); any other mode is
 * reported as an error and rendered as COMPOSITE_BLEND.
 */
BlendParts GetBlendParts(vtkUnstructuredGridVolumeMapper* mapper, int compositeIsoSurface);

/**
 * The renderer's switched-on lights in world coordinates (headlights and
 * camera lights where they are this frame). With no renderer, or none on,
 * a white headlight shining along `viewDirection`.
 */
std::vector<vtkHexahedralRayIntegration::SurfaceLight> CollectLights(
  vtkRenderer* renderer, const double viewDirection[3]);

/// The property's shading, ambient, diffuse, specular and power, with `lights`.
vtkHexahedralRayIntegration::SurfaceLighting MakeSurfaceLighting(vtkVolumeProperty* property,
  std::vector<vtkHexahedralRayIntegration::SurfaceLight> lights);
}

#endif
// VTK-HeaderTest-Exclude: vtkHexahedralMapperSupport.h
