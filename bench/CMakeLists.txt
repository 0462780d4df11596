# rubid_bench: Google Benchmark programs of issue 7 with the baseline integrators
# (fixed-step RK4, GSL rk8pd, SUNDIALS CVODE) of the same model in bench/baselines/.
find_package(benchmark REQUIRED)
# Debian's libsundials-dev 6.4 ships no CMake package config usable here: find the pieces.
find_path(SUNDIALS_INCLUDE_DIR cvode/cvode.h REQUIRED)
find_library(SUNDIALS_CVODE_LIBRARY sundials_cvode REQUIRED)
find_library(SUNDIALS_NVECSERIAL_LIBRARY sundials_nvecserial REQUIRED)

add_executable(rubid_bench
  bench_main.cpp bench_common.cpp bench_simulate.cpp bench_sweep.cpp bench_fit.cpp bench_map.cpp bench_branch.cpp bench_study.cpp
  baselines/rk4.cpp baselines/gsl_rk8pd.cpp baselines/cvode.cpp)
target_include_directories(rubid_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src
                           ${SUNDIALS_INCLUDE_DIR})
target_link_libraries(rubid_bench PRIVATE rubid::rubid benchmark::benchmark GSL::gsl
                      ${SUNDIALS_CVODE_LIBRARY} ${SUNDIALS_NVECSERIAL_LIBRARY})
target_compile_options(rubid_bench PRIVATE -Wall -Wextra)
# bench_fit.cpp reads fits/rk4.toml and the bundled measurements.
target_compile_definitions(rubid_bench PRIVATE RUBID_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
