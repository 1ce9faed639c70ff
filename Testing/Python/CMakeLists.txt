set(python_site "${CMAKE_BINARY_DIR}/${HEXRAYCAST_PYTHON_SITE}")

# The build tree's package, with the shared data folder.
add_test(NAME HexRayCast.Python.Reference
  COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider
          "${CMAKE_CURRENT_SOURCE_DIR}/test_reference.py"
          "${CMAKE_CURRENT_SOURCE_DIR}/test_render_window.py")

add_test(NAME HexRayCast.Python.GPUMapper
  COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider -s
          "${CMAKE_CURRENT_SOURCE_DIR}/test_gpu_mapper.py")
set_tests_properties(HexRayCast.Python.GPUMapper PROPERTIES
  ENVIRONMENT "PYTHONPATH=${python_site};HEXRAYCAST_DATA_DIR=${HEXRAYCAST_DATA_DIR}")
set_tests_properties(HexRayCast.Python.Reference PROPERTIES
  ENVIRONMENT "PYTHONPATH=${python_site};HEXRAYCAST_DATA_DIR=${HEXRAYCAST_DATA_DIR}")

add_test(NAME HexRayCast.Python.RenderModes
  COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider -s
          "${CMAKE_CURRENT_SOURCE_DIR}/test_render_modes.py")
set_tests_properties(HexRayCast.Python.RenderModes PROPERTIES
  ENVIRONMENT "PYTHONPATH=${python_site};HEXRAYCAST_DATA_DIR=${HEXRAYCAST_DATA_DIR}")

add_test(NAME HexRayCast.Python.IsoSurfaces
  COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider -s
          "${CMAKE_CURRENT_SOURCE_DIR}/test_isosurfaces.py")
set_tests_properties(HexRayCast.Python.IsoSurfaces PROPERTIES
  ENVIRONMENT "PYTHONPATH=${python_site};HEXRAYCAST_DATA_DIR=${HEXRAYCAST_DATA_DIR}")

add_test(NAME HexRayCast.Python.CellData
  COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider -s
          "${CMAKE_CURRENT_SOURCE_DIR}/test_cell_data.py")
set_tests_properties(HexRayCast.Python.CellData PROPERTIES
  ENVIRONMENT "PYTHONPATH=${python_site};HEXRAYCAST_DATA_DIR=${HEXRAYCAST_DATA_DIR}")

add_test(NAME HexRayCast.Python.Projection
  COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider -s
          "${CMAKE_CURRENT_SOURCE_DIR}/test_projection.py")
set_tests_properties(HexRayCast.Python.Projection PROPERTIES
  ENVIRONMENT "PYTHONPATH=${python_site};HEXRAYCAST_DATA_DIR=${HEXRAYCAST_DATA_DIR}")

add_test(NAME HexRayCast.Python.MixedCells
  COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider -s
          "${CMAKE_CURRENT_SOURCE_DIR}/test_mixed_cells.py")
set_tests_properties(HexRayCast.Python.MixedCells PROPERTIES
  ENVIRONMENT "PYTHONPATH=${python_site};HEXRAYCAST_DATA_DIR=${HEXRAYCAST_DATA_DIR}")

add_test(NAME HexRayCast.Python.FieldModel
  COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider -s
          "${CMAKE_CURRENT_SOURCE_DIR}/test_field_model.py")
set_tests_properties(HexRayCast.Python.FieldModel PROPERTIES
  ENVIRONMENT "PYTHONPATH=${python_site};HEXRAYCAST_DATA_DIR=${HEXRAYCAST_DATA_DIR}")

add_test(NAME HexRayCast.Python.HardCases
  COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider
          "${CMAKE_CURRENT_SOURCE_DIR}/test_hard_cases.py")
set_tests_properties(HexRayCast.Python.HardCases PROPERTIES
  ENVIRONMENT "PYTHONPATH=${python_site};HEXRAYCAST_DATA_DIR=${HEXRAYCAST_DATA_DIR}")

# Random valid and invalid meshes through both mappers (a sample; the README
# gives the long run).
add_test(NAME HexRayCast.Python.Fuzz
  COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider
          "${CMAKE_CURRENT_SOURCE_DIR}/test_fuzz.py")
set_tests_properties(HexRayCast.Python.Fuzz PROPERTIES
  ENVIRONMENT "PYTHONPATH=${python_site};HEXRAYCAST_DATA_DIR=${HEXRAYCAST_DATA_DIR};HEXRAYCAST_FUZZ_COUNT=40")

# The installed package and CMake package, as a user gets them after the
# README's setup: a clean environment, nothing set by hand.
add_test(NAME HexRayCast.Installed.PythonImport
  COMMAND env -i "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/check_installed.py"
          "${CMAKE_INSTALL_PREFIX}")
add_test(NAME HexRayCast.Installed.CxxExample
  COMMAND "${CMAKE_COMMAND}"
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/Examples/Cxx
    -DBINARY_DIR=${CMAKE_BINARY_DIR}/InstalledCxxExample
    -DPREFIX=${CMAKE_INSTALL_PREFIX}
    -DGENERATOR=${CMAKE_GENERATOR}
    -P "${CMAKE_CURRENT_SOURCE_DIR}/BuildInstalledExample.cmake")
set_tests_properties(HexRayCast.Installed.PythonImport HexRayCast.Installed.CxxExample
  PROPERTIES LABELS installed)

# The speed-against-error report, smoke version (one small lattice, 64^2, a few
# configurations): the report's files exist and its numbers are finite and sane.
add_test(NAME HexRayCast.Python.SpeedErrorReportSmoke
  COMMAND "${Python3_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/Utilities/Benchmarks/SpeedErrorReport.py"
          --smoke --output "${CMAKE_BINARY_DIR}/SpeedErrorReportSmoke"
          --cache "${CMAKE_BINARY_DIR}/SpeedErrorReportSmoke/cache")
set_tests_properties(HexRayCast.Python.SpeedErrorReportSmoke PROPERTIES
  ENVIRONMENT "PYTHONPATH=${python_site};HEXRAYCAST_DATA_DIR=${HEXRAYCAST_DATA_DIR};VTK_SMP_BACKEND_IN_USE=STDThread"
  TIMEOUT 300)
