// SPDX-License-Identifier: BSD-3-Clause
// Bad input gives a clear error or warning with the count and the first
// offending cell, never a crash, never a NaN, and never modifies the input.
#include "HexRayCastTestUtilities.h"

#include "vtkCamera.h"
#include "vtkCellArray.h"
#include "vtkCellData.h"
#include "vtkColorTransferFunction.h"
#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkHexahedralLatticeSource.h"
#include "vtkHexahedralMesh.h"
#include "vtkHexahedralReferenceMapper.h"
#include "vtkImageData.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPoints.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkXMLUnstructuredGridReader.h"

#include <string>

using namespace hexraycast_test;

namespace
{
vtkSmartPointer<vtkUnstructuredGrid> Lattice(int n = 3)
{
  vtkNew<vtkHexahedralLatticeSource> source;
  source->SetDimensions(n, n, n);
  source->Update();
  vtkSmartPointer<vtkUnstructuredGrid> grid = vtkSmartPointer<vtkUnstructuredGrid>::New();
  grid->DeepCopy(source->GetOutput());
  return grid;
}

vtkSmartPointer<vtkVolume> SimpleVolume()
{
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0.0, 1.0, 0.5, 0.2);
  color->AddRGBPoint(1.0, 0.2, 0.5, 1.0);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0.0, 0.2);
  opacity->AddPoint(1.0, 0.8);
  vtkNew<vtkVolumeProperty> property;
  property->SetColor(color);
  property->SetScalarOpacity(opacity);
  auto volume = vtkSmartPointer<vtkVolume>::New();
  volume->SetProperty(property);
  return volume;
}

// Renders a small image of `grid`; returns how many pixels are not finite.
int RenderAndCountNaN(vtkHexahedralReferenceMapper* mapper, vtkUnstructuredGrid* grid)
{
  double bounds[6] = { 0, 1, 0, 1, 0, 1 };
  if (grid && grid->GetNumberOfPoints() > 0)
  {
    grid->GetBounds(bounds);
  }
  vtkNew<vtkCamera> camera;
  camera->SetFocalPoint(0.5, 0.5, 0.5);
  camera->SetPosition(0.5 + 2.0, 0.5 - 3.0, 0.5 + 1.5);
  camera->SetClippingRange(0.1, 20.0);
  vtkNew<vtkImageData> image;
  vtkSmartPointer<vtkVolume> volume = SimpleVolume();
  mapper->RenderImage(volume, camera, 24, 24, image);
  vtkDataArray* rgba = image->GetPointData()->GetScalars();
  int bad = 0;
  for (vtkIdType i = 0; rgba && i < rgba->GetNumberOfTuples(); ++i)
  {
    for (int c = 0; c < 4; ++c)
    {
      bad += std::isfinite(rgba->GetComponent(i, c)) ? 0 : 1;
    }
  }
  return bad;
}

struct Outcome
{
  int Errors, Warnings, NaNPixels;
  std::string Text;
  vtkIdType Cells, Skipped;
};

Outcome Try(vtkUnstructuredGrid* grid, const char* arrayName = nullptr)
{
  vtkNew<MessageObserver> observer;
  vtkNew<vtkHexahedralReferenceMapper> mapper;
  observer->Watch(mapper);
  observer->Watch(mapper->GetMesh());
  if (grid)
  {
    mapper->SetInputData(grid);
  }
  if (arrayName)
  {
    mapper->SetScalarModeToUsePointFieldData();
    mapper->SelectScalarArray(arrayName);
  }
  const vtkMTimeType before = grid ? grid->GetMTime() : 0;
  const int nan = RenderAndCountNaN(mapper, grid);
  HRC_CHECK(!grid || grid->GetMTime() == before, "the input was modified");
  return { observer->Errors, observer->Warnings, nan, observer->ErrorText + observer->WarningText,
    mapper->GetMesh()->GetNumberOfCells(), mapper->GetMesh()->GetNumberOfSkippedCells() };
}

bool Mentions(const std::string& text, const std::string& what)
{
  return text.find(what) != std::string::npos;
}
} // namespace

int TestHexahedralBadInput(int argc, char* argv[])
{
  // No input, and an empty grid.
  {
    Outcome o = Try(nullptr);
    HRC_CHECK(o.Errors > 0 && o.NaNPixels == 0, "no input: " << o.Text);
    vtkNew<vtkUnstructuredGrid> empty;
    o = Try(empty);
    HRC_CHECK(o.Errors > 0 && o.NaNPixels == 0 && Mentions(o.Text, "no cells"), o.Text);
  }
  // No 3D cells at all: a triangle.
  {
    vtkNew<vtkUnstructuredGrid> triangles;
    vtkNew<vtkPoints> points;
    points->InsertNextPoint(0, 0, 0);
    points->InsertNextPoint(1, 0, 0);
    points->InsertNextPoint(0, 1, 0);
    triangles->SetPoints(points);
    const vtkIdType ids[3] = { 0, 1, 2 };
    triangles->InsertNextCell(VTK_TRIANGLE, 3, ids);
    vtkNew<vtkDoubleArray> s;
    s->SetNumberOfTuples(3);
    s->Fill(0.5);
    triangles->GetPointData()->SetScalars(s);
    const Outcome o = Try(triangles);
    HRC_CHECK(o.Errors > 0 && Mentions(o.Text, "no cells that can be rendered") &&
        Mentions(o.Text, "are not hexahedra, voxels, wedges, pyramids or tetrahedra") && o.NaNPixels == 0,
      o.Text);
  }
  // Mixed cells: notch_stress.vtk has 4 wedges among its 2188 hexahedra;
  // all list more points than their corners (their corners first).
  {
    vtkNew<vtkUnstructuredGridReader> reader;
    reader->SetFileName(DataFile(argc, argv, "notch_stress.vtk").c_str());
    reader->Update();
    vtkUnstructuredGrid* notch = reader->GetOutput();
    const Outcome o = Try(notch, "Nodal Stress-normed");
    HRC_CHECK(o.Errors == 0 && o.Skipped == 0 && o.Cells == 2192 &&
        Mentions(o.Text, "2192 cells list more points than their corners") &&
        Mentions(o.Text, "first: input cell 0") && !Mentions(o.Text, "negative Jacobian"),
      "notch: " << o.Cells << " packed, " << o.Skipped << " skipped: " << o.Text);
    HRC_CHECK(o.NaNPixels == 0, "notch: NaN pixels");
  }
  // No scalars; a cell array of the wrong size; cell scalars (a field
  // constant in each cell) and field data.
  {
    auto grid = Lattice();
    grid->GetPointData()->RemoveArray("scalars");
    Outcome o = Try(grid);
    HRC_CHECK(o.Errors > 0 && Mentions(o.Text, "No scalars selected") && o.NaNPixels == 0, o.Text);
  }
  {
    auto grid = Lattice();
    vtkNew<vtkHexahedralMesh> mesh;
    vtkNew<MessageObserver> observer;
    observer->Watch(mesh);
    mesh->Update(grid, grid->GetPointData()->GetArray("scalars"), 0, true);
    HRC_CHECK(observer->Errors > 0 && Mentions(observer->ErrorText, "as cell data it needs one per cell") &&
        mesh->GetNumberOfCells() == 0,
      "a point array taken as cell data: " << observer->ErrorText);

    vtkNew<vtkXMLUnstructuredGridReader> can;
    can->SetFileName(DataFile(argc, argv, "can.vtu").c_str());
    can->Update();
    vtkNew<vtkUnstructuredGrid> canGrid;
    canGrid->ShallowCopy(can->GetOutput());
    vtkNew<vtkHexahedralReferenceMapper> mapper;
    vtkNew<MessageObserver> cellObserver;
    cellObserver->Watch(mapper);
    mapper->SetInputData(canGrid);
    mapper->SetScalarModeToUseCellFieldData();
    mapper->SelectScalarArray("EQPS");
    vtkHexahedralMesh* packed = mapper->UpdateMesh();
    HRC_CHECK(cellObserver->Errors == 0 && packed->GetCellData() && packed->GetNumberOfCells() == 4800,
      "cell data: " << cellObserver->ErrorText);
    HRC_CHECK(RenderAndCountNaN(mapper, canGrid) == 0, "cell data: NaN pixels");

    vtkNew<vtkDoubleArray> field;
    field->SetName("time");
    field->InsertNextValue(1.0);
    canGrid->GetFieldData()->AddArray(field);
    // The mesh then reports that it has no scalars: its error is watched
    // too, not printed (a test's printed error fails it).
    cellObserver->Watch(mapper->GetMesh());
    mapper->SetScalarMode(VTK_SCALAR_MODE_USE_FIELD_DATA);
    mapper->SelectScalarArray("time");
    mapper->UpdateMesh();
    HRC_CHECK(cellObserver->Errors > 0 && Mentions(cellObserver->ErrorText, "is field data"),
      "field data: " << cellObserver->ErrorText);
  }
  // NaN scalars: the 8 cells around an interior point are skipped.
  {
    auto grid = Lattice(3);
    grid->GetPointData()->GetScalars()->SetTuple1(1 + 4 * (1 + 4 * 1), std::nan(""));
    const Outcome o = Try(grid);
    HRC_CHECK(o.Skipped == 8 && Mentions(o.Text, "8 cells have NaN") && o.NaNPixels == 0, o.Text);
  }
  // NaN coordinates and out-of-range point ids.
  {
    auto grid = Lattice(3);
    grid->GetPoints()->SetPoint(0, std::nan(""), 0.0, 0.0);
    vtkNew<vtkUnstructuredGrid> copy;
    copy->DeepCopy(grid);
    Outcome o = Try(copy);
    HRC_CHECK(o.Skipped == 1 && Mentions(o.Text, "non-finite point coordinates") && o.NaNPixels == 0,
      o.Text);
    auto wrong = Lattice(3);
    vtkIdType npts;
    const vtkIdType* pts;
    wrong->GetCellPoints(5, npts, pts);
    vtkIdType ids[8];
    std::copy(pts, pts + 8, ids);
    ids[3] = 100000;
    wrong->GetCells()->ReplaceCellAtId(5, 8, ids);
    o = Try(wrong);
    HRC_CHECK(o.Skipped == 1 && Mentions(o.Text, "out of range") &&
        Mentions(o.Text, "input cell 5") && o.NaNPixels == 0,
      o.Text);
  }
  // Repeated points, a flat cell and an inverted cell: packed, flagged, no NaN.
  {
    auto grid = Lattice(3);
    vtkIdType npts;
    const vtkIdType* pts;
    vtkIdType ids[8];
    // Cell 0: vertex 7 collapsed onto vertex 6.
    grid->GetCellPoints(0, npts, pts);
    std::copy(pts, pts + 8, ids);
    ids[7] = ids[6];
    grid->GetCells()->ReplaceCellAtId(0, 8, ids);
    // Cell 13: bottom and top the same points (zero volume).
    grid->GetCellPoints(13, npts, pts);
    std::copy(pts, pts + 8, ids);
    std::copy(ids, ids + 4, ids + 4);
    grid->GetCells()->ReplaceCellAtId(13, 8, ids);
    // Cell 26: bottom and top swapped (negative Jacobian).
    grid->GetCellPoints(26, npts, pts);
    std::copy(pts, pts + 8, ids);
    for (int i = 0; i < 4; ++i)
    {
      std::swap(ids[i], ids[i + 4]);
    }
    grid->GetCells()->ReplaceCellAtId(26, 8, ids);
    const Outcome o = Try(grid);
    HRC_CHECK(Mentions(o.Text, "repeated point ids") && Mentions(o.Text, "zero volume") &&
        Mentions(o.Text, "negative Jacobian") && Mentions(o.Text, "input cell 26") &&
        o.NaNPixels == 0 && o.Errors == 0,
      o.Text);
  }
  // A face shared by three cells (cell 0 listed twice), and a face that shares
  // only three of its points with its neighbour's (a duplicated point).
  {
    auto grid = Lattice(2);
    vtkIdType npts;
    const vtkIdType* pts;
    grid->GetCellPoints(0, npts, pts);
    std::vector<vtkIdType> ids(pts, pts + npts);
    grid->InsertNextCell(VTK_HEXAHEDRON, 8, ids.data());
    Outcome o = Try(grid);
    HRC_CHECK(Mentions(o.Text, "shared by more than two cells") && o.NaNPixels == 0, o.Text);

    // Cell 1 shares its face 0 (0, 4, 7, 3) with cell 0; its vertex 0 is
    // replaced by a copy `shift` away.
    const auto splitAt = [&](double shift) {
      auto split = Lattice(2);
      split->GetCellPoints(1, npts, pts);
      ids.assign(pts, pts + npts);
      double p[3];
      split->GetPoint(ids[0], p);
      p[0] += shift;
      const vtkIdType copy = split->GetPoints()->InsertNextPoint(p);
      split->GetPointData()->GetScalars()->InsertNextTuple1(
        split->GetPointData()->GetScalars()->GetTuple1(ids[0]));
      ids[0] = copy;
      split->GetCells()->ReplaceCellAtId(1, 8, ids.data());
      return split;
    };
    auto split = splitAt(1e-3);
    o = Try(split);
    HRC_CHECK(Mentions(o.Text, "share three of their four points") && o.NaNPixels == 0, o.Text);
    // The copy at the point's own position, as where blocks are appended
    // without merging their points: the face is matched as if it were merged.
    auto seam = splitAt(0.0);
    o = Try(seam);
    HRC_CHECK(Mentions(o.Text, "sit at the position of another") &&
        !Mentions(o.Text, "share three of their four points") && o.NaNPixels == 0,
      o.Text);
    vtkNew<vtkHexahedralMesh> mesh;
    mesh->Update(seam, seam->GetPointData()->GetScalars());
    HRC_CHECK(mesh->GetNumberOfMergedPoints() == 1 && mesh->GetCellNeighbor(1, 0) == 0 &&
        mesh->GetCellNeighbor(0, 1) == 1,
      "merged " << mesh->GetNumberOfMergedPoints() << ", neighbours " << mesh->GetCellNeighbor(1, 0)
                << " and " << mesh->GetCellNeighbor(0, 1));
    mesh->Update(split, split->GetPointData()->GetScalars());
    HRC_CHECK(mesh->GetNumberOfMergedPoints() == 0 && mesh->GetCellNeighbor(1, 0) == -1,
      "a point moved by 1e-3 is not merged");
  }
  return Result("TestHexahedralBadInput");
}
