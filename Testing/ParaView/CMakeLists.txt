# The plugin in pvbatch (serial, cell data, two MPI ranks), driven by pytest
# from Debian's Python with the build tree's hexraycast and plugin.
find_program(HEXRAYCAST_PVBATCH pvbatch REQUIRED)
find_program(HEXRAYCAST_MPIEXEC mpiexec REQUIRED)
set(python_site "${CMAKE_BINARY_DIR}/${HEXRAYCAST_PYTHON_SITE}")
set(plugin "${HEXRAYCAST_PLUGIN_DIR}/HexRayCastPlugin.so")
set(output "${CMAKE_CURRENT_BINARY_DIR}/output")
file(MAKE_DIRECTORY "${output}")

add_test(NAME HexRayCast.ParaView.Plugin
  COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider -s
          "${CMAKE_CURRENT_SOURCE_DIR}/test_paraview_plugin.py")
set_tests_properties(HexRayCast.ParaView.Plugin PROPERTIES
  ENVIRONMENT "PYTHONPATH=${python_site};HEXRAYCAST_DATA_DIR=${HEXRAYCAST_DATA_DIR};HEXRAYCAST_PLUGIN=${plugin};PVBATCH=${HEXRAYCAST_PVBATCH};MPIEXEC=${HEXRAYCAST_MPIEXEC};HEXRAYCAST_TEST_OUTPUT=${output}"
  TIMEOUT 900)
