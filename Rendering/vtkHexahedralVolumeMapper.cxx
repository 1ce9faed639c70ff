// SPDX-License-Identifier: BSD-3-Clause
#include "vtkHexahedralVolumeMapper.h"

#include "vtkAlgorithm.h"
#include "vtkCellData.h"
#include "vtkDataArray.h"
#include "vtkHexahedralMesh.h"
#include "vtkImageData.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkTimerLog.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolume.h"

#include <algorithm>
#include <cmath>
#include <string>

//------------------------------------------------------------------------------
vtkHexahedralVolumeMapper::vtkHexahedralVolumeMapper()
  : Mesh(vtkSmartPointer<vtkHexahedralMesh>::New())
  , FloatImage(vtkSmartPointer<vtkImageData>::New())
  , FrameTimer(vtkSmartPointer<vtkTimerLog>::New())
{
}

//------------------------------------------------------------------------------
vtkHexahedralVolumeMapper::~vtkHexahedralVolumeMapper() = default;

//------------------------------------------------------------------------------
vtkImageData* vtkHexahedralVolumeMapper::GetFloatImage()
{
  return this->FloatImage;
}

//------------------------------------------------------------------------------
vtkHexahedralMesh* vtkHexahedralVolumeMapper::GetMesh()
{
  return this->Mesh;
}

//------------------------------------------------------------------------------
double vtkHexahedralVolumeMapper::GetFieldToleranceFraction(bool groundTruth) const
{
  return groundTruth ? std::min(this->FieldTolerance, 1e-12) : this->FieldTolerance;
}

//------------------------------------------------------------------------------
double vtkHexahedralVolumeMapper::GetFieldToleranceInScalarUnits(bool groundTruth)
{
  const double* range = this->Mesh->GetScalarRange();
  const double span = range[1] > range[0] ? range[1] - range[0] : 1.0;
  return this->GetFieldToleranceFraction(groundTruth) * span;
}

//------------------------------------------------------------------------------
vtkHexahedralMesh* vtkHexahedralVolumeMapper::UpdateMesh()
{
  if (this->GetInputAlgorithm())
  {
    this->GetInputAlgorithm()->Update();
  }
  vtkUnstructuredGrid* grid = vtkUnstructuredGrid::SafeDownCast(this->GetInput());
  if (!grid && this->GetInput())
  {
    vtkErrorMacro(<< "The input is a " << this->GetInput()->GetClassName()
                  << "; this mapper renders vtkUnstructuredGrid.");
  }
  vtkDataArray* scalars = nullptr;
  int cellFlag = 0;
  if (grid)
  {
    scalars = vtkAbstractMapper::GetScalars(grid, this->ScalarMode, this->ArrayAccessMode,
      this->ArrayId, this->ArrayName, cellFlag);
    if (scalars && cellFlag == 2)
    {
      vtkErrorMacro(<< "The selected array '" << (scalars->GetName() ? scalars->GetName() : "")
                    << "' is field data; this mapper renders point or cell data.");
      scalars = nullptr;
    }
    else if (!scalars)
    {
      this->ReportMissingArray(grid);
    }
  }
  const bool single = scalars && scalars->GetNumberOfComponents() == 1;
  const int component = this->VectorMode == MAGNITUDE ? -1 : this->VectorComponent;
  this->Mesh->SetUseDoublePrecision(this->UseDoublePrecision);
  this->Mesh->Update(grid, scalars, single ? 0 : component, cellFlag == 1);
  return this->Mesh;
}

//------------------------------------------------------------------------------
// Where a point or cell array was selected and the input has none of that
// name or index: which one (the packing then says that no scalars are
// selected).
void vtkHexahedralVolumeMapper::ReportMissingArray(vtkUnstructuredGrid* grid)
{
  const bool points = this->ScalarMode == VTK_SCALAR_MODE_USE_POINT_FIELD_DATA;
  if (!points && this->ScalarMode != VTK_SCALAR_MODE_USE_CELL_FIELD_DATA)
  {
    return;
  }
  vtkDataSetAttributes* data = points ? static_cast<vtkDataSetAttributes*>(grid->GetPointData())
                                      : static_cast<vtkDataSetAttributes*>(grid->GetCellData());
  const char* kind = points ? "point" : "cell";
  std::string which = std::to_string(this->ArrayId);
  if (this->ArrayAccessMode == VTK_GET_ARRAY_BY_NAME)
  {
    which = std::string("named '") + (this->ArrayName ? this->ArrayName : "") + "'";
  }
  vtkErrorMacro(<< "The input has no " << kind << " array " << which << " (SelectScalarArray); it has "
                << data->GetNumberOfArrays() << " " << kind << " arrays.");
}

//------------------------------------------------------------------------------
void vtkHexahedralVolumeMapper::ShallowCopy(vtkAbstractMapper* mapper)
{
  vtkHexahedralVolumeMapper* other = vtkHexahedralVolumeMapper::SafeDownCast(mapper);
  if (!other || other == this)
  {
    return;
  }
  this->Superclass::ShallowCopy(mapper);
  this->SetScalarMode(other->GetScalarMode());
  if (other->ArrayAccessMode == VTK_GET_ARRAY_BY_NAME && other->ArrayName)
  {
    this->SelectScalarArray(other->ArrayName);
  }
  else
  {
    this->SelectScalarArray(other->ArrayId);
  }
  this->SetBlendMode(other->GetBlendMode());
  this->SetNumberOfGaussPoints(other->NumberOfGaussPoints);
  this->SetEarlyTerminationOpacity(other->EarlyTerminationOpacity);
  this->SetMaximumStepsPerRay(other->MaximumStepsPerRay);
  this->SetVectorMode(other->VectorMode);
  this->SetVectorComponent(other->VectorComponent);
  this->SetSurfaceNormalMode(other->SurfaceNormalMode);
  this->SetFieldModel(other->FieldModel);
  this->SetFieldTolerance(other->FieldTolerance);
  this->SetUseDoublePrecision(other->UseDoublePrecision);
  this->SetCaptureFloatImage(other->CaptureFloatImage);
  this->SetSkipInvisibleCells(other->SkipInvisibleCells);
  this->SetImageSampleDistance(other->ImageSampleDistance);
  this->SetMinimumImageSampleDistance(other->MinimumImageSampleDistance);
  this->SetMaximumImageSampleDistance(other->MaximumImageSampleDistance);
  this->SetAutoAdjustSampleDistances(other->AutoAdjustSampleDistances);
  this->SetInteractiveUpdateRate(other->InteractiveUpdateRate);
  this->Mesh = other->Mesh;
}

//------------------------------------------------------------------------------
void vtkHexahedralVolumeMapper::GetBlendParts(bool& volume, bool& surfaces)
{
  volume = true;
  surfaces = false;
  const int mode = this->GetBlendMode();
  if (mode == ISOSURFACE_BLEND)
  {
    volume = false;
    surfaces = true;
  }
  else if (mode == COMPOSITE_ISOSURFACE_BLEND)
  {
    surfaces = true;
  }
  else if (mode == MAXIMUM_INTENSITY_BLEND || mode == MINIMUM_INTENSITY_BLEND)
  {
    volume = false; // the projection instead (GetProjection)
  }
  else if (mode != COMPOSITE_BLEND)
  {
    vtkErrorMacro(<< "Blend mode " << mode << " is not supported; rendering it as COMPOSITE_BLEND.");
  }
}

//------------------------------------------------------------------------------
int vtkHexahedralVolumeMapper::GetProjection()
{
  const int mode = this->GetBlendMode();
  return mode == MAXIMUM_INTENSITY_BLEND ? 1 : (mode == MINIMUM_INTENSITY_BLEND ? -1 : 0);
}

//------------------------------------------------------------------------------
float vtkHexahedralVolumeMapper::BeginFrame(vtkRenderer* renderer, vtkVolume* volume)
{
  float distance = this->ImageSampleDistance;
  if (this->AutoAdjustSampleDistances)
  {
    vtkRenderWindow* window = renderer ? renderer->GetRenderWindow() : nullptr;
    const bool still = !window || window->GetDesiredUpdateRate() < this->InteractiveUpdateRate;
    const double allocated = volume ? volume->GetAllocatedRenderTime() : 0.0;
    if (still || this->LastRenderTime <= 0.0 || allocated <= 0.0)
    {
      distance = this->MinimumImageSampleDistance;
    }
    else
    {
      // The time of a frame goes with its rays, the square of the distance's
      // inverse; aim under the allocated time, which the window's other work
      // shares and which a frame slower than the last by the usual 10 to 20 %
      // must still fit.
      const double target = 0.8 * allocated;
      distance =
        static_cast<float>(this->LastImageSampleDistance * std::sqrt(this->LastRenderTime / target));
    }
    distance = std::min(std::max(distance, this->MinimumImageSampleDistance),
      std::max(this->MinimumImageSampleDistance, this->MaximumImageSampleDistance));
  }
  this->LastImageSampleDistance = distance;
  this->FrameTimer->StartTimer();
  return distance;
}

//------------------------------------------------------------------------------
void vtkHexahedralVolumeMapper::EndFrame(vtkIdType rays, vtkIdType cellSteps, vtkIdType skippedCells)
{
  this->FrameTimer->StopTimer();
  this->LastRenderTime = this->FrameTimer->GetElapsedTime();
  this->LastNumberOfRays = rays;
  this->LastNumberOfCellSteps = cellSteps;
  this->LastNumberOfSkippedCells = skippedCells;
}

//------------------------------------------------------------------------------
void vtkHexahedralVolumeMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "NumberOfGaussPoints: " << this->NumberOfGaussPoints << "\n";
  os << indent << "EarlyTerminationOpacity: " << this->EarlyTerminationOpacity << "\n";
  os << indent << "MaximumStepsPerRay: " << this->MaximumStepsPerRay << "\n";
  os << indent << "VectorMode: " << (this->VectorMode == MAGNITUDE ? "MAGNITUDE" : "COMPONENT")
     << "\n";
  os << indent << "VectorComponent: " << this->VectorComponent << "\n";
  os << indent << "SurfaceNormalMode: "
     << (this->SurfaceNormalMode == SMOOTH_NORMALS ? "SMOOTH_NORMALS" : "EXACT_NORMALS") << "\n";
  os << indent << "FieldModel: "
     << (this->FieldModel == ISOPARAMETRIC_FIELD ? "ISOPARAMETRIC_FIELD" : "FITTED_FIELD") << "\n";
  os << indent << "FieldTolerance: " << this->FieldTolerance << "\n";
  os << indent << "UseDoublePrecision: " << this->UseDoublePrecision << "\n";
  os << indent << "CaptureFloatImage: " << this->CaptureFloatImage << "\n";
  os << indent << "SkipInvisibleCells: " << this->SkipInvisibleCells << "\n";
  os << indent << "ImageSampleDistance: " << this->ImageSampleDistance << "\n";
  os << indent << "MinimumImageSampleDistance: " << this->MinimumImageSampleDistance << "\n";
  os << indent << "MaximumImageSampleDistance: " << this->MaximumImageSampleDistance << "\n";
  os << indent << "AutoAdjustSampleDistances: " << this->AutoAdjustSampleDistances << "\n";
  os << indent << "InteractiveUpdateRate: " << this->InteractiveUpdateRate << "\n";
  os << indent << "LastImageSampleDistance: " << this->LastImageSampleDistance << "\n";
  os << indent << "LastNumberOfRays: " << this->LastNumberOfRays << "\n";
  os << indent << "LastNumberOfCellSteps: " << this->LastNumberOfCellSteps << "\n";
  os << indent << "LastNumberOfSkippedCells: " << this->LastNumberOfSkippedCells << "\n";
  os << indent << "LastRenderTime: " << this->LastRenderTime << "\n";
  os << indent << "LastBytesPerCell: " << this->LastBytesPerCell << "\n";
  os << indent << "Mesh:\n";
  this->Mesh->PrintSelf(os, indent.GetNextIndent());
}
