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

# small_bed FILE [LINE...]: the command tests' small bed of the shipped analytic clumps, ten times
# softer springs and a fast plate (runs of seconds; the physics is tested in
# compression_slow_test), with LINEs added to its [deposition] table. Tables may be appended.
small_bed() {
  local file=$1
  shift
  local extra=""
  for line in "$@"; do extra+="$line"$'\n'; done
  cat >"$file" <<TOML
library = "$(cd "$(dirname "${BASH_SOURCE[0]}")/../../samples/library" && pwd)"
seed = 5
[container]
length_m = 0.08
width_m = 0.07
height_m = 0.08
[specimen]
layer_thickness_m = 0.04
[plate]
length_m = 0.05
width_m = 0.045
thickness_m = 0.005
speed_mm_per_min = 3000
[material]
kn_N_per_m = 4.8e5
ks_N_per_m = 2.4e6
[settle]
# The last settle to 1e-3 (the default 1e-4 is a measurement's) and every settle at most half a
# second: a bed at friction 0.1 creeps on for the default 3 s.
max_time_s = 0.5
test_max_unbalanced_ratio = 1e-3
[compression]
record_every_percent = 0.05
# Below the apparatus's scale (a pebble is half the layer) and pressed fast: the verdict's
# thresholds are set so that these machinery tests build on their runs; the verdict itself is
# tested in compression_slow_test and micro_analysis_test.
max_inertial_number = 1.0
[validity]
min_plate_pebbles = 0
max_floor_pebble_share = 10.0
max_overlap_fraction = 0.5
[deposition]
region_height_m = 0.03
${extra}
TOML
}

