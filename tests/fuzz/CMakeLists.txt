# libFuzzer targets (RUBID_FUZZ=ON, clang). Each fuzz_<name> starts from the seed corpus in
# corpus/<name>/; ctest runs each for a few seconds (label "fuzz"), adding what it finds to
# corpus_<name>/ in the build folder and any crashing input as crash-<name>-* there.
# A longer run by hand: build/tests/fuzz/fuzz_csv -max_total_time=600 -rss_limit_mb=2048 \
#   build/tests/fuzz/corpus_csv tests/fuzz/corpus/csv   (see docs/reliability.md)
set(RUBID_FUZZ_SECONDS 5 CACHE STRING "Seconds each fuzz target runs under ctest")

set(RUBID_FUZZ_TARGETS csv store units fit_config)
foreach(name ${RUBID_FUZZ_TARGETS})
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE rubid::rubid)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus_${name})
  file(MAKE_DIRECTORY ${work})
  add_test(NAME fuzz_${name}
           COMMAND fuzz_${name} -max_total_time=${RUBID_FUZZ_SECONDS} -rss_limit_mb=2048
                   -timeout=20 -print_final_stats=1
                   -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/crash-${name}-
                   ${work} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(fuzz_${name} PROPERTIES LABELS fuzz TIMEOUT 300)
endforeach()
# HDF5 1.10 itself leaks, and asks for absurd allocations (2^52 bytes in H5C_protect), on some
# damaged files, found within seconds at random (docs/reliability.md). Those are the library's,
# not rubid's: the bounded run does not count its leaks, and malloc returns null to it (HDF5 then
# fails the read) instead of aborting. Every other target keeps ASan's defaults.
set_tests_properties(fuzz_store PROPERTIES
                     ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1")

# The store target checks that no HDF5 object stays open: it needs the HDF5 C API itself.
target_include_directories(fuzz_store PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(fuzz_store PRIVATE ${HDF5_C_LIBRARIES})
# The units target also drives the CLI's --set path.
target_sources(fuzz_units PRIVATE ${PROJECT_SOURCE_DIR}/src/cli/cli_common.cpp)
