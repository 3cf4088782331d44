#!/usr/bin/env bash
# `pebbledem calibrate` and `pebbledem study` as a user runs them, on a small bed of the shipped
# analytic clumps (softer springs, a fast plate: runs of seconds). The calibration must find the
# friction that made a synthetic reference curve (a run at friction 0.55) within one sweep step,
# and closer after the golden-section refinement; a study killed half-way and started again keeps
# its finished runs and gives the same table. Usage: calibrate_test.sh PATH/TO/pebbledem
set -uo pipefail
bin=$1
source "$(dirname "$0")/lib.sh"

# The specimen is made at friction 0.4 whatever the test's friction (deposition.friction), so
# every run of the sweep presses the same bed and the friction alone changes the curve.
small_bed "$work/small.toml" "friction = 0.4"
printf '[output]\nvtk = false\n' >>"$work/small.toml"
best() {  # best STUDY: the calibrated friction in calibration.json
  sed -n 's/^ *"best_friction": \([0-9.]*\),*$/\1/p' "$1/calibration.json"
}
within() {  # within A B TOL
  awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(a != "" && d <= t + 1e-9) }'
}

# The synthetic laboratory curve: one run at friction 0.55.
awk '{ print } /^\[material\]$/ { print "friction = 0.55" }' "$work/small.toml" >"$work/ref.toml"
"$bin" --quiet simulate "$work/ref.toml" -o "$work/reference" >/dev/null 2>"$work/err"
check "reference run exits 0" test "$?" -eq 0
cat "$work/err" >&2

# Sweep 0.1 .. 0.9 in steps of 0.2: 0.55 lies between 0.5 and 0.7.
"$bin" calibrate "$work/small.toml" --reference "$work/reference/pressure_strain.csv" \
  --friction 0.1:0.9:0.2 -o "$work/cal" >"$work/out" 2>"$work/err"
check "calibrate exits 0" test "$?" -eq 0
cat "$work/out"
for f in calibration.csv calibration_summary.csv coefficients.csv calibration.json comparison.csv comparison.md metadata.json; do
  check "calibrate wrote $f" test -s "$work/cal/$f"
done
check "calibration.csv: 5 runs" test "$(grep -c finished "$work/cal/calibration.csv")" -eq 5
check "calibration.csv header" grep -q "^friction,seed,rmse_kPa,peak_kPa,run" "$work/cal/calibration.csv"
sweep_best=$(best "$work/cal")
check "sweep finds 0.55 within one step (0.2): $sweep_best" within "$sweep_best" 0.55 0.2
check "every run has its own folder" test "$(ls -d "$work"/cal/runs/*/ | wc -l)" -eq 5
check "comparison names the paper's 0.37" grep -q "calibrated friction,least RMSE,,0.37," "$work/cal/comparison.csv"
check "comparison recomputes 3.37" grep -q 'simulation 1 (Table 1), recomputed",against the laboratory curve,kPa,3.37,3.367'  "$work/cal/comparison.csv"

# The same study again with a refinement: the sweep's runs are kept, four more narrow it.
"$bin" calibrate "$work/small.toml" --reference "$work/reference/pressure_strain.csv" \
  --friction 0.1:0.9:0.2 --refine 4 -o "$work/cal" >"$work/out" 2>"$work/err"
check "refined calibrate exits 0" test "$?" -eq 0
check "sweep runs kept" test "$(grep -c 'finished before: kept' "$work/err")" -eq 5
check "refinement: 9 runs" test "$(grep -c finished "$work/cal/calibration.csv")" -eq 9
refined_best=$(best "$work/cal")
check "refinement brings it within half a step (0.1): $refined_best" within "$refined_best" 0.55 0.1

# Killed half-way (the command and its runs), then started again: finished runs are kept, the
# others run or resume, and the table is the uninterrupted one.
setsid "$bin" --quiet calibrate "$work/small.toml" --reference "$work/reference/pressure_strain.csv" \
  --friction 0.1:0.9:0.2 -o "$work/killed" >/dev/null 2>&1 &
pid=$!
for _ in $(seq 1200); do
  test "$(ls "$work"/killed/runs/*/metadata.json 2>/dev/null | wc -l)" -ge 2 && break
  sleep 0.05
done
kill -9 -- "-$pid" 2>/dev/null
wait "$pid" 2>/dev/null
check "killed with runs left to do" test "$(ls "$work"/killed/runs/*/metadata.json | wc -l)" -lt 5
"$bin" calibrate "$work/small.toml" --reference "$work/reference/pressure_strain.csv" \
  --friction 0.1:0.9:0.2 -o "$work/killed" >/dev/null 2>"$work/err"
check "restarted calibrate exits 0" test "$?" -eq 0
check "restarted: finished runs kept" grep -q "finished before: kept" "$work/err"
head -6 "$work/cal/calibration.csv" | grep sweep >"$work/a"
grep sweep "$work/killed/calibration.csv" >"$work/b"
check "restarted: the same table as uninterrupted" cmp -s "$work/a" "$work/b"

# The size study: two ratios, its tables and the comparison with the paper. At 1.6 the 20 mm
# dumbbell (32 mm) no longer fits the 30 mm rain layer: the layer is raised for it, and said so.
"$bin" --quiet study size "$work/small.toml" --ratios 1.0,1.6 -o "$work/size" >"$work/out" 2>"$work/err"
check "study size exits 0" test "$?" -eq 0
cat "$work/err" >&2
# Both run to the end; at 1.6 (pebbles of 0.8 layers) the plate may find no pebble in its 2.3 mm
# below the lid's height, and the verdict says so (an infinite inertial number: no load).
check "study.csv: 2 runs" test "$(grep -cE ',(finished|invalid: .*)$' "$work/size/study.csv")" -eq 2
check "study.csv header" grep -q "^specimen.size_ratio,seed,peak_kPa,final_kPa,run" "$work/size/study.csv"
check "study: Table 2 of both" test "$(grep -c '^1.6,5,' "$work/size/study_contact_forces.csv")" -eq 6
check "study: PDFs at 3.39 %" grep -q '^1.0,5,3.39,' "$work/size/study_force_pdf.csv"
check "study: directions at 5.65 %" grep -q '^1.6,5,5.65,XOY' "$work/size/study_directions.csv"
check "study: comparison with the paper" grep -q "38.8" "$work/size/comparison.md"
check "study: rain layer raised at 1.6" grep -q "raised to 1.25 x the largest clump, 32.0 mm" "$work/size/runs/size_ratio=1.6_seed5/metadata.json"
check "study: not at 1.0" grep -q "above the rim\"" "$work/size/runs/size_ratio=1.0_seed5/metadata.json"
# The Python reader on the study: a row a run, each run's peak its own curve's (read_run).
cat >"$work/study_check.py" <<'PY'
import os, sys
sys.path.insert(0, sys.argv[2])
import pebbledem
study = pebbledem.read_study(sys.argv[1])
assert study.kind == "study" and len(study.runs) == 2, study.runs
for _, row in study.runs.iterrows():
    run = pebbledem.read_run(os.path.join(sys.argv[1], row.run))
    assert abs(run.curve.pressure_kPa.max() - row.peak_kPa) <= 1e-3 * max(1.0, row.peak_kPa), (row.run, row.peak_kPa)
assert set(study.curves["specimen.size_ratio"]) == {1.0, 1.6}, study.curves.columns
PY
check "python reader: the study's runs and their curves" /usr/bin/python3 "$work/study_check.py" "$work/size" "$(dirname "$0")/../../python"

# A study of the library itself (e.g. one library per sphere count): a path per value, relative
# to the configuration's folder.
cp -r "$(dirname "$0")/../../samples/library" "$work/library-copy"
"$bin" --quiet study library "$work/small.toml" --values library-copy -o "$work/libs" >/dev/null 2>"$work/err"
check "study library exits 0" test "$?" -eq 0
check "study library: the run" grep -q "^library-copy,5,[0-9.]*,[0-9.]*,runs/library=library-copy_seed5,finished" "$work/libs/study.csv"

# Mistakes: one line naming the option or file, exit 1, no run started.
"$bin" calibrate "$work/small.toml" --friction 0.1,abc -o "$work/bad" 2>"$work/err"
check "bad friction: exit 1" test "$?" -eq 1
check "bad friction: named" grep -q "material.friction = abc: expected a number >= 0" "$work/err"
check "bad friction: no run" test ! -e "$work/bad/runs"
"$bin" calibrate "$work/small.toml" --reference "$work/none.csv" -o "$work/bad" 2>"$work/err"
check "missing reference: exit 1" test "$?" -eq 1
check "missing reference: named" grep -q "none.csv: cannot be read" "$work/err"
"$bin" study material.frction "$work/small.toml" --values 0.3 -o "$work/bad" 2>"$work/err"
check "unknown key: exit 1" test "$?" -eq 1
check "unknown key: named" grep -q "material.frction: unknown key" "$work/err"

finish
