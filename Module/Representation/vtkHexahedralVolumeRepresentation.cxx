// SPDX-License-Identifier: BSD-3-Clause
#include "vtkHexahedralVolumeRepresentation.h"

#include "vtkColorTransferFunction.h"
#include "vtkContourValues.h"
#include "vtkDataObject.h"
#include "vtkHexahedralRayCastMapper.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMath.h"
#include "vtkUnstructuredGrid.h"
#include "vtkObjectFactory.h"
#include "vtkPVLODVolume.h"
#include "vtkScalarsToColors.h"
#include "vtkVolumeProperty.h"

vtkStandardNewMacro(vtkHexahedralVolumeRepresentation);

//------------------------------------------------------------------------------
vtkHexahedralVolumeRepresentation::vtkHexahedralVolumeRepresentation()
  : HexahedralMapper(vtkHexahedralRayCastMapper::New())
{
  this->AddVolumeMapper(GetMapperName(), this->HexahedralMapper);
  this->SetActiveVolumeMapper(GetMapperName());
}

//------------------------------------------------------------------------------
vtkHexahedralVolumeRepresentation::~vtkHexahedralVolumeRepresentation()
{
  this->HexahedralMapper->Delete();
}

//------------------------------------------------------------------------------
void vtkHexahedralVolumeRepresentation::SetActiveAssembly(const char* name)
{
  this->HexahedralPreprocessor->SetAssemblyName(name);
  this->MarkModified();
}

void vtkHexahedralVolumeRepresentation::AddBlockSelector(const char* selector)
{
  this->HexahedralPreprocessor->AddSelector(selector);
  this->MarkModified();
}

void vtkHexahedralVolumeRepresentation::RemoveAllBlockSelectors()
{
  this->HexahedralPreprocessor->ClearSelectors();
  this->MarkModified();
}

//------------------------------------------------------------------------------
// vtkUnstructuredGridVolumeRepresentation::RequestData, less its
// "Resample To Image" branch (not offered here), with this class's
// preprocessor.
int vtkHexahedralVolumeRepresentation::RequestData(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkMath::UninitializeBounds(this->DataBounds);
  if (inputVector[0]->GetNumberOfInformationObjects() == 1)
  {
    this->HexahedralPreprocessor->SetInputConnection(this->GetInternalOutputPort());
    this->HexahedralPreprocessor->Modified();
    this->HexahedralPreprocessor->Update();
    vtkDataSet* ds = vtkDataSet::SafeDownCast(this->HexahedralPreprocessor->GetOutputDataObject(0));
    if (ds)
    {
      ds->GetBounds(this->DataBounds);
      if (this->UseSeparateOpacityArray)
      {
        this->AppendOpacityComponent(ds);
      }
    }
  }
  else
  {
    // No input on this process (the client of a client-server session).
    this->HexahedralPreprocessor->RemoveAllInputs();
    vtkNew<vtkUnstructuredGrid> placeholder;
    this->HexahedralPreprocessor->SetInputData(0, placeholder);
    this->HexahedralPreprocessor->Update();
  }

  // The superclass's ProcessViewRequest hands the view its preprocessor's
  // output: that output is made the hexahedra. There is no direct way: the
  // superclass's preprocessor is a vtkNew member (ParaView 5.11), so this
  // class cannot put its own in its place, and the superclass's RequestData
  // always runs it (tetrahedralising). So the superclass's preprocessor runs
  // once on an empty grid, so that it has an output, and never again (its
  // input and selectors do not change), and the grandparent's RequestData is
  // called past it.
  if (this->Preprocessor->GetNumberOfInputConnections(0) == 0)
  {
    vtkNew<vtkUnstructuredGrid> empty;
    this->Preprocessor->SetInputData(0, empty);
  }
  this->Preprocessor->Update();
  vtkUnstructuredGrid::SafeDownCast(this->Preprocessor->GetOutputDataObject(0))
    ->ShallowCopy(this->HexahedralPreprocessor->GetOutputDataObject(0));

  // Past the superclass's RequestData, which would re-run its preprocessor.
  return this->vtkVolumeRepresentation::RequestData(request, inputVector, outputVector);
}

//------------------------------------------------------------------------------
vtkAbstractVolumeMapper* vtkHexahedralVolumeRepresentation::GetHexahedralMapper()
{
  return this->HexahedralMapper;
}

//------------------------------------------------------------------------------
// The mapper's options change the image, not the data: they touch the mapper
// only, so that a change re-renders without re-executing (or, in parallel,
// redistributing) the pipeline. vtkHexahedralMapperOptionMacro(name, type)
// defines Set<name> and Get<name>, forwarded to the mapper's.
#define vtkHexahedralMapperOptionMacro(name, type)                                                 \
  void vtkHexahedralVolumeRepresentation::Set##name(type value)                                    \
  {                                                                                                \
    this->HexahedralMapper->Set##name(value);                                                      \
  }                                                                                                \
  type vtkHexahedralVolumeRepresentation::Get##name()                                              \
  {                                                                                                \
    return this->HexahedralMapper->Get##name();                                                    \
  }

vtkHexahedralMapperOptionMacro(NumberOfGaussPoints, int);
vtkHexahedralMapperOptionMacro(RequestedRenderMode, int);
vtkHexahedralMapperOptionMacro(AutoAdjustSampleDistances, int);
vtkHexahedralMapperOptionMacro(UseDoublePrecision, bool);
vtkHexahedralMapperOptionMacro(MaximumNumberOfPasses, int);
vtkHexahedralMapperOptionMacro(EarlyTerminationOpacity, double);
vtkHexahedralMapperOptionMacro(MaximumStepsPerRay, int);
vtkHexahedralMapperOptionMacro(BlendMode, int);
vtkHexahedralMapperOptionMacro(SurfaceNormalMode, int);
vtkHexahedralMapperOptionMacro(FieldModel, int);

#undef vtkHexahedralMapperOptionMacro

//------------------------------------------------------------------------------
void vtkHexahedralVolumeRepresentation::SetIsoSurfaceValue(int i, double value)
{
  this->Property->GetIsoSurfaceValues()->SetValue(i, value);
}

void vtkHexahedralVolumeRepresentation::SetNumberOfIsoSurfaces(int count)
{
  this->Property->GetIsoSurfaceValues()->SetNumberOfContours(count);
}

void vtkHexahedralVolumeRepresentation::SetShade(bool shade)
{
  this->Property->SetShade(shade ? 1 : 0);
}

void vtkHexahedralVolumeRepresentation::SetAmbient(double value)
{
  this->Property->SetAmbient(value);
}

void vtkHexahedralVolumeRepresentation::SetDiffuse(double value)
{
  this->Property->SetDiffuse(value);
}

void vtkHexahedralVolumeRepresentation::SetSpecular(double value)
{
  this->Property->SetSpecular(value);
}

void vtkHexahedralVolumeRepresentation::SetSpecularPower(double value)
{
  this->Property->SetSpecularPower(value);
}

//------------------------------------------------------------------------------
void vtkHexahedralVolumeRepresentation::UpdateMapperParameters()
{
  this->Superclass::UpdateMapperParameters();

  // The superclass passes the colour map's vector mode to VTK's smart and
  // multi-block mappers only.
  vtkColorTransferFunction* ctf =
    this->Property ? this->Property->GetRGBTransferFunction(0) : nullptr;
  if (ctf && ctf->GetVectorMode() != vtkScalarsToColors::MAGNITUDE)
  {
    this->HexahedralMapper->SetVectorMode(vtkHexahedralRayCastMapper::COMPONENT);
    this->HexahedralMapper->SetVectorComponent(ctf->GetVectorComponent());
  }
  else
  {
    this->HexahedralMapper->SetVectorMode(vtkHexahedralRayCastMapper::MAGNITUDE);
  }
}

//------------------------------------------------------------------------------
void vtkHexahedralVolumeRepresentation::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "HexahedralMapper:\n";
  this->HexahedralMapper->PrintSelf(os, indent.GetNextIndent());
}
