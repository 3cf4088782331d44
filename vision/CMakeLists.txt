# pebbledem::vision: photo sets to scaled contours. OpenCV and Eigen; never Ceres, CGAL, assimp
# or the solver (design.md, module table).
# The photo-set description and the contour types: plain data, no OpenCV, so the clump builder
# (which must not link OpenCV) can read the vision stage's results.
add_library(pebbledem_vision_data STATIC src/photo_set.cc src/contour_types.cc src/contour_read.cc)
pebbledem_own_warnings(pebbledem_vision_data)
add_library(pebbledem::vision_data ALIAS pebbledem_vision_data)
target_include_directories(pebbledem_vision_data PUBLIC include)
target_link_libraries(pebbledem_vision_data
  PUBLIC pebbledem::core Eigen3::Eigen
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json)

add_library(pebbledem_vision STATIC
  src/contour.cc src/contour_io.cc src/image_io.cc src/batch.cc)
pebbledem_own_warnings(pebbledem_vision)
add_library(pebbledem::vision ALIAS pebbledem_vision)
target_include_directories(pebbledem_vision PUBLIC include)
target_link_libraries(pebbledem_vision
  PUBLIC pebbledem::vision_data pebbledem::core Eigen3::Eigen Threads::Threads
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs fmt::fmt nlohmann_json::nlohmann_json)

# The renderer of synthetic photo sets (samples/photosets/ and the tests' inputs). A separate
# library: the pipeline never needs it.
add_library(pebbledem_vision_synthetic STATIC src/synthetic_photo.cc)
pebbledem_own_warnings(pebbledem_vision_synthetic)
add_library(pebbledem::vision_synthetic ALIAS pebbledem_vision_synthetic)
target_include_directories(pebbledem_vision_synthetic PUBLIC include PRIVATE src)
target_link_libraries(pebbledem_vision_synthetic
  PUBLIC pebbledem::vision
  PRIVATE Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs fmt::fmt
          nlohmann_json::nlohmann_json)

add_executable(render_photosets tools/render_photosets.cc)
pebbledem_own_warnings(render_photosets)
target_link_libraries(render_photosets PRIVATE pebbledem::vision_synthetic CLI11::CLI11 fmt::fmt)
