find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/<unit>_test.cpp is one test program; gtest_discover_tests makes each TEST a ctest case.
file(GLOB RUBID_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src ${RUBID_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE rubid::rubid GTest::gtest GTest::gtest_main
                        nlohmann_json::nlohmann_json toml11::toml11)
  target_include_directories(${name} PRIVATE ${HDF5_INCLUDE_DIRS} ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PRIVATE ${HDF5_C_LIBRARIES})
  target_compile_definitions(${name} PRIVATE
    RUBID_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    RUBID_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RUBID_CLI="$<TARGET_FILE:rubid_cli>")
  add_dependencies(${name} rubid_cli)
  # The end-to-end default fit takes 1-8 min on 2 shared cores, every other test seconds. Label
  # "slow": under the sanitizers it took over 40 min (timed out at 2400 s), so the sanitizer pass
  # of the README's test command leaves it out (-LE slow); Pipeline.* runs a small fit there.
  if(name STREQUAL "default_fit_test")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 2400 LABELS slow)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endforeach()
# The fuzz targets' corpus replay also drives the CLI's --set path.
target_sources(fuzz_corpus_test PRIVATE ${PROJECT_SOURCE_DIR}/src/cli/cli_common.cpp)

# /dev/null, /dev/full and /dev/stdout as outputs of the real rubid, inside a private mount
# namespace with its own /dev (the machine's devices cannot be touched); skipped (77) where
# unshare, mount or mknod is not permitted.
add_test(NAME OutputPath.PrivateDevNodes
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/private_dev_test.sh $<TARGET_FILE:rubid_cli>)
set_tests_properties(OutputPath.PrivateDevNodes PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)

# rubid study over 3 MPI ranks against one thread (byte-identical results), and a killed rank;
# root may run mpirun only with Open MPI's two consent variables; skipped (77) where mpirun is
# missing. Not in a sanitizer build: Open MPI's own allocations would trip LeakSanitizer.
if(RUBID_MPI AND NOT RUBID_SANITIZE)
  add_test(NAME Study.MpiRanksGiveTheBytesOfOneThread
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/study_mpi_test.sh $<TARGET_FILE:rubid_cli>)
  set_tests_properties(Study.MpiRanksGiveTheBytesOfOneThread PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120
                       ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
endif()

# find_package(rubid) in another project, against `cmake --install` of this build.
if(RUBID_INSTALL AND NOT RUBID_SANITIZE)  # the consumer is built without the sanitizers
  add_test(NAME Library.FindPackageConsumer
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(Library.FindPackageConsumer PROPERTIES TIMEOUT 900)
endif()

# The report and `rubid plot` figures rendered by headless Chromium, each screenshot checked not
# blank (tests/png_nonblank.py); skipped (77) where chromium or python3 is missing.
add_test(NAME Browser.ReportAndPlotScreenshots
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/browser_screenshot.sh $<TARGET_FILE:rubid_cli>)
set_tests_properties(Browser.ReportAndPlotScreenshots PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)

# The include graph follows the pipeline stages and the public headers do not reach the
# integrator or the internals (tests/include_graph.py).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME Layout.IncludesFollowThePipeline
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/include_graph.py ${PROJECT_SOURCE_DIR})
endif()
