set(python_site "${CMAKE_BINARY_DIR}/${HEXRAYCAST_PYTHON_SITE}")

# hexraycast_add_python_test(<name> SCRIPTS <script>... [PRINT] [ENVIRONMENT <var=value>...]):
# the pytest scripts as one test, HexRayCast.Python.<name>, run on the build
# tree's package with the shared data folder (as vtk_add_test_python adds a
# VTK module's Python tests); PRINT shows their output (pytest -s).
function (hexraycast_add_python_test name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "PRINT" "" "SCRIPTS;ENVIRONMENT")
  set(scripts)
  foreach (script IN LISTS arg_SCRIPTS)
    list(APPEND scripts "${CMAKE_CURRENT_SOURCE_DIR}/${script}")
  endforeach ()
  set(print)
  if (arg_PRINT)
    set(print -s)
  endif ()
  add_test(NAME "HexRayCast.Python.${name}"
    COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider ${print} ${scripts})
  set(environment "PYTHONPATH=${python_site}" "HEXRAYCAST_DATA_DIR=${HEXRAYCAST_DATA_DIR}"
    ${arg_ENVIRONMENT})
  set_tests_properties("HexRayCast.Python.${name}" PROPERTIES ENVIRONMENT "${environment}")
endfunction ()

hexraycast_add_python_test(Reference SCRIPTS test_reference.py test_render_window.py)
hexraycast_add_python_test(GPUMapper PRINT SCRIPTS test_gpu_mapper.py)
hexraycast_add_python_test(RenderModes PRINT SCRIPTS test_render_modes.py)
hexraycast_add_python_test(IsoSurfaces PRINT SCRIPTS test_isosurfaces.py)
hexraycast_add_python_test(CellData PRINT SCRIPTS test_cell_data.py)
hexraycast_add_python_test(Projection PRINT SCRIPTS test_projection.py)
hexraycast_add_python_test(MixedCells PRINT SCRIPTS test_mixed_cells.py)
hexraycast_add_python_test(FieldModel PRINT SCRIPTS test_field_model.py)
hexraycast_add_python_test(HardCases SCRIPTS test_hard_cases.py)
# Random valid and invalid meshes through both mappers (a sample; the README
# gives the long run).
hexraycast_add_python_test(Fuzz SCRIPTS test_fuzz.py ENVIRONMENT HEXRAYCAST_FUZZ_COUNT=40)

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

# The speed-against-error report, smoke version (one small jittered lattice, 64^2,
# a few configurations, both field models): the report's files exist and its
# numbers are finite and sane.
add_test(NAME HexRayCast.Python.SpeedErrorReportSmoke
  COMMAND "${Python3_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/Utilities/Benchmarks/SpeedErrorReport.py"
          --smoke --output "${CMAKE_BINARY_DIR}/SpeedErrorReportSmoke"
          --cache "${CMAKE_BINARY_DIR}/SpeedErrorReportSmoke/cache")
set_tests_properties(HexRayCast.Python.SpeedErrorReportSmoke PROPERTIES
  ENVIRONMENT "PYTHONPATH=${python_site};HEXRAYCAST_DATA_DIR=${HEXRAYCAST_DATA_DIR};VTK_SMP_BACKEND_IN_USE=STDThread"
  TIMEOUT 300)
