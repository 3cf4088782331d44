add_executable(pebbledem main.cc cli.cc commands.cc meshes.cc process.cc study_commands.cc
  report_command.cc)
pebbledem_own_warnings(pebbledem)
target_compile_definitions(pebbledem PRIVATE
  PEBBLEDEM_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples")
target_link_libraries(pebbledem PRIVATE
  pebbledem::vision pebbledem::geometry pebbledem::solver pebbledem::study pebbledem::report pebbledem::liggghts pebbledem::clump pebbledem::core
  CLI11::CLI11 spdlog::spdlog fmt::fmt OpenMP::OpenMP_CXX)
