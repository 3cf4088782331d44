# Compiler warnings and sanitizers for the project's own targets (third-party headers are SYSTEM).
# Each of the project's targets takes them PRIVATE (pebbledem_own_warnings), so they never reach
# a program that embeds a library, in this tree (add_subdirectory) or installed: its own code is
# compiled with its own flags, never this project's -Werror.
add_library(pebbledem_warnings INTERFACE)
target_compile_options(pebbledem_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wold-style-cast -Wconversion -Wno-sign-conversion
  -Wnon-virtual-dtor -Woverloaded-virtual -Wcast-align -Wnull-dereference -Wdouble-promotion
  -Wformat=2 -Wimplicit-fallthrough -Wmisleading-indentation
  $<$<CXX_COMPILER_ID:GNU>:-Wduplicated-cond -Wlogical-op>)
if(PEBBLEDEM_WERROR)
  target_compile_options(pebbledem_warnings INTERFACE -Werror)
endif()

if(PEBBLEDEM_SANITIZE)
  target_compile_options(pebbledem_warnings INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(pebbledem_warnings INTERFACE -fsanitize=address,undefined)
endif()
if(PEBBLEDEM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PEBBLEDEM_FUZZ needs clang (libFuzzer): use the fuzz preset")
  endif()
  # Every library instrumented for libFuzzer's coverage, and under the sanitizers; the fuzz
  # targets themselves link libFuzzer's main (fuzz/CMakeLists.txt). "full" is libFuzzer's own
  # (-fsanitize=fuzzer-no-link: edge counters and a callback at every comparison, which guides
  # the mutations through checks of magic numbers and lengths), the fuzz preset's for the long
  # runs; "edges" is the edge counters alone, the asan preset's, whose tests run in the same
  # build: the comparison callbacks made the solver's tests 3.5 to 5 times slower.
  set(PEBBLEDEM_FUZZ_COVERAGE "full" CACHE STRING "libFuzzer coverage: full or edges")
  set_property(CACHE PEBBLEDEM_FUZZ_COVERAGE PROPERTY STRINGS full edges)
  if(PEBBLEDEM_FUZZ_COVERAGE STREQUAL "full")
    set(coverage -fsanitize=fuzzer-no-link)
  elseif(PEBBLEDEM_FUZZ_COVERAGE STREQUAL "edges")
    set(coverage -fsanitize-coverage=inline-8bit-counters,pc-table)
  else()
    message(FATAL_ERROR "PEBBLEDEM_FUZZ_COVERAGE is ${PEBBLEDEM_FUZZ_COVERAGE}: full or edges")
  endif()
  target_compile_options(pebbledem_warnings INTERFACE
    ${coverage} -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(pebbledem_warnings INTERFACE -fsanitize=address,undefined)
endif()

function(pebbledem_own_warnings target)
  target_link_libraries(${target} PRIVATE $<BUILD_INTERFACE:pebbledem_warnings>)
endfunction()
