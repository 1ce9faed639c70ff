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
void vtkHexahedralLatticeSource::PlaceLattice(double u, double v, double w, double position[3]) const
{
  const double pi = 3.14159265358979323846;
  double x, y;
  if (this->Shape == ANNULUS)
  {
    const double radius = 1.0 + u, theta = 1.5 * pi * v;
    x = radius * std::cos(theta);
    y = radius * std::sin(theta);
  }
  else
  {
    const double angle = this->RotationZ * pi / 180.0;
    const double c = std::cos(angle), s = std::sin(angle);
    const double centre[2] = { 0.5 * this->Length[0], 0.5 * this->Length[1] };
    const double bx = u * this->Length[0] - centre[0], by = v * this->Length[1] - centre[1];
    x = centre[0] + c * bx - s * by;
    y = centre[1] + s * bx + c * by;
  }
  position[0] = x + this->Translation[0];
  position[1] = y + this->Translation[1];
  position[2] = w * this->Length[2] + this->Translation[2];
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
        double position[3];
        this->PlaceLattice(u, v, w, position);
        points->SetPoint(id, position);
      }
    }
  }

  if (this->MixedCells)
  {
    this->MakeMixedCells(output, points, scalars);
    return 1;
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
void vtkHexahedralLatticeSource::MakeMixedCells(
  vtkUnstructuredGrid* output, vtkPoints* points, vtkDoubleArray* scalars)
{
  const vtkIdType nx = std::max(this->Dimensions[0], 1), ny = std::max(this->Dimensions[1], 1),
                  nz = std::max(this->Dimensions[2], 1);
  const vtkIdType px = nx + 1, py = ny + 1;
  // A hexahedron's faces by its vertices, each turning outwards.
  static constexpr int Faces[6][4] = { { 0, 4, 7, 3 }, { 1, 2, 6, 5 }, { 0, 1, 5, 4 },
    { 3, 7, 6, 2 }, { 0, 3, 2, 1 }, { 4, 5, 6, 7 } };
  vtkNew<vtkCellArray> cells;
  vtkNew<vtkUnsignedCharArray> types;
  const auto add = [&](int type, std::initializer_list<vtkIdType> ids) {
    cells->InsertNextCell(ids);
    types->InsertNextValue(static_cast<unsigned char>(type));
  };
  for (vtkIdType k = 0; k < nz; ++k)
  {
    for (vtkIdType j = 0; j < ny; ++j)
    {
      for (vtkIdType i = 0; i < nx; ++i)
      {
        const vtkIdType p0 = i + px * (j + py * k);
        const vtkIdType h[8] = { p0, p0 + 1, p0 + 1 + px, p0 + px, p0 + px * py, p0 + 1 + px * py,
          p0 + 1 + px + px * py, p0 + px + px * py };
        if ((i + 2 * j) % 3 == 1)
        {
          // Two wedges in VTK's order: the triangle (0, 1, 2) turns away
          // from (3, 4, 5).
          add(VTK_WEDGE, { h[0], h[2], h[1], h[4], h[6], h[5] });
          add(VTK_WEDGE, { h[0], h[3], h[2], h[4], h[7], h[6] });
        }
        else if ((i + j + k) % 4 == 2)
        {
          // Six pyramids: each face, turned to face the centre, and the
          // centre; on the boundary, two tetrahedra.
          const double u = (i + 0.5) / nx, v = (j + 0.5) / ny, w = (k + 0.5) / nz;
          double position[3];
          this->PlaceLattice(u, v, w, position);
          const vtkIdType apex = points->InsertNextPoint(position);
          scalars->InsertNextValue(this->EvaluateField(u, v, w));
          const bool boundary[6] = { i == 0, i == nx - 1, j == 0, j == ny - 1, k == 0, k == nz - 1 };
          for (int f = 0; f < 6; ++f)
          {
            const vtkIdType b[4] = { h[Faces[f][3]], h[Faces[f][2]], h[Faces[f][1]], h[Faces[f][0]] };
            if (boundary[f])
            {
              add(VTK_TETRA, { b[0], b[1], b[2], apex });
              add(VTK_TETRA, { b[0], b[2], b[3], apex });
            }
            else
            {
              add(VTK_PYRAMID, { b[0], b[1], b[2], b[3], apex });
            }
          }
        }
        else
        {
          add(VTK_HEXAHEDRON, { h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7] });
        }
      }
    }
  }
  output->SetPoints(points);
  output->SetCells(types, cells);
  output->GetPointData()->SetScalars(scalars);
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
  os << indent << "MixedCells: " << this->MixedCells << "\n";
}
