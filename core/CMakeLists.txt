# pebbledem::core: the shared plumbing every stage uses, each piece in one place: the user-error
# type and CHECK macro, atomic file writing, TOML config reading, run metadata, progress display,
# a parallel for-each over batch items, another program run as a child process.
configure_file(src/pebbledem_build_info.h.in "${CMAKE_CURRENT_BINARY_DIR}/generated/pebbledem_build_info.h" @ONLY)

add_library(pebbledem_core STATIC
  src/atomic_file.cc
  src/config.cc
  src/error.cc
  src/metadata.cc
  src/names.cc
  src/process.cc
  src/progress.cc)
add_library(pebbledem::core ALIAS pebbledem_core)
target_include_directories(pebbledem_core
  PUBLIC include
  PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/generated")
target_link_libraries(pebbledem_core
  PUBLIC pebbledem_warnings Threads::Threads
  PRIVATE tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json fmt::fmt)
