# The pure-Python part of the `hexraycast` package, next to the wrapped module.
set(python_files
  hexraycast/__init__.py
  hexraycast/numpy_support.py
  hexraycast/scenes.py)

foreach (python_file IN LISTS python_files)
  configure_file("${python_file}"
    "${CMAKE_BINARY_DIR}/${HEXRAYCAST_PYTHON_SITE}/${python_file}" COPYONLY)
endforeach ()
install(FILES ${python_files} DESTINATION "${HEXRAYCAST_PYTHON_SITE}/hexraycast")
