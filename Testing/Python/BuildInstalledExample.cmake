# Configures, builds and runs Examples/Cxx against the installed CMake package.
file(REMOVE_RECURSE "${BINARY_DIR}")
execute_process(
  COMMAND "${CMAKE_COMMAND}" -S "${SOURCE_DIR}" -B "${BINARY_DIR}" -G "${GENERATOR}"
          "-DCMAKE_PREFIX_PATH=${PREFIX}" -DCMAKE_BUILD_TYPE=Release
  RESULT_VARIABLE result)
if (result)
  message(FATAL_ERROR "configuring the example against ${PREFIX} failed")
endif ()
execute_process(COMMAND "${CMAKE_COMMAND}" --build "${BINARY_DIR}" RESULT_VARIABLE result)
if (result)
  message(FATAL_ERROR "building the example failed")
endif ()
execute_process(COMMAND "${BINARY_DIR}/RenderDefaultScene" "${BINARY_DIR}/default.png"
  RESULT_VARIABLE result)
if (result OR NOT EXISTS "${BINARY_DIR}/default.png")
  message(FATAL_ERROR "the example did not render")
endif ()
