#!/usr/bin/env bash
# The paper's two studies at the paper's configuration (samples/paper.toml: full-size box and
# plate, 200 mm/min): the friction calibration against the paper's laboratory curve (Table 1),
# on one specimen made at friction 0.37 (deposition.friction), then the size study at the
# calibrated friction (specimens made at 0.37 as in the calibration). Prints the tables and the comparison with the paper; the study folders
# stay in OUT. Resumable: run it again with the same OUT to finish an interrupted one.
#   bench/studies_paper.sh [OUT] [FRICTIONS] [RATIOS]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-studies-paper}
frictions=${2:-0.3,0.5,0.7,0.9,1.1}
ratios=${3:-1.0,1.1,1.3,1.5}
bin=build/release/app/pebbledem
t0=$(date +%s)
"$bin" calibrate samples/paper.toml --reference paper --friction "$frictions" \
  --set deposition.friction=0.37 -o "$out/calibration"
t1=$(date +%s)
best=$(sed -n 's/^ *"best_friction": \([0-9.]*\),*$/\1/p' "$out/calibration/calibration.json")
"$bin" study size samples/paper.toml --ratios "$ratios" --set "material.friction=$best" \
  --set deposition.friction=0.37 -o "$out/size"
t2=$(date +%s)
cat "$out/calibration/comparison.md" "$out/size/comparison.md"
echo "calibration: $((t1 - t0)) s; size study at friction $best: $((t2 - t1)) s ($(nproc) cores)"
