#!/usr/bin/env bash
# The paper's two studies on a configuration, timed: the friction calibration against the paper's
# laboratory curve (Table 1), on one specimen made at friction 0.37 (deposition.friction), then
# the size study at the calibrated friction (specimens made at 0.37 too). Prints the comparison
# with the paper and the wall time of each; the study folders stay in OUT. Resumable: run it
# again with the same OUT to finish an interrupted one.
#   bench/studies.sh [CONFIG] [OUT] [FRICTIONS] [RATIOS]
#   bench/studies.sh samples/demo.toml demo-studies 0.5:0.9:0.1     # the demo scale
#   bench/studies.sh samples/paper.toml paper-studies 0.3:1.1:0.2   # the paper's configuration
set -euo pipefail
cd "$(dirname "$0")/.."
config=${1:-samples/demo.toml}
out=${2:-studies-out}
frictions=${3:-0.5:0.9:0.1}
ratios=${4:-1.0,1.1,1.3,1.5}
bin=build/release/app/pebbledem
t0=$(date +%s)
"$bin" calibrate "$config" --reference paper --friction "$frictions" \
  --set deposition.friction=0.37 -o "$out/calibration"
t1=$(date +%s)
best=$(sed -n 's/^ *"best_friction": \([0-9.]*\),*$/\1/p' "$out/calibration/calibration.json")
status=0
"$bin" study size "$config" --ratios "$ratios" --set "material.friction=$best" \
  --set deposition.friction=0.37 -o "$out/size" || status=$?
t2=$(date +%s)
cat "$out/calibration/comparison.md" "$out/size/comparison.md"
echo "$config: calibration $((t1 - t0)) s; size study at friction $best: $((t2 - t1)) s ($(nproc) cores)"
exit "$status"
