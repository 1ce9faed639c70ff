cmake_minimum_required(VERSION 3.12)
project(HexRayCast VERSION 0.1.0 LANGUAGES C CXX)

include(GNUInstallDirs)
include(CTest)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

# Python wrapping of a VTK module requires shared libraries.
set(BUILD_SHARED_LIBS ON)

# Debian ships one VTK, the one inside ParaView 5.11; building against it lets
# the same library serve C++, Python and the ParaView plugin.
find_package(VTK 9.2 REQUIRED
  COMPONENTS
    CommonCore CommonDataModel CommonExecutionModel CommonMath CommonSystem CommonTransforms
    RenderingCore RenderingVolume RenderingOpenGL2 RenderingVolumeOpenGL2 glew
    FiltersCore FiltersGeneral FiltersModeling TestingRendering
    IOLegacy IOXML IOParallel IOImage
    Python WrappingPythonCore)

find_path(HEXRAYCAST_GLM_INCLUDE_DIR glm/glm.hpp REQUIRED)

# The float images' OpenEXR writer (vtkHexahedralEXRWriter): built where
# OpenEXR is found (Debian: libopenexr-dev), absent otherwise.
option(HEXRAYCAST_ENABLE_OPENEXR "Build vtkHexahedralEXRWriter (needs OpenEXR)" ON)
if (HEXRAYCAST_ENABLE_OPENEXR)
  find_package(OpenEXR CONFIG QUIET)
  if (NOT OpenEXR_FOUND)
    message(STATUS "OpenEXR not found: vtkHexahedralEXRWriter is not built.")
    set(HEXRAYCAST_ENABLE_OPENEXR OFF)
  endif ()
endif ()

set(HEXRAYCAST_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data"
  CACHE PATH "Folder with the shared sample meshes (hexa.vtk, bluntfin*.bin, ...)")

# Install the Python package where Debian's /usr/bin/python3 already looks, so
# `import hexraycast` works in a new shell without PYTHONPATH.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
set(HEXRAYCAST_PYTHON_SITE
  "${CMAKE_INSTALL_LIBDIR}/python3.${Python3_VERSION_MINOR}/dist-packages"
  CACHE STRING "Python site folder, relative to the install prefix")
if (CMAKE_INSTALL_LIBDIR MATCHES "^lib/")
  set(HEXRAYCAST_PYTHON_SITE "lib/python3.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "" FORCE)
endif ()

# Installed libraries find each other without ldconfig or LD_LIBRARY_PATH.
set(CMAKE_INSTALL_RPATH "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_BUILD_RPATH_USE_ORIGIN OFF)

# The module's tests are built with BUILD_TESTING (ENABLE_TESTS takes ON or
# OFF, not any true value).
if (BUILD_TESTING)
  set(hexraycast_enable_tests ON)
else ()
  set(hexraycast_enable_tests OFF)
endif ()
vtk_module_scan(
  MODULE_FILES        "${CMAKE_CURRENT_SOURCE_DIR}/Rendering/vtk.module"
  REQUEST_MODULES     HexRayCast::RenderingHexRayCast
  PROVIDES_MODULES    hexraycast_modules
  ENABLE_TESTS        "${hexraycast_enable_tests}")

# vtk_module_build adds the module's tests from <module folder>/
# <TEST_DIRECTORY_NAME>: the project's Testing/, next to Rendering/ (the
# Python and ParaView tests share its baselines). Their -D folder is the
# shared meshes' (not managed by ExternalData); their baselines are files in
# Testing/Data/Baseline, not content links, so the tests' DATA{} arguments
# name them in place: nothing is fetched and no data target is needed.
vtk_module_build(
  MODULES                    ${hexraycast_modules}
  INSTALL_EXPORT             HexRayCast
  ARCHIVE_DESTINATION        "${CMAKE_INSTALL_LIBDIR}"
  HEADERS_DESTINATION        "${CMAKE_INSTALL_INCLUDEDIR}/hexraycast"
  CMAKE_DESTINATION          "${CMAKE_INSTALL_LIBDIR}/cmake/HexRayCast"
  LICENSE_DESTINATION        "${CMAKE_INSTALL_DATAROOTDIR}/licenses/hexraycast"
  VERSION                    "${PROJECT_VERSION}"
  SOVERSION                  "1"
  TEST_DIRECTORY_NAME        "../Testing"
  TEST_INPUT_DATA_DIRECTORY  "${CMAKE_CURRENT_SOURCE_DIR}/Testing/Data"
  TEST_OUTPUT_DATA_DIRECTORY "${HEXRAYCAST_DATA_DIR}"
  TEST_OUTPUT_DIRECTORY      "${CMAKE_BINARY_DIR}/Testing/Temporary")
# vtk_module_build skips a module's tests without a word where one of its
# TEST_DEPENDS is not a target.
if (BUILD_TESTING AND NOT TARGET vtkRenderingHexRayCastCxxTests)
  message(FATAL_ERROR
    "The module's tests were not added: a module of its TEST_DEPENDS "
    "(Rendering/vtk.module) is missing from find_package(VTK).")
endif ()

vtk_module_wrap_python(
  MODULES             ${hexraycast_modules}
  TARGET              HexRayCast::Python
  PYTHON_PACKAGE      "hexraycast"
  MODULE_DESTINATION  "${HEXRAYCAST_PYTHON_SITE}"
  CMAKE_DESTINATION   "${CMAKE_INSTALL_LIBDIR}/cmake/HexRayCast"
  LIBRARY_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  INSTALL_EXPORT      HexRayCastPython
  BUILD_STATIC        OFF
  INSTALL_HEADERS     OFF)

add_subdirectory(Wrapping/Python)

# The ParaView plugin (Module/): the "Hexahedral Volume" representation. Built
# when ParaView's development files are found (Debian: paraview-dev). The
# components are named: without them ParaView's package asks for Qt.
find_package(ParaView 5.11 QUIET COMPONENTS RemotingViews RemotingServerManager)
option(HEXRAYCAST_BUILD_PARAVIEW_PLUGIN "Build the ParaView plugin (Module/)" "${ParaView_FOUND}")
if (HEXRAYCAST_BUILD_PARAVIEW_PLUGIN)
  if (NOT ParaView_FOUND)
    find_package(ParaView 5.11 REQUIRED COMPONENTS RemotingViews RemotingServerManager)
  endif ()
  # Where ParaView's own plugins go, relative to the library folder
  # (paraview-5.11/plugins); the plugin lands in HexRayCastPlugin/ below it, in the
  # build tree as in the install.
  set(HEXRAYCAST_PLUGIN_SUBDIR "${PARAVIEW_PLUGIN_SUBDIR}")
  paraview_plugin_scan(
    PLUGIN_FILES      "${CMAKE_CURRENT_SOURCE_DIR}/Module/paraview.plugin"
    ENABLE_BY_DEFAULT ON
    PROVIDES_PLUGINS  hexraycast_plugins)
  paraview_plugin_build(
    PLUGINS              ${hexraycast_plugins}
    TARGET               HexRayCast::ParaViewPlugins
    RUNTIME_DESTINATION  "${CMAKE_INSTALL_BINDIR}"
    LIBRARY_DESTINATION  "${CMAKE_INSTALL_LIBDIR}"
    LIBRARY_SUBDIRECTORY "${HEXRAYCAST_PLUGIN_SUBDIR}"
    INSTALL_EXPORT       HexRayCastParaViewPlugins
    CMAKE_DESTINATION    "${CMAKE_INSTALL_LIBDIR}/cmake/HexRayCast"
    INSTALL_HEADERS      OFF)
  set(HEXRAYCAST_PLUGIN_DIR
    "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/${HEXRAYCAST_PLUGIN_SUBDIR}/HexRayCastPlugin")
endif ()

# CMake package for C++ users: find_package(HexRayCast) then link
# HexRayCast::RenderingHexRayCast.
include(CMakePackageConfigHelpers)
configure_package_config_file(
  "${CMAKE_CURRENT_SOURCE_DIR}/CMake/HexRayCastConfig.cmake.in"
  "${CMAKE_CURRENT_BINARY_DIR}/HexRayCastConfig.cmake"
  INSTALL_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/HexRayCast")
write_basic_package_version_file(
  "${CMAKE_CURRENT_BINARY_DIR}/HexRayCastConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES
  "${CMAKE_CURRENT_BINARY_DIR}/HexRayCastConfig.cmake"
  "${CMAKE_CURRENT_BINARY_DIR}/HexRayCastConfigVersion.cmake"
  DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/HexRayCast")

# The plugin's tests (the module's own were added by vtk_module_build).
if (BUILD_TESTING AND HEXRAYCAST_BUILD_PARAVIEW_PLUGIN)
  add_subdirectory(Testing/ParaView)
endif ()
