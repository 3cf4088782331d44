#!/usr/bin/env bash
# `pebbledem simulate` as a user runs it, on a small bed of the shipped analytic clumps: the run
# folder's files, the refusal to overwrite, and a run killed (kill -9) at a random moment and
# resumed with --resume, whose curve and statistics must equal the uninterrupted run's, byte for
# byte. Usage: simulate_test.sh PATH/TO/pebbledem
set -uo pipefail
bin=$1
source "$(dirname "$0")/lib.sh"

small_bed "$work/small.toml"
printf '[run]\ncheckpoint_every_steps = 3000\n' >>"$work/small.toml"

"$bin" --quiet --threads 2 simulate "$work/small.toml" -o "$work/whole" >"$work/out" 2>"$work/err"
rc=$?
check "simulate exits 0" test "$rc" -eq 0
cat "$work/err" >&2
check "summary printed" grep -q "peak pressure" "$work/out"
for f in config.toml metadata.json pressure_strain.csv contact_forces.csv specimen.json; do
  check "wrote $f" test -s "$work/whole/$f"
done
i=0
for s in 0.00 1.13 2.26 3.39 4.52 5.65; do
  for f in contacts force_pdf directions; do check "wrote ${f}_$s.csv" test -s "$work/whole/${f}_$s.csv"; done
  # The VTK files numbered by checkpoint, as ParaView groups a series.
  for f in spheres_00$i.vtu velocity_00$i.vtp force_chains_00$i.vtp apparatus_00$i.vtp; do
    check "wrote vtk/$f" grep -q "</VTKFile>" "$work/whole/vtk/$f"
    check "vtk/$f: its strain as field data" grep -A1 -q "Name=\"strain_percent\"" "$work/whole/vtk/$f"
  done
  i=$((i + 1))
done
# ParaView's time series: each collection lists the six checkpoints in order, strain as time,
# and every file it names is there, carrying that strain.
for series in spheres velocity force_chains apparatus; do
  pvd=$work/whole/vtk/$series.pvd
  check "vtk/$series.pvd: six checkpoints" test "$(grep -c '<DataSet timestep=' "$pvd")" -eq 6
  check "vtk/$series.pvd: strain as time" test "$(sed -n 's/.*timestep="\([^"]*\)".*/\1/p' "$pvd" | tr '\n' ' ')" = "0 1.13 2.26 3.39 4.52 5.65 "
  for f in $(sed -n 's/.*file="\([^"]*\)".*/\1/p' "$pvd"); do
    strain=$(grep -A1 'Name="strain_percent"' "$work/whole/vtk/$f" | tail -1)
    check "vtk/$series.pvd: $f holds its strain" grep -q "timestep=\"$strain\" part=\"0\" file=\"$f\"" "$pvd"
  done
done
# ParaView itself (pvpython, Debian's paraview) reads the collections: the strains as its time
# steps, the spheres at 2.26 % with their field data, and the plate at 5.65 % where the
# prescribed motion puts it: its zero less 5.65 % of the 40 mm layer, within a micrometre (the
# plate moves a whole number of steps of about 0.1 um each).
cat >"$work/paraview_check.py" <<'PY'
import json, sys
from paraview.simple import PVDReader
from paraview import servermanager
run = sys.argv[1]
notes = json.load(open(run + "/metadata.json"))["notes"]
spheres = PVDReader(FileName=run + "/vtk/spheres.pvd")
assert list(spheres.TimestepValues) == [0.0, 1.13, 2.26, 3.39, 4.52, 5.65], spheres.TimestepValues
spheres.UpdatePipeline(time=2.26)
bed = servermanager.Fetch(spheres)
assert bed.GetNumberOfPoints() == notes["spheres"], (bed.GetNumberOfPoints(), notes["spheres"])
assert bed.GetFieldData().GetArray("strain_percent").GetValue(0) == 2.26
apparatus = PVDReader(FileName=run + "/vtk/apparatus.pvd")
apparatus.UpdatePipeline(time=5.65)
walls = servermanager.Fetch(apparatus)
plate_bottom_mm = 1e3 * min(walls.GetPoint(k)[2] for k in range(8, 16))
expected_mm = notes["plate_zero_mm"] - 0.0565 * 40.0
assert abs(plate_bottom_mm - expected_mm) < 1e-3, (plate_bottom_mm, expected_mm)
print("paraview: 6 time steps, %d spheres, plate at %.4f mm" % (bed.GetNumberOfPoints(), plate_bottom_mm))
PY
check "ParaView reads the collections (pvpython)" pvpython --force-offscreen-rendering "$work/paraview_check.py" "$work/whole"
check "python reader (pandas): the run and the library, each figure against a second source" \
  /usr/bin/python3 "$(dirname "$0")/../python/check_reader.py" "$work/whole" "$(dirname "$0")/../../samples/library"
check "metadata: numbers as numbers" python3 -c "
import json, sys
n = json.load(open(sys.argv[1]))['notes']
assert isinstance(n['porosity'], float) and isinstance(n['clumps'], int), n
assert isinstance(n['quasi_static'], bool) and n['resumed'] is False, n" "$work/whole/metadata.json"
check "curve header" grep -q "^strain_percent,penetration_mm,pressure_kPa,plate_force_N" "$work/whole/pressure_strain.csv"
check "curve reaches 5.65 %" awk -F, 'END { exit !($1 > 5.649 && $1 < 5.651) }' "$work/whole/pressure_strain.csv"
check "Table 2: six checkpoints" test "$(wc -l <"$work/whole/contact_forces.csv")" -eq 7
check "metadata: seed" grep -q '"seed": 5' "$work/whole/metadata.json"
check "metadata: assumptions" grep -q "rainfall: clumps appear" "$work/whole/metadata.json"
check "metadata: the validity verdict" grep -q '"validity": {' "$work/whole/metadata.json"
check "metadata: warnings as an array" grep -q '"warnings": \[' "$work/whole/metadata.json"
check "summary: the verdict" grep -q "^validity: " "$work/out"
check "summary: pebbles under the plate" grep -q "^under the plate: [0-9]* pebbles" "$work/out"
check "porosity profile" grep -q "^z_low_mm,z_high_mm,porosity" "$work/whole/porosity_profile.csv"
# The specimen's porosity is the interior's, the whole layer's beside it.
check "specimen: both porosities" grep -q '"porosity_layer"' "$work/whole/specimen.json"
# Its layer is 3.5 mean diameters deep: an interior a diameter from walls, floor and top exists.
check "specimen: the porosity is the interior's" grep -q '"porosity_interior": true' "$work/whole/specimen.json"
check "summary: the porosity's region" grep -q "porosity [0-9.]* (interior; whole layer" "$work/out"
check "no temporary file left" test -z "$(find "$work/whole" -name '.*tmp*')"

"$bin" --quiet simulate "$work/small.toml" -o "$work/whole" 2>"$work/err"
check "rerun into a finished run: exit 1" test "$?" -eq 1
check "rerun into a finished run: --force named" grep -q "pass --force" "$work/err"
"$bin" --quiet simulate --resume "$work/whole" 2>"$work/err"
check "resume of a finished run: exit 1" test "$?" -eq 1

# Kill -9 at a random moment after the first restart files, resume, compare.
"$bin" --quiet --threads 2 simulate "$work/small.toml" -o "$work/killed" >/dev/null 2>&1 &
pid=$!
for _ in $(seq 600); do
  test -e "$work/killed/checkpoint/driver.json" && break
  sleep 0.05
done
sleep "$(awk -v r="$RANDOM" 'BEGIN { printf "%.2f", r / 32768 * 4 }')"
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
check "killed run left no metadata" test ! -e "$work/killed/metadata.json"
"$bin" --quiet simulate "$work/small.toml" -o "$work/killed" 2>"$work/err"
check "unfinished run: refused without --resume" grep -q "simulate --resume" "$work/err"
"$bin" --quiet --threads 2 simulate --resume "$work/killed" >/dev/null 2>"$work/err"
check "resume exits 0" test "$?" -eq 0
for f in pressure_strain.csv contact_forces.csv specimen.json contacts_5.65.csv; do
  check "resumed $f identical" cmp -s "$work/whole/$f" "$work/killed/$f"
done
check "resume recorded" grep -q '"resumed": true' "$work/killed/metadata.json"
check "resumed vtk/spheres.pvd lists every checkpoint" cmp -s "$work/whole/vtk/spheres.pvd" "$work/killed/vtk/spheres.pvd"

# One specimen, many tests: the finished run's specimen pressed again with its own
# configuration gives its bits; with the quasi-static plate and another friction it runs, and
# says so; a configuration that makes another specimen is refused naming the key.
check "the run saved its specimen" test -s "$work/whole/specimen/driver.json"
"$bin" --quiet --threads 2 simulate "$work/small.toml" -o "$work/again" --specimen "$work/whole" \
  >/dev/null 2>"$work/err"
check "pressed specimen exits 0" test "$?" -eq 0
for f in pressure_strain.csv contact_forces.csv contacts_5.65.csv; do
  check "pressed specimen: $f identical" cmp -s "$work/whole/$f" "$work/again/$f"
done
check "pressed specimen recorded" grep -q "\"specimen_from\": \"$work/whole\"" "$work/again/metadata.json"
# --force over a finished run replaces the run's files and keeps the user's.
echo "my notes" >"$work/again/notes.txt"
"$bin" --quiet --threads 2 simulate "$work/small.toml" -o "$work/again" --specimen "$work/whole" \
  --force >/dev/null 2>"$work/err"
check "--force over a finished run exits 0" test "$?" -eq 0
check "--force keeps a file no run writes" grep -qx "my notes" "$work/again/notes.txt"
check "--force: the run again, the same curve" cmp -s "$work/whole/pressure_strain.csv" \
  "$work/again/pressure_strain.csv"
cp "$work/small.toml" "$work/qs.toml"
sed -i 's/^speed_mm_per_min = 3000$/speed_mm_per_min = 3000\ncontrol = "quasi_static"\nmax_speed_mm_per_min = 12000/' "$work/qs.toml"
# Another friction for the test; the making's stays the specimen's (it follows
# material.friction unless given).
sed -i 's/^kn_N_per_m = 4.8e5$/kn_N_per_m = 4.8e5\nfriction = 0.6/' "$work/qs.toml"
sed -i 's/^region_height_m = 0.03$/region_height_m = 0.03\nfriction = 0.37/' "$work/qs.toml"
"$bin" --quiet --threads 2 simulate "$work/qs.toml" -o "$work/qs" --specimen "$work/whole" \
  >/dev/null 2>"$work/err"
check "quasi-static press exits 0" test "$?" -eq 0
cat "$work/err" >&2
check "quasi-static: the speed column" grep -q ",plate_speed_mm_per_min$" "$work/qs/pressure_strain.csv"
check "quasi-static: within the bounds" awk -F, 'NR > 1 && ($13 < 3000 * 0.999999 || $13 > 12000 * 1.000001) { bad = 1 } END { exit bad }' "$work/qs/pressure_strain.csv"
check "quasi-static: stated" grep -q "the quasi-static plate: each row" "$work/qs/metadata.json"
sed 's/^layer_thickness_m = 0.04$/layer_thickness_m = 0.035/' "$work/small.toml" >"$work/other.toml"
"$bin" --quiet simulate "$work/other.toml" -o "$work/other" --specimen "$work/whole" 2>"$work/err"
check "another specimen's configuration: exit 1" test "$?" -eq 1
check "another specimen's configuration: named" grep -q "driver.json: specimen_options" "$work/err"

# A plate that touches nothing (a 10 mm layer of 25 mm pebbles: one left, beside the plate): not
# valid because it pressed nothing, not "not quasi-static, inertial number inf", no "-1 mm".
samples=$(cd "$(dirname "${BASH_SOURCE[0]}")/../../samples" && pwd)
cat >"$work/thin.toml" <<TOML
library = "$samples/library-photos"
seed = 1
[container]
length_m = 0.1
width_m = 0.1
height_m = 0.1
[specimen]
layer_thickness_m = 0.01
[plate]
length_m = 0.05
width_m = 0.05
TOML
"$bin" --threads 1 simulate "$work/thin.toml" -o "$work/thin" >"$work/thin.out" 2>&1
check "a plate on nothing: exit 0" test "$?" -eq 0
check "a plate on nothing: not valid" grep -q '"valid": false' "$work/thin/metadata.json"
check "a plate on nothing: it pressed nothing" grep -q "it pressed nothing" "$work/thin.out"
check "a plate on nothing: no load on the plate" grep -q "kPa, no load on the plate" "$work/thin.out"
check "a plate on nothing: it touched no pebble" grep -q "the plate touched no pebble" "$work/thin.out"
check "a plate on nothing: no inertial number inf" bash -c "! grep -q 'inertial number inf' '$work/thin.out'"
check "a plate on nothing: no -1 mm" bash -c "! grep -q -- '-1.00 mm' '$work/thin.out'"

# A run that could never end is refused before anything is written, naming the file and the
# keys to check (kn = 1e15 N/m: a step of 3e-10 s and 5e8 compression steps; a box of 20 x 15 m:
# 1.3 million pebbles); --no-limits starts it regardless (stopped here after a few seconds).
sed -e '/^\[material\]/,$d' "$work/thin.toml" >"$work/stiff.toml"
printf '[material]\nkn_N_per_m = 1e15\n' >>"$work/stiff.toml"
"$bin" --threads 1 simulate "$work/stiff.toml" -o "$work/stiff" >"$work/stiff.out" 2>&1
check "kn = 1e15: exit 1" test "$?" -eq 1
check "kn = 1e15: names the file and the key" grep -q "stiff.toml: the compression alone would take about .* steps .*material.kn_N_per_m.*--no-limits" "$work/stiff.out"
check "kn = 1e15: nothing written" test ! -e "$work/stiff"
sed -e 's/^length_m = 0.1$/length_m = 20.0/' -e 's/^width_m = 0.1$/width_m = 15.0/' "$work/thin.toml" >"$work/huge.toml"
"$bin" --threads 1 simulate "$work/huge.toml" -o "$work/huge" >"$work/huge.out" 2>&1
check "a 20 x 15 m box: exit 1" test "$?" -eq 1
check "a 20 x 15 m box: names the keys" grep -q "huge.toml: about .* pebbles of .* spheres in all, above the limit.*container" "$work/huge.out"
timeout 5 "$bin" --threads 1 simulate "$work/stiff.toml" -o "$work/stiff" --no-limits >"$work/nolimits.out" 2>&1
check "--no-limits: it runs (stopped by the timeout)" test "$?" -eq 124
check "--no-limits: the run folder is there" test -e "$work/stiff/config.toml"

finish
