# The module's C++ tests, in one executable (VTK's rendering test driver):
# each test gets -D (the shared meshes, vtk_module_build's
# TEST_OUTPUT_DATA_DIRECTORY), -T (Testing/Temporary) and, unless NO_VALID,
# -V ../Data/Baseline/<test>.png; NO_DATA and NO_OUTPUT mark the tests that
# read no mesh and write no file.
set(test_sources
  TestHexahedralMeshPacking.cxx,NO_VALID,NO_OUTPUT
  TestHexahedralIntegration.cxx,NO_DATA,NO_VALID,NO_OUTPUT
  TestHexahedralReferenceData.cxx,NO_VALID,NO_OUTPUT
  TestHexahedralBadInput.cxx,NO_VALID,NO_OUTPUT
  TestHexahedralRayCastMapperImage.cxx
  TestHexahedralRayCastMapperResources.cxx,NO_DATA,NO_VALID,NO_OUTPUT)
if (HEXRAYCAST_ENABLE_OPENEXR)
  list(APPEND test_sources
    TestHexahedralEXRWriter.cxx,NO_DATA,NO_VALID)
endif ()

vtk_add_test_cxx(vtkRenderingHexRayCastCxxTests tests ${test_sources})
# DISABLE_FLOATING_POINT_EXCEPTIONS: in debug builds VTK's driver would trap
# division by zero and invalid operations, which the module computes with on
# purpose (a ray's inverse direction is infinite along an axis it does not
# move on: the boundary hierarchy's slab test) and which Mesa's llvmpipe
# raises in the GL calls.
vtk_test_cxx_executable(vtkRenderingHexRayCastCxxTests tests
  RENDERING_FACTORY DISABLE_FLOATING_POINT_EXCEPTIONS)
# The tests include glm, which the module uses privately (its own private
# headers are on its build tree's include path). Run by hand without -D, a
# test reads the shared meshes from the configured folder.
target_include_directories(vtkRenderingHexRayCastCxxTests
  PRIVATE "${HEXRAYCAST_GLM_INCLUDE_DIR}")
target_compile_definitions(vtkRenderingHexRayCastCxxTests
  PRIVATE HEXRAYCAST_DATA_DIR="${HEXRAYCAST_DATA_DIR}")
if (HEXRAYCAST_ENABLE_OPENEXR)
  # OpenEXR is no VTK module, so not a TEST_DEPENDS: the test reads the file
  # back with the library itself.
  target_link_libraries(vtkRenderingHexRayCastCxxTests PRIVATE OpenEXR::OpenEXR)
endif ()

# The GLSL twins against their C++ twins, each in an OSMesa context. They are
# registered with vtk_add_test_cxx like the tests above, but their executable
# cannot be vtk_test_cxx_executable's: that always links the module's library
# and its TEST_DEPENDS, VTK's OpenGL among them (libGL, GLEW, the render
# window factories), while these programs take every GL entry point from
# libOSMesa (no X server, no VTK window) and compile the C++ twins in from
# Rendering/ (VTKRENDERINGHEXRAYCAST_STATIC_DEFINE): the library would put a
# second GL and a second copy of the twins in the process. A plain
# create_test_sourcelist driver, linked to the few VTK libraries that the
# tests (the walk's mesh readers) and the compiled-in sources use.
find_library(HEXRAYCAST_OSMESA_LIBRARY NAMES OSMesa REQUIRED)
set(generated "${CMAKE_BINARY_DIR}/Rendering")
set(osmesa_generated_sources
  vtkHexahedralRayIntegrationGLSL.cxx
  vtkHexahedralIsoparametricGLSL.cxx
  vtkHexahedralWalkGLSL.cxx
  vtkHexahedralCellFrameGLSL.cxx
  vtkHexahedralPrecisionDouble.cxx
  vtkHexahedralPrecisionSingle.cxx)
list(TRANSFORM osmesa_generated_sources PREPEND "${generated}/")
set_source_files_properties(${osmesa_generated_sources} PROPERTIES GENERATED TRUE)
set(osmesa_module_sources
  vtkHexahedralLatticeSource.cxx
  vtkHexahedralMesh.cxx
  vtkHexahedralRayIntegration.cxx
  vtkHexahedralWalk.cxx)
list(TRANSFORM osmesa_module_sources PREPEND "${PROJECT_SOURCE_DIR}/Rendering/")

# TestHexahedralKernels: the integration kernels, on 10^5 segments.
# TestHexahedralIsoparametric: the isoparametric field's cell functions
# (vtkHexahedralIsoparametric.h, header only), on 3000 cells.
# TestHexahedralWalk: the walk on packed meshes, 4000 rays a mesh.
set(TestHexahedralKernels_ARGS 100000)
set(TestHexahedralIsoparametric_ARGS 3000)
set(TestHexahedralWalk_ARGS 4000)
vtk_add_test_cxx(vtkRenderingHexRayCastOSMesaTests osmesa_tests
  TestHexahedralKernels.cxx,NO_DATA,NO_VALID,NO_OUTPUT
  TestHexahedralIsoparametric.cxx,NO_DATA,NO_VALID,NO_OUTPUT
  TestHexahedralWalk.cxx,NO_VALID,NO_OUTPUT)
create_test_sourcelist(osmesa_test_sources vtkRenderingHexRayCastOSMesaTests.cxx
  ${osmesa_tests})
add_executable(vtkRenderingHexRayCastOSMesaTests
  ${osmesa_test_sources} ${osmesa_module_sources} ${osmesa_generated_sources})
# The generated GLSL strings are written when the module is built.
add_dependencies(vtkRenderingHexRayCastOSMesaTests RenderingHexRayCast)
target_include_directories(vtkRenderingHexRayCastOSMesaTests
  PRIVATE "${PROJECT_SOURCE_DIR}/Rendering" "${generated}" "${HEXRAYCAST_GLM_INCLUDE_DIR}")
target_compile_definitions(vtkRenderingHexRayCastOSMesaTests
  PRIVATE VTKRENDERINGHEXRAYCAST_STATIC_DEFINE HEXRAYCAST_DATA_DIR="${HEXRAYCAST_DATA_DIR}")
# As the module: no fused multiply-adds, so the C++ twins round as the
# library's code and the GLSL twins (precise) do.
target_compile_options(vtkRenderingHexRayCastOSMesaTests
  PRIVATE $<$<OR:$<CXX_COMPILER_ID:GNU>,$<CXX_COMPILER_ID:Clang>>:-ffp-contract=off>)
target_link_libraries(vtkRenderingHexRayCastOSMesaTests
  PRIVATE
    "${HEXRAYCAST_OSMESA_LIBRARY}"
    VTK::CommonCore VTK::CommonDataModel VTK::RenderingCore
    VTK::FiltersCore VTK::IOLegacy VTK::IOXML VTK::IOParallel)
