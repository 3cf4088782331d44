# libFuzzer targets, one per reader of untrusted input (PEBBLEDEM_FUZZ, clang only: the `fuzz`
# preset, and the `asan` preset's tree beside the tests). Run them with fuzz/run.sh, which seeds their corpora from the shipped samples; the
# inputs of their findings are kept in fuzz/regressions/ and read by tests/fuzz/.
set(fuzz_targets fuzz_config_toml fuzz_pebble_toml fuzz_clump_json fuzz_mesh fuzz_run_csv
                 fuzz_photograph fuzz_checkpoint fuzz_contours)
foreach(target IN LISTS fuzz_targets)
  add_executable(${target} ${target}.cc)
  pebbledem_own_warnings(${target})
  target_link_libraries(${target} PRIVATE
    pebbledem::geometry pebbledem::vision pebbledem::study pebbledem::solver pebbledem::vision_data
    pebbledem::clump pebbledem::core ZLIB::ZLIB nlohmann_json::nlohmann_json)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()

# A short run of each target as a ctest test (label `fuzz-run`; the module label `fuzz` is the
# kept findings' tests, tests/fuzz/), where the build has tests: the asan
# preset's, so CI runs every target for PEBBLEDEM_FUZZ_SHORT_SECONDS on a corpus seeded from the
# samples (fuzz/run.sh with PEBBLEDEM_FUZZ_BUILD). A finding fails the test; its input is kept
# in the build tree's findings/TARGET/ (build/asan/findings/TARGET/), its log as TARGET.log.
if(PEBBLEDEM_BUILD_TESTS)
  # 10 s each (at 15 s the eight runs were a fifth of the asan suite's time); the long runs are
  # fuzz/run.sh's.
  set(PEBBLEDEM_FUZZ_SHORT_SECONDS 10 CACHE STRING "Seconds each fuzz target runs as a ctest test")
  foreach(target IN LISTS fuzz_targets)
    add_test(NAME fuzz.short.${target}
             COMMAND "${PROJECT_SOURCE_DIR}/fuzz/run.sh" ${PEBBLEDEM_FUZZ_SHORT_SECONDS} ${target})
    # An input may take 30 s before it counts as a hang (10 in fuzz/run.sh's long runs): a
    # loaded CI machine under ASan and coverage is slow, and a real hang does not end.
    set_tests_properties(fuzz.short.${target} PROPERTIES
      LABELS "fuzz-run"
      ENVIRONMENT "PEBBLEDEM_FUZZ_BUILD=${CMAKE_BINARY_DIR};PEBBLEDEM_FUZZ_INPUT_TIMEOUT=30"
      TIMEOUT 600)
  endforeach()
  # Its seed corpus (every stage's restart files) takes a minute under ASan before the run: it
  # starts early, not alone at the suite's end (81 s on a clean clone, 2026-12-25).
  set_tests_properties(fuzz.short.fuzz_checkpoint PROPERTIES COST 80)
endif()
