set(cxx_tests
  TestHexahedralMeshPacking.cxx
  TestHexahedralIntegration.cxx
  TestHexahedralReferenceData.cxx
  TestHexahedralBadInput.cxx
  TestHexahedralRayCastMapperImage.cxx
  TestHexahedralRayCastMapperResources.cxx)
if (HEXRAYCAST_ENABLE_OPENEXR)
  list(APPEND cxx_tests TestHexahedralEXRWriter.cxx)
endif ()

create_test_sourcelist(cxx_test_sources HexRayCastCxxTests.cxx ${cxx_tests})
add_executable(HexRayCastCxxTests ${cxx_test_sources})
target_link_libraries(HexRayCastCxxTests
  PRIVATE
    HexRayCast::RenderingHexRayCast
    VTK::CommonCore VTK::CommonDataModel VTK::CommonTransforms VTK::FiltersCore
    VTK::FiltersGeneral VTK::FiltersModeling VTK::IOLegacy VTK::IOXML VTK::IOParallel
    VTK::RenderingCore VTK::RenderingVolume VTK::RenderingOpenGL2 VTK::TestingRendering
    VTK::glew VTK::opengl)
if (HEXRAYCAST_ENABLE_OPENEXR)
  target_link_libraries(HexRayCastCxxTests PRIVATE OpenEXR::OpenEXR)
endif ()
vtk_module_autoinit(TARGETS HexRayCastCxxTests MODULES VTK::RenderingOpenGL2)
target_include_directories(HexRayCastCxxTests
  PRIVATE "${PROJECT_SOURCE_DIR}/Rendering" "${HEXRAYCAST_GLM_INCLUDE_DIR}")
target_compile_definitions(HexRayCastCxxTests
  PRIVATE HEXRAYCAST_DATA_DIR="${HEXRAYCAST_DATA_DIR}")

set(baseline_dir "${PROJECT_SOURCE_DIR}/Testing/Data/Baseline")
file(MAKE_DIRECTORY "${CMAKE_BINARY_DIR}/Testing/Temporary")
foreach (test_file IN LISTS cxx_tests)
  get_filename_component(test_name "${test_file}" NAME_WE)
  add_test(NAME "HexRayCast.Cxx.${test_name}"
    COMMAND HexRayCastCxxTests ${test_name} -D "${HEXRAYCAST_DATA_DIR}"
            -V "${baseline_dir}/${test_name}.png" -T "${CMAKE_BINARY_DIR}/Testing/Temporary"
    WORKING_DIRECTORY "${CMAKE_BINARY_DIR}/Testing/Temporary")
endforeach ()

# The GLSL twins against their C++ twins, each in an OSMesa context: programs
# of their own, apart from VTK's OpenGL (libOSMesa provides the GL entry
# points), the C++ twins compiled in, not imported from the module's library.
find_library(HEXRAYCAST_OSMESA_LIBRARY NAMES OSMesa REQUIRED)
set(generated "${CMAKE_BINARY_DIR}/Rendering")
set_source_files_properties(
  "${generated}/vtkHexahedralRayIntegrationGLSL.cxx"
  "${generated}/vtkHexahedralIsoparametricGLSL.cxx"
  "${generated}/vtkHexahedralWalkGLSL.cxx"
  "${generated}/vtkHexahedralCellFrameGLSL.cxx"
  "${generated}/vtkHexahedralPrecisionDouble.cxx"
  "${generated}/vtkHexahedralPrecisionSingle.cxx"
  PROPERTIES GENERATED TRUE)

# hexraycast_add_osmesa_test(<test> <program> SOURCES <file>... [LIBRARIES <target>...]
#   [ARGUMENTS <argument>...]): HexRayCast.Cxx.<test>, the program built from
# <test>.cxx, the sources (from Rendering/, or generated there: the GLSL
# strings) and both precisions' declarations.
function (hexraycast_add_osmesa_test test program)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "" "SOURCES;LIBRARIES;ARGUMENTS")
  set(sources "${test}.cxx" "${generated}/vtkHexahedralPrecisionDouble.cxx"
    "${generated}/vtkHexahedralPrecisionSingle.cxx")
  foreach (source IN LISTS arg_SOURCES)
    if (source MATCHES "GLSL$")
      list(APPEND sources "${generated}/${source}.cxx")
    else ()
      list(APPEND sources "${PROJECT_SOURCE_DIR}/Rendering/${source}")
    endif ()
  endforeach ()
  add_executable(${program} ${sources})
  add_dependencies(${program} RenderingHexRayCast)
  target_include_directories(${program}
    PRIVATE "${PROJECT_SOURCE_DIR}/Rendering" "${generated}" "${HEXRAYCAST_GLM_INCLUDE_DIR}")
  target_compile_definitions(${program}
    PRIVATE VTKRENDERINGHEXRAYCAST_STATIC_DEFINE HEXRAYCAST_DATA_DIR="${HEXRAYCAST_DATA_DIR}")
  target_compile_options(${program}
    PRIVATE $<$<OR:$<CXX_COMPILER_ID:GNU>,$<CXX_COMPILER_ID:Clang>>:-ffp-contract=off>)
  target_link_libraries(${program}
    PRIVATE "${HEXRAYCAST_OSMESA_LIBRARY}" VTK::CommonCore VTK::RenderingCore ${arg_LIBRARIES})
  add_test(NAME "HexRayCast.Cxx.${test}" COMMAND ${program} ${arg_ARGUMENTS})
endfunction ()

# The integration kernels.
hexraycast_add_osmesa_test(TestHexahedralKernels HexRayCastKernelTests
  SOURCES vtkHexahedralRayIntegration.cxx vtkHexahedralRayIntegrationGLSL
  ARGUMENTS 100000)
# The isoparametric field's cell functions (vtkHexahedralIsoparametric.h, header only).
hexraycast_add_osmesa_test(TestHexahedralIsoparametric HexRayCastIsoparametricTests
  SOURCES vtkHexahedralIsoparametricGLSL
  ARGUMENTS 3000)
# The walk, on packed meshes (the packing compiled in too).
hexraycast_add_osmesa_test(TestHexahedralWalk HexRayCastWalkTests
  SOURCES vtkHexahedralLatticeSource.cxx vtkHexahedralMesh.cxx vtkHexahedralWalk.cxx
    vtkHexahedralWalkGLSL vtkHexahedralCellFrameGLSL
  LIBRARIES VTK::CommonDataModel VTK::FiltersCore VTK::IOLegacy VTK::IOXML VTK::IOParallel
  ARGUMENTS 4000 -D "${HEXRAYCAST_DATA_DIR}")
