# pebbledem::report: figures (drawn by gnuplot, run as a program) and report.html for a library,
# a run or a study folder. Reads the folders' CSV and VTK files; no image, mesh or solver library.
#
# The page's 3D viewer (viewer/viewer.js with three.js) is bundled into one script at build time:
# npm installs the versions pinned in viewer/package-lock.json from the npm registry, esbuild
# bundles and minifies, and the script is compiled into the library as text, so a report page
# fetches nothing when it opens. Without npm the library builds without the viewer.
option(PEBBLEDEM_VIEWER "Bundle the report page's 3D viewer (needs npm and the npm registry)" ON)
find_program(PEBBLEDEM_NPM npm)

add_library(pebbledem_report STATIC src/figure.cc src/report.cc src/page.cc src/run_files.cc
  src/series.cc src/run_page.cc src/library_page.cc src/study_page.cc)
pebbledem_own_warnings(pebbledem_report)
add_library(pebbledem::report ALIAS pebbledem_report)
target_include_directories(pebbledem_report PUBLIC include PRIVATE src)
target_link_libraries(pebbledem_report
  PUBLIC pebbledem::core
  PRIVATE pebbledem::study fmt::fmt nlohmann_json::nlohmann_json)

if(PEBBLEDEM_VIEWER AND PEBBLEDEM_NPM)
  set(viewer ${CMAKE_CURRENT_BINARY_DIR}/viewer)
  set(source ${CMAKE_CURRENT_SOURCE_DIR}/viewer)
  add_custom_command(
    OUTPUT ${viewer}/installed.stamp
    COMMAND ${CMAKE_COMMAND} -E make_directory ${viewer}
    COMMAND ${CMAKE_COMMAND} -E copy ${source}/package.json ${source}/package-lock.json ${viewer}
    COMMAND ${PEBBLEDEM_NPM} ci --prefix ${viewer} --no-audit --no-fund --loglevel=error
    COMMAND ${CMAKE_COMMAND} -E touch ${viewer}/installed.stamp
    DEPENDS ${source}/package.json ${source}/package-lock.json
    COMMENT "npm: installing three.js and esbuild for the report's 3D viewer"
    VERBATIM)
  add_custom_command(
    OUTPUT ${viewer}/viewer_script.cc
    COMMAND ${CMAKE_COMMAND} -E copy ${source}/viewer.js ${viewer}/viewer.js
    COMMAND ${viewer}/node_modules/.bin/esbuild ${viewer}/viewer.js --bundle --minify
            --format=iife --target=es2020 --legal-comments=none --log-level=warning
            --outfile=${viewer}/viewer.bundle.js
    COMMAND ${CMAKE_COMMAND} -DINPUT=${viewer}/viewer.bundle.js -DOUTPUT=${viewer}/viewer_script.cc
            -DNAME=ViewerScript -DNAMESPACE=pebbledem::report
            -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
    DEPENDS ${source}/viewer.js ${viewer}/installed.stamp ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
    COMMENT "esbuild: bundling the report's 3D viewer"
    VERBATIM)
  target_sources(pebbledem_report PRIVATE ${viewer}/viewer_script.cc)
  target_compile_definitions(pebbledem_report PRIVATE PEBBLEDEM_HAS_VIEWER=1)
else()
  message(STATUS "pebbledem: report pages without the 3D viewer (PEBBLEDEM_VIEWER=${PEBBLEDEM_VIEWER}, npm: ${PEBBLEDEM_NPM})")
endif()
