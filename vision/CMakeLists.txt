# pebbledem::vision: photo sets to scaled contours. OpenCV and Eigen; never Ceres, CGAL, assimp
# or the solver (design.md, module table).
add_library(pebbledem_vision STATIC src/photo_set.cc)
add_library(pebbledem::vision ALIAS pebbledem_vision)
target_include_directories(pebbledem_vision PUBLIC include)
target_link_libraries(pebbledem_vision
  PUBLIC pebbledem::core Eigen3::Eigen
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs fmt::fmt)
