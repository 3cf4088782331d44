#!/usr/bin/env bash
# The vision stage over the 12 shipped photo sets, end to end as a user runs it (decode, edges,
# curves, masks, QA images, summary), on 1 and on 2 threads in the same run; prints both and the
# speed-up. Usage: bench/vision_batch.sh [build/release/app/pebbledem]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="${1:-$here/build/release/app/pebbledem}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
seconds() {
  local start end
  start=$(date +%s.%N)
  "$bin" --quiet --threads "$1" process "$here/samples/photosets" -o "$out/t$1" >/dev/null
  end=$(date +%s.%N)
  awk -v a="$start" -v b="$end" 'BEGIN { printf "%.3f", b - a }' 
}
"$bin" --quiet --threads 1 process "$here/samples/photosets" -o "$out/warm" >/dev/null  # page cache
one=$(seconds 1)
two=$(seconds 2)
sets=$(ls -d "$here"/samples/photosets/*/ | wc -l)
awk -v n="$sets" -v one="$one" -v two="$two" 'BEGIN {
  printf "photo sets: %d\n1 thread:  %.2f s (%.3f s per set)\n2 threads: %.2f s (%.3f s per set)\n", n, one, one / n, two, two / n
  printf "speed-up on 2 threads: %.2fx\n", one / two }' 
