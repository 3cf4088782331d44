# pebbledem::report: figures (drawn by gnuplot, run as a program) and report.html for a library,
# a run or a study folder. Reads the folders' CSV files; no image, mesh or solver library.
add_library(pebbledem_report STATIC src/figure.cc src/report.cc)
add_library(pebbledem::report ALIAS pebbledem_report)
target_include_directories(pebbledem_report PUBLIC include)
target_link_libraries(pebbledem_report
  PUBLIC pebbledem::core
  PRIVATE pebbledem::study fmt::fmt)
