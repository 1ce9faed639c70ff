// SPDX-License-Identifier: BSD-3-Clause
#include "vtkHexahedralMapperSupport.h"

#include "vtkAlgorithm.h"
#include "vtkDataArray.h"
#include "vtkHexahedralMesh.h"
#include "vtkUnstructuredGrid.h"
#include "vtkUnstructuredGridVolumeMapper.h"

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
}
