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

# The GLSL kernels against their C++ twin, in an OSMesa context: a program of
# its own, apart from VTK's OpenGL (libOSMesa provides the GL entry points).
find_library(HEXRAYCAST_OSMESA_LIBRARY NAMES OSMesa REQUIRED)
set(generated "${CMAKE_BINARY_DIR}/Rendering")
add_executable(HexRayCastKernelTests
  TestHexahedralKernels.cxx
  "${PROJECT_SOURCE_DIR}/Rendering/vtkHexahedralRayIntegration.cxx"
  "${generated}/vtkHexahedralRayIntegrationGLSL.cxx"
  "${generated}/vtkHexahedralPrecisionDouble.cxx"
  "${generated}/vtkHexahedralPrecisionSingle.cxx")
set_source_files_properties(
  "${generated}/vtkHexahedralRayIntegrationGLSL.cxx"
  "${generated}/vtkHexahedralPrecisionDouble.cxx"
  "${generated}/vtkHexahedralPrecisionSingle.cxx"
  PROPERTIES GENERATED TRUE)
add_dependencies(HexRayCastKernelTests RenderingHexRayCast)
target_include_directories(HexRayCastKernelTests
  PRIVATE "${PROJECT_SOURCE_DIR}/Rendering" "${generated}" "${HEXRAYCAST_GLM_INCLUDE_DIR}")
# The C++ twin is compiled in, not imported from the module's library.
target_compile_definitions(HexRayCastKernelTests PRIVATE VTKRENDERINGHEXRAYCAST_STATIC_DEFINE)
target_link_libraries(HexRayCastKernelTests
  PRIVATE "${HEXRAYCAST_OSMESA_LIBRARY}" VTK::CommonCore VTK::RenderingCore)
add_test(NAME HexRayCast.Cxx.TestHexahedralKernels COMMAND HexRayCastKernelTests 100000)

# The GLSL walk against its C++ twin, in an OSMesa context as above; the
# packing and the C++ walk are compiled in.
add_executable(HexRayCastWalkTests
  TestHexahedralWalk.cxx
  "${PROJECT_SOURCE_DIR}/Rendering/vtkHexahedralLatticeSource.cxx"
  "${PROJECT_SOURCE_DIR}/Rendering/vtkHexahedralMesh.cxx"
  "${PROJECT_SOURCE_DIR}/Rendering/vtkHexahedralWalk.cxx"
  "${generated}/vtkHexahedralWalkGLSL.cxx"
  "${generated}/vtkHexahedralCellFrameGLSL.cxx"
  "${generated}/vtkHexahedralPrecisionDouble.cxx"
  "${generated}/vtkHexahedralPrecisionSingle.cxx")
set_source_files_properties("${generated}/vtkHexahedralWalkGLSL.cxx"
  "${generated}/vtkHexahedralCellFrameGLSL.cxx" PROPERTIES GENERATED TRUE)
add_dependencies(HexRayCastWalkTests RenderingHexRayCast)
target_include_directories(HexRayCastWalkTests
  PRIVATE "${PROJECT_SOURCE_DIR}/Rendering" "${generated}" "${HEXRAYCAST_GLM_INCLUDE_DIR}")
target_compile_definitions(HexRayCastWalkTests
  PRIVATE VTKRENDERINGHEXRAYCAST_STATIC_DEFINE HEXRAYCAST_DATA_DIR="${HEXRAYCAST_DATA_DIR}")
target_compile_options(HexRayCastWalkTests
  PRIVATE $<$<OR:$<CXX_COMPILER_ID:GNU>,$<CXX_COMPILER_ID:Clang>>:-ffp-contract=off>)
target_link_libraries(HexRayCastWalkTests
  PRIVATE "${HEXRAYCAST_OSMESA_LIBRARY}" VTK::CommonCore VTK::CommonDataModel VTK::FiltersCore
    VTK::IOLegacy VTK::IOXML VTK::IOParallel VTK::RenderingCore)
add_test(NAME HexRayCast.Cxx.TestHexahedralWalk COMMAND HexRayCastWalkTests 4000 -D "${HEXRAYCAST_DATA_DIR}")
