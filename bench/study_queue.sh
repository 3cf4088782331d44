#!/usr/bin/env bash
# Which is faster for a study on this machine: one run per core (each single-threaded), or one
# run at a time with every core? The same two runs of CONFIG (friction 0.3 and 0.4) both ways,
# in the same session; prints the wall times and their ratio.
#   bench/study_queue.sh [PEBBLEDEM] [CONFIG]   (default: build/release/app/pebbledem, samples/small.toml)
set -euo pipefail
bin=${1:-build/release/app/pebbledem}
config=${2:-samples/small.toml}
cores=$(nproc)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
timed() {  # timed NAME ARGS...: wall seconds of `pebbledem ARGS...`
  local name=$1
  shift
  local t0 t1
  t0=$(date +%s.%N)
  "$bin" --quiet "$@" >/dev/null
  t1=$(date +%s.%N)
  awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }'
}
per_core=$(timed per-core --threads "$cores" study material.friction "$config" --values 0.3,0.4 \
  --jobs "$cores" -o "$work/per-core")
one_at_a_time=$(timed one --threads "$cores" study material.friction "$config" --values 0.3,0.4 \
  --jobs 1 -o "$work/one")
# The two ways must give the same curves (the runs are independent of the queue).
cmp -s "$work/per-core/study.csv" "$work/one/study.csv" && same=yes || same=no
echo "cores $cores; 2 runs of $config"
echo "one run per core ($cores runs at once, 1 thread each): $per_core s"
echo "one run at a time ($cores threads each):              $one_at_a_time s"
awk -v a="$per_core" -v b="$one_at_a_time" 'BEGIN { printf "speed of one-per-core over one-at-a-time: %.2f\n", b / a }'
echo "identical study.csv both ways: $same"
