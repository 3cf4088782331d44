cmake_minimum_required(VERSION 3.25)
project(pebbledem
  VERSION 0.1.0
  DESCRIPTION "Pebble photographs to multi-sphere clumps and DEM compression tests"
  LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(PEBBLEDEM_WERROR "Treat compiler warnings as errors" ON)
option(PEBBLEDEM_BUILD_TESTS "Build the test suite" ON)
option(PEBBLEDEM_BUILD_SLOW_TESTS
       "Build the slow GoogleTest executables (*_slow_test; the asan preset, which runs the fast tests, leaves them out)"
       ON)
option(PEBBLEDEM_BUILD_BENCH "Build the Google Benchmark executables (never run as tests)" ON)
option(PEBBLEDEM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PEBBLEDEM_FUZZ "Build the libFuzzer targets (clang; everything with ASan+UBSan)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(PebbledemWarnings)
include(PebbledemDependencies)
include(PebbledemLinkRules)
include(PebbledemVersion)

add_subdirectory(core)
add_subdirectory(clump)
add_subdirectory(vision)
add_subdirectory(geometry)
add_subdirectory(solver)
add_subdirectory(study)
add_subdirectory(report)
add_subdirectory(liggghts)
add_subdirectory(app)
include(PebbledemInstall)

if(PEBBLEDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PEBBLEDEM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(PEBBLEDEM_FUZZ)
  add_subdirectory(fuzz)
endif()

# The design's module table, enforced on the target graph at configure time: a forbidden
# dependency stops the configure step with the path that brings it in.
pebbledem_forbid_links(pebbledem_study FORBIDDEN opencv ceres cgal assimp gmp mpfr)
pebbledem_forbid_links(pebbledem_report FORBIDDEN opencv ceres cgal assimp gmp mpfr)
pebbledem_forbid_links(pebbledem_solver FORBIDDEN opencv ceres cgal assimp gmp mpfr)
pebbledem_forbid_links(pebbledem_liggghts FORBIDDEN opencv ceres cgal assimp gmp mpfr)
pebbledem_forbid_links(pebbledem_clump FORBIDDEN opencv ceres cgal assimp gmp mpfr)
pebbledem_forbid_links(pebbledem_vision FORBIDDEN ceres cgal assimp pebbledem_solver pebbledem_geometry)
pebbledem_forbid_links(pebbledem_geometry FORBIDDEN opencv pebbledem_solver pebbledem_vision)
pebbledem_forbid_links(pebbledem_vision_data FORBIDDEN opencv ceres cgal assimp)
