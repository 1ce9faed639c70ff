# The module's tests, added by vtk_module_build (its TEST_DIRECTORY_NAME) with
# the module's TEST_DEPENDS: C++ (Cxx/) and Python (Python/), the baselines
# in Data/Baseline. The ParaView plugin's tests (ParaView/) are added with the
# plugin, from the project's CMakeLists.txt.
file(MAKE_DIRECTORY "${_vtk_build_TEST_OUTPUT_DIRECTORY}")
add_subdirectory(Cxx)
add_subdirectory(Python)
