// SPDX-License-Identifier: BSD-3-Clause
// Helpers shared by the module's C++ tests: checks that count failures,
// an observer of VTK errors and warnings, and loaders for the shared meshes.
#ifndef HexRayCastTestUtilities_h
#define HexRayCastTestUtilities_h

#include "vtkAppendFilter.h"
#include "vtkColorTransferFunction.h"
#include "vtkPiecewiseFunction.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkCommand.h"
#include "vtkDataSet.h"
#include "vtkMultiBlockDataSet.h"
#include "vtkMultiBlockPLOT3DReader.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkSmartPointer.h"
#include "vtkUnstructuredGrid.h"
#include "vtkUnstructuredGridReader.h"
#include "vtksys/SystemTools.hxx"

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>

namespace hexraycast_test
{
inline int& Failures()
{
  static int failures = 0;
  return failures;
}

#define HRC_CHECK(condition, message)                                                              \
  do                                                                                               \
  {                                                                                                \
    if (!(condition))                                                                              \
    {                                                                                              \
      std::cerr << __FILE__ << ":" << __LINE__ << ": check failed: " << #condition << ": "        \
                << message << std::endl;                                                           \
      ++hexraycast_test::Failures();                                                               \
    }                                                                                              \
  } while (false)

/// Records the text of every error and warning an object emits.
class MessageObserver : public vtkCommand
{
public:
  static MessageObserver* New() { return new MessageObserver; }
  void Execute(vtkObject*, unsigned long event, void* data) override
  {
    const std::string text = data ? static_cast<const char*>(data) : "";
    if (event == vtkCommand::ErrorEvent)
    {
      ++this->Errors;
      this->ErrorText += text;
    }
    else if (event == vtkCommand::WarningEvent)
    {
      ++this->Warnings;
      this->WarningText += text;
    }
  }
  void Watch(vtkObject* object)
  {
    object->AddObserver(vtkCommand::ErrorEvent, this);
    object->AddObserver(vtkCommand::WarningEvent, this);
  }
  void Reset()
  {
    this->Errors = this->Warnings = 0;
    this->ErrorText.clear();
    this->WarningText.clear();
  }
  int Errors = 0;
  int Warnings = 0;
  std::string ErrorText;
  std::string WarningText;
};

inline std::string DataFile(int argc, char* argv[], const std::string& name)
{
  std::string folder = HEXRAYCAST_DATA_DIR;
  for (int i = 1; i + 1 < argc; ++i)
  {
    if (std::string(argv[i]) == "-D")
    {
      folder = argv[i + 1];
    }
  }
  const std::string path = folder + "/" + name;
  if (!vtksys::SystemTools::FileExists(path, true))
  {
    // A reader given a missing file hands back an empty grid, and the test
    // would then crash on it: say what is missing instead.
    std::cerr << "test data not found: " << path
              << " (the shared meshes are expected in ../shared/data, or pass -D <folder>)"
              << std::endl;
    std::exit(EXIT_FAILURE);
  }
  return path;
}

inline vtkSmartPointer<vtkUnstructuredGrid> ReadHexa(int argc, char* argv[])
{
  vtkNew<vtkUnstructuredGridReader> reader;
  reader->SetFileName(DataFile(argc, argv, "hexa.vtk").c_str());
  reader->Update();
  vtkSmartPointer<vtkUnstructuredGrid> grid = reader->GetOutput();
  grid->GetPointData()->SetActiveScalars("scalars");
  return grid;
}

inline vtkSmartPointer<vtkUnstructuredGrid> ReadPlot3D(int argc, char* argv[], const std::string& stem)
{
  vtkNew<vtkMultiBlockPLOT3DReader> reader;
  reader->SetXYZFileName(DataFile(argc, argv, stem + "xyz.bin").c_str());
  reader->SetQFileName(DataFile(argc, argv, stem + "q.bin").c_str());
  reader->SetScalarFunctionNumber(100); // Density
  reader->Update();
  vtkNew<vtkAppendFilter> append;
  append->AddInputData(vtkDataSet::SafeDownCast(reader->GetOutput()->GetBlock(0)));
  append->Update();
  vtkSmartPointer<vtkUnstructuredGrid> grid = append->GetOutput();
  grid->GetPointData()->SetActiveScalars("Density");
  return grid;
}

/// A volume with a blue-white-red colour map and an opacity ramp over the
/// grid's active scalars.
inline vtkSmartPointer<vtkVolume> RampVolume(vtkUnstructuredGrid* grid, double unitDistance)
{
  double range[2];
  grid->GetPointData()->GetScalars()->GetRange(range);
  const double span = range[1] - range[0];
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(range[0], 0.23, 0.30, 0.75);
  color->AddRGBPoint(range[0] + 0.5 * span, 0.87, 0.87, 0.87);
  color->AddRGBPoint(range[1], 0.71, 0.02, 0.15);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(range[0], 0.0);
  opacity->AddPoint(range[0] + 0.3 * span, 0.2);
  opacity->AddPoint(range[0] + 0.7 * span, 0.5);
  opacity->AddPoint(range[1], 0.9);
  auto volume = vtkSmartPointer<vtkVolume>::New();
  volume->GetProperty()->SetColor(color);
  volume->GetProperty()->SetScalarOpacity(opacity);
  volume->GetProperty()->SetScalarOpacityUnitDistance(unitDistance);
  return volume;
}

inline int Result(const char* name)
{
  if (Failures() == 0)
  {
    std::cout << name << ": all checks passed" << std::endl;
    return EXIT_SUCCESS;
  }
  std::cerr << name << ": " << Failures() << " checks failed" << std::endl;
  return EXIT_FAILURE;
}
} // namespace hexraycast_test

#endif
