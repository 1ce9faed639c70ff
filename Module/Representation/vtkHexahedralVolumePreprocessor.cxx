// SPDX-License-Identifier: BSD-3-Clause
#include "vtkHexahedralVolumePreprocessor.h"

#include "vtkCompositeDataSet.h"
#include "vtkDataSet.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkObjectFactory.h"
#include "vtkSmartPointer.h"
#include "vtkUnstructuredGrid.h"

vtkStandardNewMacro(vtkHexahedralVolumePreprocessor);

//------------------------------------------------------------------------------
vtkHexahedralVolumePreprocessor::vtkHexahedralVolumePreprocessor() = default;

//------------------------------------------------------------------------------
vtkHexahedralVolumePreprocessor::~vtkHexahedralVolumePreprocessor() = default;

//------------------------------------------------------------------------------
int vtkHexahedralVolumePreprocessor::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkDataObject* input = vtkDataObject::GetData(inputVector[0], 0);
  vtkUnstructuredGrid* output = vtkUnstructuredGrid::GetData(outputVector, 0);

  vtkSmartPointer<vtkDataSet> dataset;
  if (auto composite = vtkCompositeDataSet::SafeDownCast(input))
  {
    // The selected blocks, merged into one grid (the superclass's way).
    dataset = this->ExtractDataSet(composite);
  }
  else
  {
    dataset = vtkDataSet::SafeDownCast(input);
  }
  if (!dataset)
  {
    vtkErrorMacro(<< "The input (" << (input ? input->GetClassName() : "none")
                  << ") has no dataset to render.");
    return 0;
  }

  if (auto grid = vtkUnstructuredGrid::SafeDownCast(dataset))
  {
    output->ShallowCopy(grid);
  }
  else if (auto base = vtkUnstructuredGridBase::SafeDownCast(dataset))
  {
    // Implicit grids are made explicit: the mapper reads cells and points as
    // a vtkUnstructuredGrid.
    output->DeepCopy(base);
  }
  else
  {
    vtkErrorMacro(<< "The input is a " << dataset->GetClassName()
                  << "; Hexahedral Volume renders unstructured grids.");
    return 0;
  }
  // A ghost cell is drawn by the rank that owns it.
  output->RemoveGhostCells();
  return 1;
}

//------------------------------------------------------------------------------
void vtkHexahedralVolumePreprocessor::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
}
