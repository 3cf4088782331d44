# A program of one's own built against an installed pebbledem (tests/install/install_test.sh):
# the package found by find_package, the engine linked as pebbledem::solver, nothing else.
cmake_minimum_required(VERSION 3.25)
project(pebbledem_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(pebbledem 0.1 CONFIG REQUIRED)
add_executable(sphere_at_rest sphere_at_rest.cc)
target_link_libraries(sphere_at_rest PRIVATE pebbledem::solver)
