# pebbledem::solver: the embedded rigid-clump DEM engine. Uses pebbledem::clump, Eigen, OpenMP;
# never OpenCV, Ceres, CGAL or assimp (design.md, module table; checked in the top CMakeLists
# and by tests/solver_linkage).
add_library(pebbledem_solver STATIC
  src/compression_config.cc
  src/compression.cc
  src/compression_test.cc
  src/deposition.cc
  src/levelling.cc
  src/restart.cc
  src/settling.cc
  src/summary.cc src/run_metadata.cc src/bearing_capacity.cc
  src/micro_analysis.cc
  src/pressure_strain.cc
  src/neighbor_grid.cc
  src/scene.cc
  src/scene_checkpoint.cc
  src/scene_contacts.cc
  src/scene_motion.cc
  src/scene_neighbors.cc
  src/scene_safety.cc
  src/scene_walls.cc
  src/vtk.cc)
pebbledem_own_warnings(pebbledem_solver)
add_library(pebbledem::solver ALIAS pebbledem_solver)
target_include_directories(pebbledem_solver
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
set_target_properties(pebbledem_solver PROPERTIES EXPORT_NAME solver)
target_link_libraries(pebbledem_solver
  PUBLIC pebbledem::clump pebbledem::core Eigen3::Eigen OpenMP::OpenMP_CXX
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json ZLIB::ZLIB)
