#!/usr/bin/env bash
# `cmake --install` of a build into a fresh prefix, then a program of one's own (this folder)
# configured with find_package(pebbledem) against it, built and run: the installed command runs,
# and the engine links and gives the closed form. Usage: install_test.sh BUILD_DIR
set -uo pipefail
build=$1
here=$(cd "$(dirname "$0")" && pwd)
source "$here/../app/lib.sh"

cmake --install "$build" --prefix "$work/prefix" >"$work/install.log" 2>&1
check "cmake --install exits 0" test "$?" -eq 0
check "the command is installed" "$work/prefix/bin/pebbledem" --version
check "the package config is installed" test -s "$work/prefix/lib/cmake/pebbledem/pebbledemConfig.cmake"
check "the licence is installed" grep -q "GNU GENERAL PUBLIC LICENSE" "$work/prefix/share/doc/pebbledem/LICENSE"
check "no header of a module the package does not hold" test ! -e "$work/prefix/include/pebbledem/vision"
cmake -S "$here" -B "$work/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" >"$work/configure.log" 2>&1
check "a program of one's own configures with find_package(pebbledem)" test "$?" -eq 0
cat "$work/configure.log" | grep -i "error" >&2
cmake --build "$work/consumer" >"$work/build.log" 2>&1
check "and builds against pebbledem::solver" test "$?" -eq 0
grep -i "error" "$work/build.log" >&2
check "and gives the closed form" "$work/consumer/sphere_at_rest"
# The project's warnings stay its own: the consumer is compiled without -Werror.
check "no -Werror reaches the consumer" bash -c "! grep -q -- -Werror '$work/consumer/build.ninja'"
finish
