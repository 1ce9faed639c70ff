set(python_site "${CMAKE_BINARY_DIR}/${HEXRAYCAST_PYTHON_SITE}")

# The module's Python tests are pytest files, registered with
# vtk_add_test_python. It runs `<python> <args> <file> -D <data> -B <baselines>
# -T <temporary>`, <python> and <args> from the two variables it reads for
# them: Debian's interpreter (the one VTK is built for; an installed ParaView
# has no vtkpython) and pytest, whose conftest.py takes VTK's -D, -B and -T
# (pytest's own -V is its version). NO_RT: the tests compare several
# scenes each (<test>_<scene>.png), so they get the baselines' folder (-B), not
# one baseline (-V) for VTK's rtImageTest.py, which an installed VTK lacks.
set(_vtk_testing_python_exe "${Python3_EXECUTABLE}")
set(_vtk_test_python_args
  -m pytest -q -p no:cacheprovider --rootdir "${CMAKE_CURRENT_SOURCE_DIR}")

# The tests whose output (pytest -s) the documentation quotes.
vtk_add_test_python(NO_RT -s
  TestGPUMapper,test_gpu_mapper.py
  TestRenderModes,test_render_modes.py,NO_VALID
  TestIsoSurfaces,test_isosurfaces.py
  TestCellData,test_cell_data.py,NO_VALID
  TestProjection,test_projection.py
  TestMixedCells,test_mixed_cells.py,NO_VALID
  TestFieldModel,test_field_model.py,NO_VALID)
vtk_add_test_python(NO_RT
  TestReference,test_reference.py,NO_VALID
  TestRenderWindow,test_render_window.py,NO_VALID
  TestHardCases,test_hard_cases.py,NO_VALID
  TestFuzz,test_fuzz.py,NO_VALID)

# They import the build tree's package.
foreach (test IN ITEMS GPUMapper RenderModes IsoSurfaces CellData Projection MixedCells
                       FieldModel Reference RenderWindow HardCases Fuzz)
  set_property(TEST "${_vtk_build_test}Python-Test${test}" APPEND
    PROPERTY ENVIRONMENT "PYTHONPATH=${python_site}")
endforeach ()
# Random valid and invalid meshes through both mappers: a sample
# (Documentation/HardCases.md gives the long run).
set_property(TEST "${_vtk_build_test}Python-TestFuzz" APPEND
  PROPERTY ENVIRONMENT "HEXRAYCAST_FUZZ_COUNT=40")

# The speed-against-error report, smoke version (one small jittered lattice,
# 64^2, a few configurations, both field models): the report's files exist and
# its numbers are finite and sane. A script with its own arguments outside this
# folder, not a test file of the module: plain add_test.
add_test(NAME HexRayCast.Python.SpeedErrorReportSmoke
  COMMAND "${Python3_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/Utilities/Benchmarks/SpeedErrorReport.py"
          --smoke --output "${CMAKE_BINARY_DIR}/SpeedErrorReportSmoke"
          --cache "${CMAKE_BINARY_DIR}/SpeedErrorReportSmoke/cache")
set_tests_properties(HexRayCast.Python.SpeedErrorReportSmoke PROPERTIES
  ENVIRONMENT "PYTHONPATH=${python_site};HEXRAYCAST_DATA_DIR=${HEXRAYCAST_DATA_DIR};VTK_SMP_BACKEND_IN_USE=STDThread"
  TIMEOUT 300)

# The GPU check (Utilities/Benchmarks/gpu-check.sh), smoke version: one mesh at
# 48^2 on this machine's OpenGL, so that the script writes its tables, its
# verdict and its summary the first time a GPU machine runs it. Which path is
# faster is measured there, not asserted here.
add_test(NAME HexRayCast.Python.GPUCheckSmoke
  COMMAND bash -c "out=\"$1\"; rm -rf \"$out\"; \"$2\" \"$out\" >/dev/null && r=\"$out/gpu-check.md\" && grep -q '^card (nvidia-smi): ' \"$r\" && grep -q '^| this mapper, gpu (GPU)' \"$r\" && grep -q '^| vtkProjectedTetrahedraMapper' \"$r\" && grep -q '^Verdict (notch 48x48' \"$r\" && grep -Eq '^Default picked the faster path in [01] of 1 [(]case, size[)] pairs measured' \"$r\" && grep -q '^Total wall time: ' \"$r\" || { cat \"$r\"; exit 1; }"
          gpu-check "${CMAKE_BINARY_DIR}/GPUCheckSmoke" "${PROJECT_SOURCE_DIR}/Utilities/Benchmarks/gpu-check.sh")
set_tests_properties(HexRayCast.Python.GPUCheckSmoke PROPERTIES
  ENVIRONMENT "PYTHONPATH=${python_site};HEXRAYCAST_DATA_DIR=${HEXRAYCAST_DATA_DIR};HEXRAYCAST_GPU_CHECK_MESHES=notch;HEXRAYCAST_GPU_CHECK_SIZES=48"
  TIMEOUT 300)

# The installed package and CMake package, as a user gets them after the
# README's setup: a clean environment, nothing set by hand. They test the
# install, not the build tree: plain add_test, label `installed`. Where the
# interpreter does not search the prefix's site folder by itself (Debian's
# searches /usr/local's and /usr's, not others), the check is given it on
# PYTHONPATH, as its user would set it.
set(installed_site "${CMAKE_INSTALL_PREFIX}/${HEXRAYCAST_PYTHON_SITE}")
execute_process(
  COMMAND env -i "${Python3_EXECUTABLE}" -c
    "import os, site, sys; print(os.path.normpath(sys.argv[1]) in [os.path.normpath(p) for p in site.getsitepackages()])"
    "${installed_site}"
  OUTPUT_VARIABLE installed_site_searched
  OUTPUT_STRIP_TRAILING_WHITESPACE)
set(installed_environment)
if (NOT installed_site_searched STREQUAL "True")
  set(installed_environment "PYTHONPATH=${installed_site}")
endif ()
add_test(NAME HexRayCast.Installed.PythonImport
  COMMAND env -i ${installed_environment} "${Python3_EXECUTABLE}"
          "${CMAKE_CURRENT_SOURCE_DIR}/check_installed.py" "${CMAKE_INSTALL_PREFIX}")
add_test(NAME HexRayCast.Installed.CxxExample
  COMMAND "${CMAKE_COMMAND}"
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/Examples/Cxx
    -DBINARY_DIR=${CMAKE_BINARY_DIR}/InstalledCxxExample
    -DPREFIX=${CMAKE_INSTALL_PREFIX}
    -DGENERATOR=${CMAKE_GENERATOR}
    -P "${CMAKE_CURRENT_SOURCE_DIR}/BuildInstalledExample.cmake")
set_tests_properties(HexRayCast.Installed.PythonImport HexRayCast.Installed.CxxExample
  PROPERTIES LABELS installed)
