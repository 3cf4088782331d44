# pebbledem::geometry: contour fits (Ceres), clump building, validation (CGAL), meshes (assimp).
add_library(pebbledem_geometry STATIC
  src/contour_polynomial.cc src/contour_fit.cc src/mass_properties.cc
  src/clump_builder.cc src/clump_rasters.cc src/clump_views.cc src/clump_voxels.cc
  src/clump_measures.cc src/clump_spheres.cc src/clump_finish.cc src/clump_from_mesh.cc
  src/clump_figure.cc
  src/mesh_cgal.cc src/mesh_io.cc src/validation.cc src/library_build.cc src/library_files.cc)
pebbledem_own_warnings(pebbledem_geometry)
add_library(pebbledem::geometry ALIAS pebbledem_geometry)
target_include_directories(pebbledem_geometry PUBLIC include)
target_link_libraries(pebbledem_geometry
  PUBLIC pebbledem::clump pebbledem::vision_data pebbledem::core Eigen3::Eigen
  PRIVATE Ceres::ceres CGAL::CGAL assimp::assimp fmt::fmt nlohmann_json::nlohmann_json)
# CGAL's own containers trip GCC's flow-based null-dereference warning once inlined here.
set_source_files_properties(src/mesh_cgal.cc PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)
