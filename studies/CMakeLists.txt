# Long studies (minutes to hours): built with -DRUBID_BUILD_STUDIES=ON, never run by ctest.
add_executable(rubid_calibration calibration.cpp)
target_link_libraries(rubid_calibration PRIVATE rubid::rubid CLI11::CLI11)
target_compile_definitions(rubid_calibration PRIVATE RUBID_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
