# libFuzzer targets, one per reader of untrusted input (PEBBLEDEM_FUZZ, clang only: the `fuzz`
# preset). Run them with fuzz/run.sh, which seeds their corpora from the shipped samples; the
# inputs of their findings are kept in fuzz/regressions/ and read by tests/fuzz/.
foreach(target IN ITEMS fuzz_config_toml fuzz_pebble_toml fuzz_clump_json fuzz_mesh fuzz_run_csv
                       fuzz_photograph fuzz_checkpoint fuzz_contours)
  add_executable(${target} ${target}.cc)
  pebbledem_own_warnings(${target})
  target_link_libraries(${target} PRIVATE
    pebbledem::geometry pebbledem::vision pebbledem::study pebbledem::solver pebbledem::vision_data
    pebbledem::clump pebbledem::core ZLIB::ZLIB nlohmann_json::nlohmann_json)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
