# The Python module `critter`: the package goes to build/python/critter/, so that
# PYTHONPATH=build/python python3 -c "import critter" works after the build.
pybind11_add_module(_critter NO_EXTRAS module.cpp common.cpp history.cpp worlds.cpp learn.cpp diagnosis.cpp
                    import.cpp)
target_link_libraries(_critter PRIVATE critter::critter fmt::fmt critter_warnings)
set(CRITTER_PYTHON_PACKAGE ${CMAKE_BINARY_DIR}/python/critter)
set_target_properties(_critter PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CRITTER_PYTHON_PACKAGE})

# The package's Python files, and where the numpy it was built against lives (for an
# interpreter of the same version that lacks it, such as a pyenv shim in front of Debian's).
configure_file(critter/__init__.py ${CRITTER_PYTHON_PACKAGE}/__init__.py COPYONLY)
execute_process(
  COMMAND ${Python3_EXECUTABLE} -c
          "import numpy, os; print(os.path.dirname(os.path.dirname(numpy.__file__)))"
  OUTPUT_VARIABLE CRITTER_NUMPY_PATH OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
file(WRITE ${CRITTER_PYTHON_PACKAGE}/_build.py
     "# Written by CMake: the numpy the module was built against.\nNUMPY_PATH = \"${CRITTER_NUMPY_PATH}\"\n")

set(CRITTER_PYTHON_INSTALL_DIR
    "${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where cmake --install puts the package, under the prefix")
install(TARGETS _critter LIBRARY DESTINATION ${CRITTER_PYTHON_INSTALL_DIR}/critter)
install(FILES ${CRITTER_PYTHON_PACKAGE}/__init__.py ${CRITTER_PYTHON_PACKAGE}/_build.py
        DESTINATION ${CRITTER_PYTHON_INSTALL_DIR}/critter)
