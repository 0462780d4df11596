# A project of a rubid user: finds the installed rubid (find_package) and links rubid::rubid.
# Built and run by tests/consumer_test.sh against `cmake --install` of the build under test.
cmake_minimum_required(VERSION 3.20)
project(rubid_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(rubid 0.1 REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE rubid::rubid)
