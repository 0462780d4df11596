cmake_minimum_required(VERSION 3.20)
# C is enabled because CMake's FindHDF5 needs it.
project(rubid VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Tests on by default only when rubid is the top-level project, not when a project adds it with
# add_subdirectory or FetchContent (fmt's FMT_MASTER_PROJECT).
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(RUBID_MASTER_PROJECT ON)
else()
  set(RUBID_MASTER_PROJECT OFF)
endif()
option(RUBID_BUILD_TESTS "Build the test suite" ${RUBID_MASTER_PROJECT})
option(RUBID_INSTALL "Generate the install target (library, headers, rubidConfig.cmake)" ${RUBID_MASTER_PROJECT})
option(RUBID_BUILD_BENCHMARKS "Build the Google Benchmark programs in bench/" OFF)
option(RUBID_BUILD_STUDIES "Build the long studies in studies/ (calibration, confusion)" OFF)
option(RUBID_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RUBID_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only; implies the sanitizers); \
ctest runs each for a few seconds" OFF)

if(RUBID_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "RUBID_FUZZ needs clang (Debian: clang, libclang-rt-14-dev): "
                        "configure with CC=clang CXX=clang++ in a fresh build folder")
  endif()
  set(RUBID_SANITIZE ON)
  # Coverage instrumentation everywhere; only the fuzz targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(RUBID_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(GSL REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(toml11 REQUIRED)
find_package(CLI11 REQUIRED)
# `rubid study` over MPI ranks (docs/studies.md): on by default only where MPI is found (Debian:
# libopenmpi-dev); without it the study runs on threads.
find_package(MPI COMPONENTS CXX QUIET)
if(MPI_CXX_FOUND)
  option(RUBID_MPI "Build the MPI engine of rubid study (mpirun/srun)" ON)
else()
  option(RUBID_MPI "Build the MPI engine of rubid study (mpirun/srun)" OFF)
endif()
if(RUBID_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "RUBID_MPI=ON but no MPI found (Debian: libopenmpi-dev)")
endif()

# One library, its sources grouped by pipeline stage (model, simulate, features, ...).
file(GLOB_RECURSE RUBID_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER RUBID_SOURCES EXCLUDE REGEX "/src/cli/")
list(FILTER RUBID_SOURCES EXCLUDE REGEX "/src/study/mpi_engine.cpp$")
# The default fit configuration, fits/rk4.toml, compiled into the library (BuiltinFitConfigText)
# so that `rubid fit --data STORE` runs from any folder: read here, re-read whenever the file
# changes (CMAKE_CONFIGURE_DEPENDS), never copied by hand.
set(RUBID_DEFAULT_FIT_CONFIG ${CMAKE_CURRENT_SOURCE_DIR}/fits/rk4.toml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${RUBID_DEFAULT_FIT_CONFIG})
file(READ ${RUBID_DEFAULT_FIT_CONFIG} RUBID_BUILTIN_FIT_CONFIG)
if(RUBID_BUILTIN_FIT_CONFIG MATCHES "\\)rubid_toml\"")
  message(FATAL_ERROR "fits/rk4.toml contains the raw-string end ')rubid_toml\"'")
endif()
configure_file(src/fit/builtin_config.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/builtin_config.cpp @ONLY)
list(APPEND RUBID_SOURCES ${CMAKE_CURRENT_BINARY_DIR}/generated/builtin_config.cpp)
configure_file(include/rubid/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/include/rubid/version.h @ONLY)
add_library(rubid ${RUBID_SOURCES})
add_library(rubid::rubid ALIAS rubid)
target_include_directories(rubid PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# src/ holds the internals (fit/cost.h, ...): seen by the library, its tests and benchmarks only.
target_include_directories(rubid PRIVATE ${HDF5_INCLUDE_DIRS} ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(rubid
  PUBLIC Eigen3::Eigen Ceres::ceres Threads::Threads
  PRIVATE GSL::gsl ${HDF5_C_LIBRARIES} nlohmann_json::nlohmann_json toml11::toml11)
target_compile_options(rubid PRIVATE -Wall -Wextra)
if(RUBID_MPI)
  target_sources(rubid PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/study/mpi_engine.cpp)
  target_compile_definitions(rubid PRIVATE RUBID_MPI_ENGINE=1)
  target_link_libraries(rubid PRIVATE MPI::MPI_CXX)
endif()

file(GLOB RUBID_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/*.cpp)
add_executable(rubid_cli ${RUBID_CLI_SOURCES})
set_target_properties(rubid_cli PROPERTIES OUTPUT_NAME rubid)
target_link_libraries(rubid_cli PRIVATE rubid::rubid CLI11::CLI11 nlohmann_json::nlohmann_json toml11::toml11)

# `cmake --install build`: the program, and the default fit config and quality thresholds in
# share/rubid to start from (the program carries the fit config itself: --print-config); the
# library, its headers and rubidConfig.cmake, so that find_package(rubid) finds rubid::rubid.
if(RUBID_INSTALL)
  include(CMakePackageConfigHelpers)
  install(TARGETS rubid_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(FILES fits/rk4.toml fits/quality.toml DESTINATION ${CMAKE_INSTALL_DATADIR}/rubid)
  install(TARGETS rubid EXPORT rubidTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/rubid DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          FILES_MATCHING PATTERN "*.h")
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/include/rubid/version.h
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rubid)
  set(RUBID_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/rubid)
  install(EXPORT rubidTargets NAMESPACE rubid:: DESTINATION ${RUBID_CMAKE_DIR})
  configure_package_config_file(cmake/rubidConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/rubidConfig.cmake INSTALL_DESTINATION ${RUBID_CMAKE_DIR})
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/rubidConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rubidConfig.cmake
                ${CMAKE_CURRENT_BINARY_DIR}/rubidConfigVersion.cmake DESTINATION ${RUBID_CMAKE_DIR})
endif()

if(RUBID_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# The Python module (python/, docs/python.md): on by default where pybind11 and Python 3 with
# numpy are found in a top-level build, off in a sanitizer build (an ASan module cannot load
# into a plain python).
# Debian's /usr/bin/python3 first: it has numpy and h5py (a pyenv one may not).
if(NOT RUBID_SANITIZE AND (RUBID_MASTER_PROJECT OR RUBID_PYTHON))
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development NumPy QUIET)
  if(Python3_FOUND AND Python3_NumPy_FOUND)
    find_package(pybind11 CONFIG QUIET)
  endif()
endif()
if(pybind11_FOUND)
  option(RUBID_PYTHON "Build the Python module (pybind11)" ON)
else()
  option(RUBID_PYTHON "Build the Python module (pybind11)" OFF)
endif()
if(RUBID_PYTHON)
  add_subdirectory(python)
endif()
if(RUBID_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
if(RUBID_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(RUBID_BUILD_STUDIES)
  add_subdirectory(studies)
endif()
