# Shared by the command tests: a scratch folder removed at exit, and `check NAME CONDITION...`
# counting passes and failures; `finish` prints the counts and fails if any check failed.
# Source it after setting `bin`.
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
passes=0

check() {  # check NAME CONDITION...
  local name=$1
  shift
  if "$@"; then
    passes=$((passes + 1))
  else
    echo "FAILED: $name" >&2
    failures=$((failures + 1))
  fi
}

finish() {
  echo "$passes passed, $failures failed"
  test "$failures" -eq 0
}
