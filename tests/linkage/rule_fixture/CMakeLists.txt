# A project that breaks the module table on purpose: a solver-like target reaches an OpenCV-like
# library through an intermediate target. Configuring it must fail with the chain printed.
cmake_minimum_required(VERSION 3.25)
project(rule_fixture LANGUAGES NONE)
list(APPEND CMAKE_MODULE_PATH "${PEBBLEDEM_CMAKE_DIR}")
include(PebbledemLinkRules)
add_library(fake_opencv_core INTERFACE)
add_library(probe_bridge INTERFACE)
target_link_libraries(probe_bridge INTERFACE $<LINK_ONLY:fake_opencv_core>)
add_library(probe_solver INTERFACE)
target_link_libraries(probe_solver INTERFACE probe_bridge)
pebbledem_forbid_links(probe_solver FORBIDDEN opencv)
