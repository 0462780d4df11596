# The rubid Python module: import rubid (docs/python.md).
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "RUBID_PYTHON needs pybind11 (Debian: pybind11-dev) and Python 3 with numpy")
endif()
pybind11_add_module(rubid_python MODULE rubid_module.cpp)
set_target_properties(rubid_python PROPERTIES OUTPUT_NAME rubid
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(rubid_python PRIVATE rubid::rubid toml11::toml11)
# The static library goes into a shared module.
set_target_properties(rubid PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(RUBID_BUILD_TESTS)
  add_test(NAME Python.Module
           COMMAND ${Python3_EXECUTABLE} -m unittest -v test_rubid
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(Python.Module PROPERTIES TIMEOUT 300 ENVIRONMENT
    "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};RUBID_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
