# The Python module `drape` (pybind11), built when pybind11 and Python's headers are
# found; its pytest suite runs under ctest with PYTHONPATH at this folder.
if(NOT DEFINED Python3_EXECUTABLE AND NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  # Debian's interpreter, where apt's python3-numpy and python3-pytest are, rather than
  # whichever python3 comes first on the PATH (pyenv, a venv). pip (scikit-build-core)
  # names its own interpreter instead.
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
if(DEFINED Python_EXECUTABLE AND NOT DEFINED Python3_EXECUTABLE)
  set(Python3_EXECUTABLE ${Python_EXECUTABLE})
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "drape: Python module off (needs pybind11-dev and python3-dev)")
  return()
endif()

file(GLOB DRAPE_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
pybind11_add_module(drape_python ${DRAPE_PYTHON_SOURCES})
set_target_properties(drape_python PROPERTIES OUTPUT_NAME drape LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
# Only the installed interface: the public headers and libdrape's exported symbols.
target_link_libraries(drape_python PRIVATE drape)
message(STATUS "drape: Python module on (${Python3_EXECUTABLE}, pybind11 ${pybind11_VERSION})")

if(SKBUILD)
  # pip install .: the module, libdrape and the OpenMP defaults libdrape needs, side by
  # side in site-packages (libdrape finds the last through its $ORIGIN run path).
  set_target_properties(drape_python PROPERTIES INSTALL_RPATH "$ORIGIN")
  install(TARGETS drape_python drape drape_omp_defaults LIBRARY DESTINATION . COMPONENT python)
endif()

if(DRAPE_BUILD_TESTS)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy, pytest" RESULT_VARIABLE drape_python_test_deps
                  OUTPUT_QUIET ERROR_QUIET)
  if(drape_python_test_deps EQUAL 0)
    add_test(NAME python_tests COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    set_tests_properties(python_tests PROPERTIES TIMEOUT 300 LABELS python
      ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};OMP_WAIT_POLICY=passive;DRAPE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  else()
    message(STATUS "drape: Python tests off (${Python3_EXECUTABLE} lacks numpy or pytest: python3-numpy python3-pytest)")
  endif()
endif()
