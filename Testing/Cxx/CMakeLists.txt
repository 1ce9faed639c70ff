set(cxx_tests
  TestHexahedralMeshPacking.cxx
  TestHexahedralIntegration.cxx
  TestHexahedralReferenceData.cxx
  TestHexahedralBadInput.cxx)

create_test_sourcelist(cxx_test_sources HexRayCastCxxTests.cxx ${cxx_tests})
add_executable(HexRayCastCxxTests ${cxx_test_sources})
target_link_libraries(HexRayCastCxxTests
  PRIVATE
    HexRayCast::RenderingHexRayCast
    VTK::CommonCore VTK::CommonDataModel VTK::CommonTransforms VTK::FiltersCore
    VTK::FiltersGeneral VTK::IOLegacy VTK::IOXML VTK::IOParallel
    VTK::RenderingCore VTK::RenderingVolume)
target_include_directories(HexRayCastCxxTests
  PRIVATE "${PROJECT_SOURCE_DIR}/Rendering" "${HEXRAYCAST_GLM_INCLUDE_DIR}")
target_compile_definitions(HexRayCastCxxTests
  PRIVATE HEXRAYCAST_DATA_DIR="${HEXRAYCAST_DATA_DIR}")

foreach (test_file IN LISTS cxx_tests)
  get_filename_component(test_name "${test_file}" NAME_WE)
  add_test(NAME "HexRayCast.Cxx.${test_name}"
    COMMAND HexRayCastCxxTests ${test_name} -D "${HEXRAYCAST_DATA_DIR}")
endforeach ()
