#!/usr/bin/env bash
# Fails if any C++ file of the project differs from what clang-format (.clang-format) makes of it.
set -euo pipefail
clang_format=$1
root=$2
cd "$root"
mapfile -t files < <(git ls-files -- '*.h' '*.cc' '*.cpp' 2>/dev/null || find . -name '*.h' -o -name '*.cc' | grep -v '^./build')
if [ ${#files[@]} -eq 0 ]; then
  echo "no C++ files found under $root" >&2
  exit 1
fi
"$clang_format" --dry-run --Werror "${files[@]}"
echo "clang-format: ${#files[@]} files clean"
