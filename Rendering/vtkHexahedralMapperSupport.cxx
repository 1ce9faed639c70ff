// SPDX-License-Identifier: BSD-3-Clause
#include "vtkHexahedralMapperSupport.h"

#include "vtkAlgorithm.h"
#include "vtkDataArray.h"
#include "vtkHexahedralMesh.h"
#include "vtkLight.h"
#include "vtkLightCollection.h"
#include "vtkMath.h"
#include "vtkRenderer.h"
#include "vtkUnstructuredGrid.h"
#include "vtkUnstructuredGridVolumeMapper.h"
#include "vtkVolumeProperty.h"

#include <cmath>

namespace vtkHexahedralMapperSupport
{
bool UpdateMesh(vtkUnstructuredGridVolumeMapper* mapper, vtkHexahedralMesh* mesh, int component)
{
  if (mapper->GetInputAlgorithm())
  {
    mapper->GetInputAlgorithm()->Update();
  }
  vtkUnstructuredGrid* grid = vtkUnstructuredGrid::SafeDownCast(mapper->GetInput());
  if (!grid && mapper->GetInput())
  {
    vtkErrorWithObjectMacro(mapper, << "The input is a " << mapper->GetInput()->GetClassName()
                                    << "; this mapper renders vtkUnstructuredGrid.");
  }
  vtkDataArray* scalars = nullptr;
  if (grid)
  {
    int cellFlag = 0;
    scalars = vtkAbstractMapper::GetScalars(grid, mapper->GetScalarMode(),
      mapper->GetArrayAccessMode(), mapper->GetArrayId(), mapper->GetArrayName(), cellFlag);
    if (scalars && cellFlag != 0)
    {
      vtkErrorWithObjectMacro(mapper,
        << "The selected array '" << (scalars->GetName() ? scalars->GetName() : "")
        << "' is cell data; this mapper needs point data. Apply vtkCellDataToPointData to the "
           "grid first.");
      scalars = nullptr;
    }
  }
  const bool single = scalars && scalars->GetNumberOfComponents() == 1;
  return mesh->Update(grid, scalars, single ? 0 : component);
}

BlendParts GetBlendParts(vtkUnstructuredGridVolumeMapper* mapper, int compositeIsoSurface)
{
  const int isoSurfaceBlend = 5; // vtkVolumeMapper::ISOSURFACE_BLEND
  BlendParts parts;
  const int mode = mapper->GetBlendMode();
  if (mode == isoSurfaceBlend)
  {
    parts.Volume = false;
    parts.Surfaces = true;
  }
  else if (mode == compositeIsoSurface)
  {
    parts.Surfaces = true;
  }
  else if (mode != vtkUnstructuredGridVolumeMapper::COMPOSITE_BLEND)
  {
    vtkErrorWithObjectMacro(mapper, << "Blend mode " << mode
                                    << " is not supported; rendering it as COMPOSITE_BLEND.");
  }
  return parts;
}

namespace
{
vtkHexahedralRayIntegration::SurfaceLight ToSurfaceLight(vtkLight* light)
{
  using vtkHexahedralRayIntegration::dvec3;
  vtkHexahedralRayIntegration::SurfaceLight l;
  double position[3], focal[3];
  light->GetTransformedPosition(position);
  light->GetTransformedFocalPoint(focal);
  const dvec3 p(position[0], position[1], position[2]), f(focal[0], focal[1], focal[2]);
  const double intensity = light->GetIntensity();
  const double* diffuse = light->GetDiffuseColor();
  const double* specular = light->GetSpecularColor();
  l.Diffuse = intensity * dvec3(diffuse[0], diffuse[1], diffuse[2]);
  l.Specular = intensity * dvec3(specular[0], specular[1], specular[2]);
  l.Positional = light->GetPositional() != 0;
  // VTK's lights shine from their position towards their focal point.
  const dvec3 axis = l.Positional ? f - p : p - f;
  l.Direction = glm::length(axis) > 0.0 ? glm::normalize(axis) : dvec3(0.0, 0.0, 1.0);
  l.Position = p;
  if (l.Positional)
  {
    const double* a = light->GetAttenuationValues();
    l.Attenuation = dvec3(a[0], a[1], a[2]);
    if (light->GetConeAngle() < 90.0)
    {
      l.ConeCosine = std::cos(vtkMath::RadiansFromDegrees(light->GetConeAngle()));
      l.Exponent = light->GetExponent();
    }
  }
  return l;
}
}

std::vector<vtkHexahedralRayIntegration::SurfaceLight> CollectLights(
  vtkRenderer* renderer, const double viewDirection[3])
{
  std::vector<vtkHexahedralRayIntegration::SurfaceLight> lights;
  vtkLightCollection* collection = renderer ? renderer->GetLights() : nullptr;
  if (collection && collection->GetNumberOfItems() > 0)
  {
    vtkCollectionSimpleIterator it;
    collection->InitTraversal(it);
    while (vtkLight* light = collection->GetNextLight(it))
    {
      if (light->GetSwitch() && light->GetIntensity() > 0.0)
      {
        lights.push_back(ToSurfaceLight(light));
      }
    }
    return lights;
  }
  vtkHexahedralRayIntegration::SurfaceLight headlight;
  const vtkHexahedralRayIntegration::dvec3 d(viewDirection[0], viewDirection[1], viewDirection[2]);
  if (glm::length(d) > 0.0)
  {
    headlight.Direction = -glm::normalize(d);
  }
  lights.push_back(headlight);
  return lights;
}

vtkHexahedralRayIntegration::SurfaceLighting MakeSurfaceLighting(
  vtkVolumeProperty* property, std::vector<vtkHexahedralRayIntegration::SurfaceLight> lights)
{
  vtkHexahedralRayIntegration::SurfaceLighting lighting;
  lighting.Shade = property->GetShade(0) != 0;
  lighting.Ambient = property->GetAmbient(0);
  lighting.Diffuse = property->GetDiffuse(0);
  lighting.Specular = property->GetSpecular(0);
  lighting.SpecularPower = property->GetSpecularPower(0);
  lighting.Lights = std::move(lights);
  return lighting;
}
}
