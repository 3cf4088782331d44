#!/usr/bin/env bash
# check_linkage.sh BINARY PATTERN
# Fails (exit 1) if BINARY needs, directly or through the libraries it loads, any shared library
# whose name matches the extended regular expression PATTERN.
set -euo pipefail
binary=$1
pattern=$2
libs=$(ldd "$binary" | awk '{print $1}')
bad=$(printf '%s\n' "$libs" | grep -Ei "$pattern" || true)
if [ -n "$bad" ]; then
  echo "$binary links forbidden libraries:" >&2
  printf '  %s\n' $bad >&2
  exit 1
fi
echo "$binary: $(printf '%s\n' "$libs" | wc -l) shared libraries, none matching /$pattern/"
