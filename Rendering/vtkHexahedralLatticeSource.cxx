// SPDX-License-Identifier: BSD-3-Clause
#include "vtkHexahedralLatticeSource.h"

#include "vtkCellArray.h"
#include "vtkCellType.h"
#include "vtkDoubleArray.h"
#include "vtkIdTypeArray.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMinimalStandardRandomSequence.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnstructuredGrid.h"

#include <cmath>

vtkStandardNewMacro(vtkHexahedralLatticeSource);

//------------------------------------------------------------------------------
vtkHexahedralLatticeSource::vtkHexahedralLatticeSource()
{
  this->SetNumberOfInputPorts(0);
}

//------------------------------------------------------------------------------
double vtkHexahedralLatticeSource::EvaluateField(double u, double v, double w) const
{
  const double pi = 3.14159265358979323846;
  switch (this->Field)
  {
    case LINEAR:
      return u + 2.0 * v + 3.0 * w;
    case TRILINEAR:
      return (1.0 + u) * (2.0 - v) * (1.0 + 2.0 * w);
    case CONSTANT:
      return 1.0;
    default:
      return 0.5 + 0.3 * std::sin(2.0 * pi * u + 1.0) * std::cos(1.5 * pi * v) +
        0.2 * std::cos(2.0 * pi * (w + 0.5 * u * v));
  }
}

//------------------------------------------------------------------------------
int vtkHexahedralLatticeSource::RequestData(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkUnstructuredGrid* output = vtkUnstructuredGrid::GetData(outputVector);
  const vtkIdType nx = std::max(this->Dimensions[0], 1), ny = std::max(this->Dimensions[1], 1),
                  nz = std::max(this->Dimensions[2], 1);
  const vtkIdType px = nx + 1, py = ny + 1, pz = nz + 1;
  const vtkIdType nPoints = px * py * pz, nCells = nx * ny * nz;
  const double pi = 3.14159265358979323846;
  const double angle = this->RotationZ * pi / 180.0;
  const double c = std::cos(angle), s = std::sin(angle);
  const double centre[2] = { 0.5 * this->Length[0], 0.5 * this->Length[1] };

  vtkNew<vtkMinimalStandardRandomSequence> random;
  random->SetSeed(this->Seed);
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(nPoints);
  vtkNew<vtkDoubleArray> scalars;
  scalars->SetName("scalars");
  scalars->SetNumberOfTuples(nPoints);
  for (vtkIdType k = 0; k < pz; ++k)
  {
    for (vtkIdType j = 0; j < py; ++j)
    {
      for (vtkIdType i = 0; i < px; ++i)
      {
        double u = double(i) / nx, v = double(j) / ny, w = double(k) / nz;
        const vtkIdType id = i + px * (j + py * k);
        scalars->SetValue(id, this->EvaluateField(u, v, w));
        const bool interior = i > 0 && i < nx && j > 0 && j < ny && k > 0 && k < nz;
        if (this->Jitter > 0.0 && interior)
        {
          u += this->Jitter * (2.0 * random->GetNextValue() - 1.0) / nx;
          v += this->Jitter * (2.0 * random->GetNextValue() - 1.0) / ny;
          w += this->Jitter * (2.0 * random->GetNextValue() - 1.0) / nz;
        }
        double x, y, z = w * this->Length[2];
        if (this->Shape == ANNULUS)
        {
          const double radius = 1.0 + u, theta = 1.5 * pi * v;
          x = radius * std::cos(theta);
          y = radius * std::sin(theta);
        }
        else
        {
          const double bx = u * this->Length[0] - centre[0], by = v * this->Length[1] - centre[1];
          x = centre[0] + c * bx - s * by;
          y = centre[1] + s * bx + c * by;
        }
        points->SetPoint(id, x + this->Translation[0], y + this->Translation[1],
          z + this->Translation[2]);
      }
    }
  }

  const bool voxels = this->UseVoxels && this->Shape == BOX && this->RotationZ == 0.0 &&
    this->Jitter == 0.0;
  vtkNew<vtkIdTypeArray> connectivity;
  connectivity->SetNumberOfTuples(8 * nCells);
  vtkNew<vtkIdTypeArray> offsets;
  offsets->SetNumberOfTuples(nCells + 1);
  vtkIdType* conn = connectivity->GetPointer(0);
  for (vtkIdType k = 0, cell = 0; k < nz; ++k)
  {
    for (vtkIdType j = 0; j < ny; ++j)
    {
      for (vtkIdType i = 0; i < nx; ++i, ++cell)
      {
        const vtkIdType p0 = i + px * (j + py * k);
        const vtkIdType hex[8] = { p0, p0 + 1, p0 + 1 + px, p0 + px, p0 + px * py,
          p0 + 1 + px * py, p0 + 1 + px + px * py, p0 + px + px * py };
        static constexpr int HexToVoxel[8] = { 0, 1, 3, 2, 4, 5, 7, 6 };
        for (int v = 0; v < 8; ++v)
        {
          conn[8 * cell + v] = hex[voxels ? HexToVoxel[v] : v];
        }
        offsets->SetValue(cell, 8 * cell);
      }
    }
  }
  offsets->SetValue(nCells, 8 * nCells);
  vtkNew<vtkCellArray> cells;
  cells->SetData(offsets, connectivity);
  output->SetPoints(points);
  output->SetCells(voxels ? VTK_VOXEL : VTK_HEXAHEDRON, cells);
  output->GetPointData()->SetScalars(scalars);
  return 1;
}

//------------------------------------------------------------------------------
void vtkHexahedralLatticeSource::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Dimensions: " << this->Dimensions[0] << " " << this->Dimensions[1] << " "
     << this->Dimensions[2] << "\n";
  os << indent << "Shape: " << (this->Shape == BOX ? "BOX" : "ANNULUS") << "\n";
  os << indent << "Field: " << this->Field << "\n";
  os << indent << "Length: " << this->Length[0] << " " << this->Length[1] << " " << this->Length[2]
     << "\n";
  os << indent << "RotationZ: " << this->RotationZ << "\n";
  os << indent << "Translation: " << this->Translation[0] << " " << this->Translation[1] << " "
     << this->Translation[2] << "\n";
  os << indent << "Jitter: " << this->Jitter << "\n";
  os << indent << "Seed: " << this->Seed << "\n";
  os << indent << "UseVoxels: " << this->UseVoxels << "\n";
}
