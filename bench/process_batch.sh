#!/usr/bin/env bash
# `pebbledem process` over the 12 shipped photo sets, end to end as a user runs it (vision:
# decode, edges, curves, masks, QA images; clump builder: fits, spheres, streamlining, mass
# properties, the library), on 1 and on 2 threads in the same run. Prints each stage's time from
# the run's metadata.json, per pebble, and the speed-up.
# Usage: bench/process_batch.sh [build/release/app/pebbledem] [extra process options...]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="${1:-$here/build/release/app/pebbledem}"
shift || true
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
sets=$(find "$here/samples/photosets" -mindepth 2 -maxdepth 2 -name pebble.toml | wc -l)
"$bin" --quiet --threads 1 process "$here/samples/photosets" -o "$out/warm" "$@" >/dev/null
for t in 1 2; do
  start=$(date +%s.%N)
  "$bin" --quiet --threads "$t" process "$here/samples/photosets" -o "$out/t$t" "$@" >/dev/null
  end=$(date +%s.%N)
  vision=$(grep -o '"vision": [0-9.e+-]*' "$out/t$t/metadata.json" | grep -o '[0-9.e+-]*$')
  clumps=$(grep -o '"clump builder": [0-9.e+-]*' "$out/t$t/metadata.json" | grep -o '[0-9.e+-]*$')
  spheres=$(awk -F, 'NR > 1 { s += $3; n++ } END { printf "%.1f", s / n }' "$out/t$t/clumps.csv")
  awk -v t="$t" -v n="$sets" -v a="$start" -v b="$end" -v v="$vision" -v c="$clumps" -v s="$spheres" 'BEGIN {
    printf "%d thread(s): %.2f s in all, %.3f s per pebble (vision %.3f s, clump builder %.3f s per pebble), %s spheres per clump\n", t, b - a, (b - a) / n, v / n, c / n, s }'
  eval "wall$t=\$(awk -v a=\"\$start\" -v b=\"\$end\" 'BEGIN { print b - a }')"
done
awk -v one="$wall1" -v two="$wall2" 'BEGIN { printf "speed-up on 2 threads: %.2fx\n", one / two }'
