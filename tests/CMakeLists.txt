include(GoogleTest)

# pebbledem_add_test(<name> MODULE <module> [SLOW] SOURCES ... LIBS ...)
# One GoogleTest executable; each test case becomes a ctest test labelled `fast` or `slow` and
# with its module, with a TIMEOUT so a hung test fails instead of stalling CI. A file's tests
# are all fast or all slow: put slow cases in their own *_slow_test.cc.
function(pebbledem_add_test name)
  cmake_parse_arguments(ARG "SLOW" "MODULE;TIMEOUT" "SOURCES;LIBS" ${ARGN})
  set(speed fast)
  set(timeout 60)
  if(ARG_SLOW)
    set(speed slow)
    set(timeout 1800)
  endif()
  if(ARG_SLOW AND NOT PEBBLEDEM_BUILD_SLOW_TESTS)
    return()
  endif()
  if(ARG_TIMEOUT)
    set(timeout ${ARG_TIMEOUT})
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  pebbledem_own_warnings(${name})
  # The tests' own code (set-up, assertions, GoogleTest's templates) at -O1 in a release build:
  # what they test is in the libraries, at the release's -O3; -O1 compiles the test files in
  # two thirds of the time (report_test.cc: 6.5 s at -O3, 4.4 s at -O1).
  target_compile_options(${name} PRIVATE $<$<CONFIG:Release>:-O1>)
  target_compile_definitions(${name} PRIVATE
    PEBBLEDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PEBBLEDEM_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples")
  # gtest_add_tests reads the TEST() cases from the sources at configure time, so the labels
  # (a list) can be set with set_tests_properties.
  gtest_add_tests(TARGET ${name} SOURCES ${ARG_SOURCES} TEST_LIST cases)
  set_tests_properties(${cases} PROPERTIES LABELS "${speed};${ARG_MODULE}" TIMEOUT ${timeout})
endfunction()

pebbledem_add_test(core_test MODULE core
  SOURCES core/atomic_file_test.cc core/enum_names_test.cc core/names_test.cc core/config_test.cc core/progress_test.cc core/metadata_test.cc core/csv_test.cc
  LIBS pebbledem::core nlohmann_json::nlohmann_json)
pebbledem_add_test(clump_test MODULE clump
  SOURCES clump/clump_io_test.cc
  LIBS pebbledem::clump)
pebbledem_add_test(geometry_test MODULE geometry
  SOURCES geometry/contour_polynomial_test.cc geometry/contour_fit_test.cc
          geometry/clump_builder_test.cc geometry/mass_properties_test.cc geometry/mesh_test.cc
  LIBS pebbledem::geometry nlohmann_json::nlohmann_json fmt::fmt assimp::assimp)
# The fuzz targets' findings (fuzz/regressions/), each read again: a clear error, no hang.
pebbledem_add_test(fuzz_regression_test MODULE fuzz
  SOURCES fuzz/fuzz_regression_test.cc
  LIBS pebbledem::geometry pebbledem::vision pebbledem::study pebbledem::solver
       pebbledem::vision_data pebbledem::clump pebbledem::core ZLIB::ZLIB
       nlohmann_json::nlohmann_json)
pebbledem_add_test(fuzz_checkpoint_slow_test MODULE fuzz SLOW
  SOURCES fuzz/fuzz_checkpoint_slow_test.cc
  LIBS pebbledem::geometry pebbledem::vision pebbledem::study pebbledem::solver
       pebbledem::vision_data pebbledem::clump pebbledem::core ZLIB::ZLIB
       nlohmann_json::nlohmann_json)
pebbledem_add_test(geometry_slow_test MODULE geometry SLOW
  SOURCES geometry/clump_samples_slow_test.cc geometry/mesh_import_test.cc
  LIBS pebbledem::geometry pebbledem::vision pebbledem::vision_synthetic opencv_core
       opencv_imgcodecs nlohmann_json::nlohmann_json)
# Fast in release (seconds; the shipped samples' table 11 s), four to six times that under ASan,
# where 60 s was too close (ContourSamples 45 s with a second job on the machine): 240 s.
pebbledem_add_test(vision_test MODULE vision TIMEOUT 240
  SOURCES vision/photo_set_test.cc vision/contour_samples_test.cc vision/contour_test.cc
          vision/synthetic_photo_test.cc
  LIBS pebbledem::vision pebbledem::vision_synthetic opencv_core opencv_imgproc opencv_imgcodecs
       nlohmann_json::nlohmann_json fmt::fmt)
pebbledem_add_test(vision_slow_test MODULE vision SLOW
  SOURCES vision/lamp_catalogue_slow_test.cc
  LIBS pebbledem::vision pebbledem::vision_synthetic opencv_core opencv_imgcodecs
       nlohmann_json::nlohmann_json fmt::fmt)
pebbledem_add_test(solver_test MODULE solver
  SOURCES solver/contact_law_test.cc solver/compression_config_test.cc solver/scene_test.cc
          solver/vtk_test.cc solver/micro_analysis_test.cc solver/restart_test.cc
          solver/bearing_capacity_test.cc
  LIBS pebbledem::solver nlohmann_json::nlohmann_json)
# The compression test's measurements live in the solver's sources (not its API).
target_include_directories(solver_test PRIVATE "${PROJECT_SOURCE_DIR}/solver/src")
pebbledem_add_test(solver_slow_test MODULE solver SLOW
  SOURCES solver/scene_slow_test.cc
  LIBS pebbledem::solver)
pebbledem_add_test(compression_slow_test MODULE solver SLOW
  SOURCES solver/compression_test_slow_test.cc
  LIBS pebbledem::solver nlohmann_json::nlohmann_json)

pebbledem_add_test(study_test MODULE study
  SOURCES study/study_test.cc
  LIBS pebbledem::study pebbledem::core fmt::fmt)

pebbledem_add_test(report_test MODULE report
  SOURCES report/report_test.cc
  LIBS pebbledem::report pebbledem::study pebbledem::core fmt::fmt)

pebbledem_add_test(liggghts_test MODULE liggghts
  SOURCES liggghts/liggghts_test.cc
  LIBS pebbledem::liggghts pebbledem::solver pebbledem::clump pebbledem::core fmt::fmt)

# The command as a user runs it: --help, exit codes, error lines, no partial output. Under ASan
# the two take 64-94 s and 112-132 s (a second job on the machine): 600 s.
add_test(NAME app.cli COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/app/cli_test.sh" $<TARGET_FILE:pebbledem>)
set_tests_properties(app.cli PROPERTIES LABELS "fast;app" TIMEOUT 600)
# No partial output on error: export, report, simulate and process refuse a bad input leaving
# the output folder as it was.
add_test(NAME app.partial_output COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/app/partial_output_test.sh" $<TARGET_FILE:pebbledem>)
set_tests_properties(app.partial_output PROPERTIES LABELS "fast;app" TIMEOUT 600)
# `pebbledem simulate` end to end with a kill -9 and --resume, and the README's main command.
add_test(NAME app.simulate COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/app/simulate_test.sh" $<TARGET_FILE:pebbledem>)
set_tests_properties(app.simulate PROPERTIES LABELS "slow;app" TIMEOUT 900)
# `pebbledem calibrate` and `study`: a synthetic reference recovered, refinement, kill and restart.
add_test(NAME app.calibrate COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/app/calibrate_test.sh" $<TARGET_FILE:pebbledem>)
set_tests_properties(app.calibrate PROPERTIES LABELS "slow;app" TIMEOUT 1200)
# `pebbledem simulate --engine liggghts` (LIGGGHTS under mpirun) against the embedded solver.
add_test(NAME app.liggghts COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/app/liggghts_test.sh" $<TARGET_FILE:pebbledem>)
set_tests_properties(app.liggghts PROPERTIES LABELS "slow;app;liggghts" TIMEOUT 1800)
# The demo's output is kept in the build folder for the browser test.
set(demo_out "${CMAKE_CURRENT_BINARY_DIR}/demo-out")
# Clump templates loaded by the peers (LIGGGHTS-PUBLIC and Yade, which `./setup.sh test`
# installs): seconds, but it needs those programs, so it runs with the slow suite.
add_test(NAME app.templates COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/app/templates_test.sh" $<TARGET_FILE:pebbledem>)
set_tests_properties(app.templates PROPERTIES LABELS "slow;app;liggghts" TIMEOUT 600)

add_test(NAME app.demo COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/app/demo_test.sh" $<TARGET_FILE:pebbledem> "${demo_out}")
set_tests_properties(app.demo PROPERTIES LABELS "slow;app" TIMEOUT 1800 FIXTURES_SETUP demo_output)
# The demo's two report pages in headless Chromium (Debian's chromium, chromium-driver and
# python3-selenium, which `./setup.sh test` installs): figures, images and the 3D viewer loaded,
# nothing fetched, no console error, under 20 MB; screenshots in browser-screenshots/. Label
# "browser": `ctest -L browser` runs it (and the demo it needs); `-LE browser` leaves it out.
add_test(NAME report.browser
  COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/report/browser_test.py"
          --max-mb 20 --screenshots "${CMAKE_CURRENT_BINARY_DIR}/browser-screenshots"
          --expect-viewer "${demo_out}/report.html" "${demo_out}/report.html" "${demo_out}/run/report.html")
set_tests_properties(report.browser PROPERTIES LABELS "slow;browser" TIMEOUT 600
  FIXTURES_REQUIRED demo_output)

# The design's module table on the built binaries: a program linking only pebbledem::solver
# pulls in no image or mesh library. The vision probe is the negative control: the same check
# must flag OpenCV there, or the check itself is broken.
add_executable(solver_link_probe linkage/solver_link_probe.cc)
target_link_libraries(solver_link_probe PRIVATE pebbledem::solver)
add_executable(vision_link_probe linkage/vision_link_probe.cc)
target_link_libraries(vision_link_probe PRIVATE pebbledem::vision opencv_core)
set(_forbidden "opencv|ceres|cgal|assimp|gmp|mpfr")
add_test(NAME linkage.solver_links_no_image_or_mesh_library
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/linkage/check_linkage.sh" $<TARGET_FILE:solver_link_probe> "${_forbidden}")
add_test(NAME linkage.check_flags_opencv_in_vision_probe
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/linkage/check_linkage.sh" $<TARGET_FILE:vision_link_probe> "${_forbidden}")
set_tests_properties(linkage.check_flags_opencv_in_vision_probe PROPERTIES WILL_FAIL TRUE)
# The configure-time rule (cmake/PebbledemLinkRules.cmake) on a small project that breaks it.
add_test(NAME linkage.cmake_rule_rejects_forbidden_link
  COMMAND "${CMAKE_COMMAND}" -S "${CMAKE_CURRENT_SOURCE_DIR}/linkage/rule_fixture"
          -B "${CMAKE_CURRENT_BINARY_DIR}/rule_fixture" -G Ninja
          "-DPEBBLEDEM_CMAKE_DIR=${PROJECT_SOURCE_DIR}/cmake")
set_tests_properties(linkage.cmake_rule_rejects_forbidden_link PROPERTIES
  PASS_REGULAR_EXPRESSION "Link rule broken: probe_solver -> probe_bridge -> fake_opencv_core")
# The warnings are private to the project's targets: the solver probe, a program embedding the
# solver, is compiled without them.
add_test(NAME linkage.warnings_stay_private
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/linkage/check_own_warnings.sh" "${CMAKE_BINARY_DIR}/compile_commands.json")
set_tests_properties(
  linkage.warnings_stay_private
  linkage.solver_links_no_image_or_mesh_library
  linkage.check_flags_opencv_in_vision_probe
  linkage.cmake_rule_rejects_forbidden_link
  PROPERTIES LABELS "fast;linkage" TIMEOUT 60)

# Formatting is part of the build's contract (.clang-format at the top).
find_program(PEBBLEDEM_CLANG_FORMAT NAMES clang-format clang-format-14)
if(PEBBLEDEM_CLANG_FORMAT)
  add_test(NAME lint.clang_format
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/lint/check_format.sh" "${PEBBLEDEM_CLANG_FORMAT}" "${PROJECT_SOURCE_DIR}")
  set_tests_properties(lint.clang_format PROPERTIES LABELS "fast;lint" TIMEOUT 120)
endif()
add_test(NAME app.meshes COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/app/mesh_test.sh" $<TARGET_FILE:pebbledem>)
set_tests_properties(app.meshes PROPERTIES LABELS "slow;app" TIMEOUT 600)

# The installed package: `cmake --install` into a scratch prefix, a program of one's own built
# against it with find_package(pebbledem) and run.
add_test(NAME install.package COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh" "${CMAKE_BINARY_DIR}")
set_tests_properties(install.package PROPERTIES LABELS "slow;app" TIMEOUT 600)

# The longest tests' seconds as measured on a 2-core machine running 2 at once (`.ci/run` on a
# clean clone, 2026-12-25). CTest starts the costliest first when it has no timings of its own
# (a clean clone in CI), so the short tests fill the gaps beside them; without this, two of the
# longest started last and ran alone for six minutes at the end (20.4 min against 19 of work),
# and in the asan suite app.partial_output ran alone for a minute at its end.
set_tests_properties(app.demo PROPERTIES COST 400)
set_tests_properties(app.liggghts PROPERTIES COST 220)
set_tests_properties(app.calibrate PROPERTIES COST 120)
set_tests_properties(app.meshes PROPERTIES COST 62)
set_tests_properties(app.simulate PROPERTIES COST 36)
set_tests_properties(app.partial_output PROPERTIES COST 160)  # the asan suite's longest
set_tests_properties(app.cli PROPERTIES COST 60)  # under ASan
if(PEBBLEDEM_BUILD_SLOW_TESTS)
  set_tests_properties(CompressionTest.FrictionlessEqualSpheresRainToRandomClosePacking PROPERTIES COST 114)
  set_tests_properties(CompressionTest.SoftDepositionGivesTheSameSpecimenAsTheTestsStiffness PROPERTIES COST 95)
  set_tests_properties(LampCatalogue.TheRegionStepAndColourCheckFindThePebblesTheLogOutlineLosesOrWidens PROPERTIES COST 90)
  set_tests_properties(CompressionTest.APressedSpecimenGivesTheSameBitsAndTheQuasiStaticPlateTheSameCurve PROPERTIES COST 85)
  set_tests_properties(HardCatalogue.TheRimsDarkLineClosesTheOutlineOfANeutralStoneMeetingItsShadow PROPERTIES COST 25)
  set_tests_properties(CompressionTest.AResumeAfterAKillAtARandomStepGivesTheSameBits PROPERTIES COST 63)
  set_tests_properties(CompressionTest.AtRestTheFloorCarriesTheWeightAndPressureRisesWithStrain PROPERTIES COST 45)
  set_tests_properties(ClumpSamples.EverySampleMatchesItsSilhouettes PROPERTIES COST 23)
  set_tests_properties(CompressionTest.ASizeTableDrawsEachClassByMass PROPERTIES COST 16)
endif()

# The sanitizers' build runs the same tests several times slower (ASan's shadow memory, UBSan's
# checks, -O1): its preset scales every timeout by PEBBLEDEM_TEST_TIMEOUT_SCALE, so a hung test
# still fails there but a loaded CI machine does not time a sound one out.
set(PEBBLEDEM_TEST_TIMEOUT_SCALE 1 CACHE STRING "Factor on every test's TIMEOUT")
if(NOT PEBBLEDEM_TEST_TIMEOUT_SCALE EQUAL 1)
  get_directory_property(all_tests TESTS)
  foreach(t IN LISTS all_tests)
    get_test_property(${t} TIMEOUT seconds)
    if(seconds)
      math(EXPR seconds "${seconds} * ${PEBBLEDEM_TEST_TIMEOUT_SCALE}")
      set_tests_properties(${t} PROPERTIES TIMEOUT ${seconds})
    endif()
  endforeach()
endif()
