# The `fabsim` Python module (docs/python.md): build/python/fabsim.<abi>.so, imported with
# PYTHONPATH=build/python. The target is fabsim_py, as `fabsim` is the command line.
pybind11_add_module(fabsim_py NO_EXTRAS # no LTO: the libraries it links are not LTO objects
  Bindings.cc
  Convert.cc
  RunBindings.cc
  SceneBindings.cc
  SimulationBindings.cc)
target_link_libraries(fabsim_py PRIVATE fabsim_scene fabsim_warnings)
target_compile_definitions(fabsim_py PRIVATE FABSIM_VERSION="${PROJECT_VERSION}")
set_target_properties(fabsim_py PROPERTIES OUTPUT_NAME fabsim LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)

# `python3 -m pytest python/tests` against the module just built, when the interpreter has
# pytest and NumPy (python3-pytest, python3-numpy).
if(FABSIM_BUILD_TESTS)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest, numpy" RESULT_VARIABLE missing OUTPUT_QUIET ERROR_QUIET)
  if(missing)
    message(STATUS "fabsim: no Python test (${Python3_EXECUTABLE} lacks pytest or numpy)")
  else()
    add_test(NAME python.pytest
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    set_tests_properties(python.pytest PROPERTIES TIMEOUT 600
                         ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;FABSIM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endif()
endif()
