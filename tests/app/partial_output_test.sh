#!/usr/bin/env bash
# No partial output on error, for every command: a bad input exits 1 with one line naming the
# file and the field, and leaves the output folder as it was before (nothing half-written, an
# earlier good output kept, no staging folder left beside it). Usage: partial_output_test.sh
# PATH/TO/pebbledem
set -uo pipefail
bin=$1
source "$(dirname "$0")/lib.sh"
samples=$(cd "$(dirname "$0")/../../samples" && pwd)

run() {  # run ARGS...: sets rc, out, err
  out=$("$bin" --quiet "$@" 2>"$work/stderr") && rc=0 || rc=$?
  err=$(cat "$work/stderr")
}
one_line() { test "$(printf '%s\n' "$err" | wc -l)" -eq 1; }
# tree DIR: every path under DIR (hidden ones too) with its content's checksum, to compare a
# folder before and after a failed command.
tree() { (cd "$1" && find . -type f -exec md5sum {} + | sort -k2; find . | sort); }
# nothing_beside DIR: no staging folder (.NAME.partial, .NAME.old) left beside DIR.
nothing_beside() { test -z "$(ls -A "$(dirname "$1")" | grep -F ".$(basename "$1")." || true)"; }

# --- export --bed with a bad bed file: no meshes written, an earlier export kept. ---
cat >"$work/good_bed.csv" <<CSV
clump,template,scale,x_m,y_m,z_m,qw,qx,qy,qz,template_id
0,0,1,0.02,0.02,0.01,1,0,0,0,sphere-10mm
1,1,1,0.06,0.02,0.01,1,0,0,0,dumbbell-20mm
CSV
mkdir -p "$work/bad-run"
sed 's/,dumbbell-20mm$/,no-such-clump/' "$work/good_bed.csv" >"$work/bad-run/specimen_clumps.csv"
run export "$samples/library" --subdivisions 0 -o "$work/meshes" --bed "$work/bad-run"
check "export, bad bed: exit 1" test "$rc" -eq 1
check "export, bad bed: one line" one_line
check "export, bad bed: names file, field and line" \
  grep -q "bad-run/specimen_clumps.csv: template_id (line 3) = \"no-such-clump\": expected" <<<"$err"
check "export, bad bed: no mesh folder" test ! -e "$work/meshes"
check "export, bad bed: nothing beside it" nothing_beside "$work/meshes"
run export "$samples/library" --subdivisions 0 -o "$work/meshes" --bed "$work/good_bed.csv"
check "export, good bed: exit 0" test "$rc" -eq 0
check "export, good bed: bed.stl" test -s "$work/meshes/bed.stl"
echo "mine" >"$work/meshes/notes.txt"
before=$(tree "$work/meshes")
run export "$samples/library" --subdivisions 1 -o "$work/meshes" --bed "$work/bad-run"
check "export over an earlier one, bad bed: exit 1" test "$rc" -eq 1
check "export over an earlier one, bad bed: the earlier meshes as they were" \
  test "$(tree "$work/meshes")" = "$before"
check "export over an earlier one: nothing beside it" nothing_beside "$work/meshes"
run export "$samples/library" --subdivisions 1 -o "$work/meshes"
check "export over an earlier one, good: exit 0" test "$rc" -eq 0
check "export over an earlier one, good: the folder's own file kept" grep -qx mine "$work/meshes/notes.txt"
check "export over an earlier one, good: meshes replaced" test "$(tree "$work/meshes")" != "$before"

# --- report on a run folder with a truncated VTK file: no figures, an earlier report kept. ---
fake_run() {  # fake_run DIR: a run folder's files, as simulate writes them, small
  mkdir -p "$1/vtk"
  {
    echo "strain_percent,penetration_mm,pressure_kPa,plate_force_N"
    for k in 0 1 2 3 4 5; do echo "$k,$k,$((10 * k)),$k"; done
  } >"$1/pressure_strain.csv"
  printf '%s\n' "f_over_mean_from,f_over_mean_to,count,probability,probability_density" \
    "0.0,0.5,10,0.4,0.8" "0.5,1.0,10,0.4,0.8" >"$1/force_pdf_3.39.csv"
  {
    echo "plane,angle_from_deg,angle_to_deg,count,force_sum_N"
    for p in XOY XOZ YOZ; do for b in 0 1 2 3; do echo "$p,$((90 * b)),$((90 * b + 90)),$((b + 1)),1"; done; done
  } >"$1/directions_3.39.csv"
  printf '%s\n' "strain_percent,mean_tangential_N,mean_normal_N,mean_resultant_N,share_tangential_sq,share_normal_sq,contacts" \
    "3.39,1,2,2.2,0.1,0.9,100" >"$1/contact_forces.csv"
  cat >"$1/vtk/velocity_3.39.vtp" <<'VTK'
<VTKFile type="PolyData"><PolyData><Piece NumberOfPoints="2"><PointData>
<DataArray type="Float64" Name="velocity_m_s" NumberOfComponents="3" format="ascii">
0 0 -0.002
0.001 0 0
</DataArray></PointData><Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">
0.05 0 0.01
0.1 0 0.01
</DataArray></Points></Piece></PolyData></VTKFile>
VTK
}
fake_run "$work/run"
head -c 150 "$work/run/vtk/velocity_3.39.vtp" >"$work/run/vtk/velocity_5.65.vtp"  # truncated
before=$(tree "$work/run")
run report "$work/run"
check "report, truncated VTK: exit 1" test "$rc" -eq 1
check "report, truncated VTK: one line" one_line
check "report, truncated VTK: names the file" grep -q "vtk/velocity_5.65.vtp: " <<<"$err"
check "report, truncated VTK: the run folder as it was (no figures, no report.html)" \
  test "$(tree "$work/run")" = "$before"
check "report, truncated VTK: nothing beside it" nothing_beside "$work/run"
rm "$work/run/vtk/velocity_5.65.vtp"
run report "$work/run"
check "report, good run: exit 0" test "$rc" -eq 0
check "report, good run: report.html" test -s "$work/run/report.html"
check "report, good run: figures" test -s "$work/run/figures/report/pressure_strain.svg"
# Another curve (its figure would differ) and a truncated VTK file again.
sed -i 's/,50,5$/,80,5/' "$work/run/pressure_strain.csv"
head -c 150 "$work/run/vtk/velocity_3.39.vtp" >"$work/run/vtk/velocity_5.65.vtp"
before_bad=$(tree "$work/run")
run report "$work/run"
check "report again, truncated VTK: exit 1" test "$rc" -eq 1
check "report again, truncated VTK: the earlier report and figures kept" \
  test "$(tree "$work/run")" = "$before_bad"
check "report again: nothing beside it" nothing_beside "$work/run"

# --- simulate with a clump too large for the container: refused before anything is written. ---
cat >"$work/big.toml" <<TOML
library = "$samples/library"
[specimen]
size_ratio = 40
TOML
run simulate "$work/big.toml" -o "$work/big-run"
check "simulate, size_ratio too large: exit 1" test "$rc" -eq 1
check "simulate, size_ratio too large: one line" one_line
check "simulate, size_ratio too large: names file and key" \
  grep -q "big.toml: specimen.size_ratio = 40: expected" <<<"$err"
check "simulate, size_ratio too large: no run folder" test ! -e "$work/big-run"
# An earlier run replaced with --force is kept when the new one is refused.
mkdir -p "$work/done-run"
echo '{"command": "simulate"}' >"$work/done-run/metadata.json"
echo 'strain_percent,penetration_mm,pressure_kPa,plate_force_N' >"$work/done-run/pressure_strain.csv"
before=$(tree "$work/done-run")
run simulate "$work/big.toml" -o "$work/done-run" --force
check "simulate --force, size_ratio too large: exit 1" test "$rc" -eq 1
check "simulate --force, size_ratio too large: the earlier run kept" \
  test "$(tree "$work/done-run")" = "$before"
check "simulate --force: nothing beside it" nothing_beside "$work/done-run"
# The same for the LIGGGHTS deck.
run simulate "$work/big.toml" --engine liggghts --deck-only -o "$work/big-deck"
check "simulate liggghts, size_ratio too large: exit 1" test "$rc" -eq 1
check "simulate liggghts, size_ratio too large: names file and key" \
  grep -q "big.toml: specimen.size_ratio = 40: expected" <<<"$err"
check "simulate liggghts, size_ratio too large: no run folder" test ! -e "$work/big-deck"

# A deck the LIGGGHTS export refuses (the lid levelling, the default) and a --specimen that names
# no saved specimen: both found once the run has begun, and the run's files removed again.
cat >"$work/lid.toml" <<TOML
library = "$samples/library"
TOML
run simulate "$work/lid.toml" --engine liggghts --deck-only -o "$work/lid-deck"
check "simulate liggghts, lid levelling: exit 1" test "$rc" -eq 1
check "simulate liggghts, lid levelling: names the key" grep -q "specimen.levelling = lid" <<<"$err"
check "simulate liggghts, lid levelling: no run folder" test ! -e "$work/lid-deck"
mkdir -p "$work/no-specimen"
run simulate "$work/lid.toml" -o "$work/from-nothing" --specimen "$work/no-specimen" --no-limits
check "simulate --specimen without one: exit 1" test "$rc" -eq 1
check "simulate --specimen without one: names the folder" grep -q "no-specimen/specimen: holds no saved specimen" <<<"$err"
check "simulate --specimen without one: no run folder" test ! -e "$work/from-nothing"

# --- process: an id that collides with the output's own files is refused; the batch goes on. ---
mkdir -p "$work/photos"
cp -r "$samples/photosets/ellipsoid-01" "$work/photos/good"
for id in summary.csv failed library metadata.json; do
  cp -r "$samples/photosets/ellipsoid-01" "$work/photos/as-$id"
  sed -i "/^id *=/d" "$work/photos/as-$id/pebble.toml"
  sed -i "1i id = \"$id\"" "$work/photos/as-$id/pebble.toml"
done
run process "$work/photos" -o "$work/lib" --threads 2
check "process, reserved ids: exit 1" test "$rc" -eq 1
for id in summary.csv failed library metadata.json; do
  check "process, id $id: names file, field and value" \
    grep -q "as-$id/pebble.toml: id = \"$id\": expected a name other than" <<<"$err"
done
check "process, reserved ids: the good set written" test -s "$work/lib/contours/ellipsoid-01/contours.json"
check "process, reserved ids: summary.csv a file, one pebble" \
  test "$(wc -l <"$work/lib/contours/summary.csv")" -eq 2
check "process, reserved ids: no staging folder left" \
  test -z "$(find "$work/lib" -name '*.partial' -o -name '*.old' -o -name '.*tmp-*')"
check "process, reserved ids: the library holds the good clump" \
  grep -q '"ellipsoid-01.json"' "$work/lib/library.json"
check "process, reserved ids: no failed/ folder for them" test ! -e "$work/lib/contours/failed"

# --- process into a folder that holds a library: refused unless --force, which replaces the
# library whole (no clump, figure or QA image of the earlier one left); a --force run in which
# every set fails keeps the earlier library; a folder that holds no library is never replaced. ---
before=$(tree "$work/lib")
run process "$work/photos/good" -o "$work/lib"
check "process into a library: exit 1" test "$rc" -eq 1
check "process into a library: one line naming the folder and --force" \
  grep -q "lib: --output: holds a library already: expected a new folder (--force replaces" <<<"$err"
check "process into a library: one line" one_line
check "process into a library: the folder as it was" test "$(tree "$work/lib")" = "$before"
mkdir -p "$work/photos2" "$work/photos3"
cp -r "$samples/photosets/ellipsoid-02" "$work/photos2/"
echo "mine" >"$work/lib/stale.txt"
mkdir -p "$work/lib/contours/failed/old"
run process "$work/photos2" -o "$work/lib" --force
check "process --force: exit 0" test "$rc" -eq 0
check "process --force: the new clump" test -s "$work/lib/ellipsoid-02.json"
check "process --force: says it replaced the library" \
  grep -q "replaced the earlier library in $work/lib whole" <<<"$out"
check "process --force: the library lists it alone" \
  test "$(grep -c '\.json"' "$work/lib/library.json")" -eq 1
for gone in ellipsoid-01.json figures/ellipsoid-01.svg contours/ellipsoid-01 contours/failed stale.txt; do
  check "process --force: $gone of the earlier library gone" test ! -e "$work/lib/$gone"
done
check "process --force: no staging folder left" nothing_beside "$work/lib"
cp -r "$samples/photosets/ellipsoid-01" "$work/photos3/broken"
rm "$work/photos3/broken/front.jpg"
before=$(tree "$work/lib")
run process "$work/photos3" -o "$work/lib" --force
check "process --force, every set failing: exit 1" test "$rc" -eq 1
check "process --force, every set failing: the earlier library kept, said" \
  grep -q "no clump was built: the library in .*lib is kept as it was" <<<"$err"
check "process --force, every set failing: the folder as it was" test "$(tree "$work/lib")" = "$before"
check "process --force, every set failing: no staging folder left" nothing_beside "$work/lib"
mkdir -p "$work/mine"
echo "mine" >"$work/mine/notes.txt"
run process "$work/photos2" -o "$work/mine" --force
check "process --force into a folder that holds no library: exit 1" test "$rc" -eq 1
check "process --force into a folder that holds no library: named" \
  grep -q "mine: --output: holds no library (no library.json) and is not empty" <<<"$err"
check "process --force into a folder that holds no library: untouched" \
  test "$(cat "$work/mine/notes.txt")" = "mine" -a "$(ls "$work/mine")" = "notes.txt"

# --- process --add: the new pebbles' clumps added to the library, its own kept byte for byte;
# an id the library holds refused (the batch goes on); the tables hold every clump once;
# --add into a folder with no library refused; a run in which every set fails keeps the
# library as it was. ($work/lib holds ellipsoid-02 from the --force run above.) ---
mkdir -p "$work/photos4"
cp -r "$samples/photosets/ellipsoid-01" "$samples/photosets/ellipsoid-02" "$work/photos4/"
run report "$work/lib"
kept_json=$(md5sum <"$work/lib/ellipsoid-02.json")
kept_glb=$(md5sum <"$work/lib/meshes/ellipsoid-02.glb")
run process "$work/photos4" -o "$work/lib" --add --threads 2
check "process --add: exit 1 (one set's id taken)" test "$rc" -eq 1
check "process --add: the taken id named, with the library" \
  grep -q "ellipsoid-02/pebble.toml: id \"ellipsoid-02\" is in the library $work/lib already" <<<"$err"
check "process --add: says what it added" grep -q "added 1 clumps to the library in $work/lib (2 in all" <<<"$out"
check "process --add: the library lists both" \
  test "$(grep -c '\.json"' "$work/lib/library.json")" -eq 2
check "process --add: the earlier clump byte for byte" test "$(md5sum <"$work/lib/ellipsoid-02.json")" = "$kept_json"
check "process --add: the earlier mesh byte for byte" test "$(md5sum <"$work/lib/meshes/ellipsoid-02.glb")" = "$kept_glb"
for f in ellipsoid-01.json meshes/ellipsoid-01.glb meshes/preview/ellipsoid-01.glb meshes/preview/ellipsoid-02.glb \
  figures/ellipsoid-01.svg figures/ellipsoid-02.svg contours/ellipsoid-01/contours.json contours/ellipsoid-02/contours.json; do
  check "process --add: $f" test -s "$work/lib/$f"
done
for table in clumps.csv validation.csv contours/summary.csv; do
  check "process --add: $table has each clump once" \
    test "$(grep -c '^ellipsoid-0[12],' "$work/lib/$table")" -eq 2 -a "$(wc -l <"$work/lib/$table")" -eq 3
done
check "process --add: count_table.csv has rows of both" \
  test "$(cut -d, -f1 "$work/lib/count_table.csv" | sort -u | grep -c ellipsoid)" -eq 2
check "process --add: the stale report page gone" test ! -e "$work/lib/report.html" -a ! -e "$work/lib/figures/report"
check "process --add: no staging folder left" nothing_beside "$work/lib"
run report "$work/lib"
check "process --add: the library's page drawn again" test "$rc" -eq 0 -a -s "$work/lib/report.html"
before=$(tree "$work/lib")
run process "$work/photos3" -o "$work/lib" --add
check "process --add, every set failing: exit 1" test "$rc" -eq 1
check "process --add, every set failing: the library as it was" test "$(tree "$work/lib")" = "$before"
run process "$work/photos2" -o "$work/mine" --add
check "process --add into a folder that holds no library: exit 1" test "$rc" -eq 1
check "process --add into a folder that holds no library: named" \
  grep -q "mine: --output: holds no library (no library.json): --add adds to a library" <<<"$err"
run process "$work/photos2" -o "$work/lib" --add --force
check "process --add --force: refused" test "$rc" -ne 0

# --- process CONTOURS: a library built again from its contours/ folder, without the photographs:
# the same clumps (volumes within 0.2 %: the curves are written to 1e-6 of the chord, the
# outline to 1e-4 px; the builder's own grid is 1/100 of the length); a pebble whose
# contours.json is bad is named with its field and the others are built; --add refused. ---
run process "$work/lib/contours" -o "$work/rebuilt" --threads 2
check "process CONTOURS: exit 0" test "$rc" -eq 0
check "process CONTOURS: says it read contours" grep -q "2 pebbles' contours read" <<<"$out"
check "process CONTOURS: the contours copied" test -s "$work/rebuilt/contours/ellipsoid-01/front_qa.png"
same_volumes() {  # same_volumes A.csv B.csv: the same ids, each volume (column 7) within 0.2 %
  join -t, <(tail -n +2 "$1" | cut -d, -f1,7 | sort) <(tail -n +2 "$2" | cut -d, -f1,7 | sort) |
    awk -F, -v n="$(($(wc -l <"$1") - 1))" '{ d = $2 / $3 - 1; if (d < 0) d = -d; if (d <= 0.002) ok++ }
      END { exit !(NR == n && ok == n) }'
}
check "process CONTOURS: the same clumps, volumes within 0.2 %"   same_volumes "$work/lib/clumps.csv" "$work/rebuilt/clumps.csv"
cp -r "$work/lib/contours" "$work/badcontours"
sed -i 's/"id": "ellipsoid-01"/"id": "..\/evil"/' "$work/badcontours/ellipsoid-01/contours.json"
run process "$work/badcontours" -o "$work/rebuilt2"
check "process CONTOURS, a bad id: exit 1" test "$rc" -eq 1
check "process CONTOURS, a bad id: names file and field" \
  grep -q "badcontours/ellipsoid-01/contours.json: id = \"../evil\": expected" <<<"$err"
check "process CONTOURS, a bad id: the other pebble built" test -s "$work/rebuilt2/ellipsoid-02.json"
check "process CONTOURS, a bad id: nothing of it written" test ! -e "$work/evil.json" -a ! -e "$work/rebuilt2/evil.json"
run process "$work/lib/contours" -o "$work/lib" --add
check "process CONTOURS --add: refused, saying why" \
  grep -q "is a contours folder written earlier: --add takes photo sets" <<<"$err"
# A photo set put among the contours, a pebble summary.csv lists whose folder is gone: each said.
cp -r "$work/lib/contours" "$work/mixed"
rm -r "$work/mixed/ellipsoid-01"
cp -r "$samples/photosets/ellipsoid-03" "$work/mixed/"
run process "$work/mixed" -o "$work/rebuilt3"
check "process CONTOURS, a photo set among them: named" \
  grep -q "mixed/ellipsoid-03: is a photo set, not a pebble's contours" <<<"$err"
check "process CONTOURS, a listed pebble missing: named" \
  grep -q "mixed/summary.csv: id (line [0-9]*) = \"ellipsoid-01\": expected a pebble whose folder is here" <<<"$err"
check "process CONTOURS, the copied summary.csv lists the pebble built" \
  test "$(cut -d, -f1 "$work/rebuilt3/contours/summary.csv" | tail -n +2)" = "ellipsoid-02"
# Every pebble failing into a new folder: nothing written (there is nothing new to look at).
mkdir -p "$work/allbad/x"
echo '{}' >"$work/allbad/x/contours.json"
run process "$work/allbad" -o "$work/rebuilt4"
check "process CONTOURS, every pebble failing: exit 1, nothing written" \
  test "$rc" -eq 1 -a ! -e "$work/rebuilt4"
run process "$work/lib" -o "$work/rebuilt5"
check "process LIBRARY: the way to its contours said" \
  grep -q "is a clump library: expected photo sets, or its contours folder" <<<"$err"

# --- import: a mesh whose name is not a clump id, or is the library's own, or another mesh's, is
# refused naming the file; the others make the library. ---
run export "$samples/library" --subdivisions 0 --unit mm -o "$work/scans"
mkdir -p "$work/import/other"
cp "$work/scans/sphere-10mm.stl" "$work/import/library.stl"
cp "$work/scans/sphere-10mm.stl" "$work/import/a b.stl"
cp "$work/scans/dumbbell-20mm.stl" "$work/import/other/sphere-10mm.stl"
run import "$work/import/library.stl" "$work/import/a b.stl" "$work/scans/sphere-10mm.stl" \
  "$work/import/other/sphere-10mm.stl" -o "$work/imported"
check "import, bad names: exit 1" test "$rc" -eq 1
check "import, a mesh named library: refused, named" \
  grep -q "import/library.stl: file name = \"library\": expected a name other than" <<<"$err"
check "import, a mesh named 'a b': refused, named" \
  grep -q "import/a b.stl: file name = \"a b\": expected 1 to 100" <<<"$err"
check "import, a second mesh of one name: refused, the first named" \
  grep -q "other/sphere-10mm.stl: file name = \"sphere-10mm\": expected a name no other mesh has" <<<"$err"
check "import, bad names: the library lists the good clump once" \
  test "$(grep -c '\.json"' "$work/imported/library.json")" -eq 1
check "import, bad names: the good clump is the sphere" grep -q '"id": "sphere-10mm"' "$work/imported/sphere-10mm.json"

# An import library has the tables of a photographed one: clumps.csv (a row a clump) and
# count_table.csv (a row per sphere count of the builder's table).
check "import: clumps.csv, one clump" test "$(grep -c '^sphere-10mm,' "$work/imported/clumps.csv")" -eq 1
check "import: count_table.csv, five sphere counts" \
  test "$(grep -c '^sphere-10mm,visual-hull,' "$work/imported/count_table.csv")" -eq 5
# Into a folder that holds a library, import is refused as process is.
before=$(tree "$work/imported")
run import "$work/scans/dumbbell-20mm.stl" -o "$work/imported"
check "import into a library: exit 1" test "$rc" -eq 1
check "import into a library: named" grep -q "imported: --output: holds a library already" <<<"$err"
check "import into a library: the folder as it was" test "$(tree "$work/imported")" = "$before"

# --- study: a bad value of a later run is refused before the first run's files are written. ---
run study material.kn_N_per_m "$work/lid.toml" -o "$work/study" --values 1e6,-1
check "study, a bad value: exit 1" test "$rc" -eq 1
check "study, a bad value: one line" one_line
check "study, a bad value: names the key and value" grep -q "material.kn_N_per_m = -1" <<<"$err"
check "study, a bad value: no study folder" test ! -e "$work/study"

# --- demo: a samples folder without its demo.toml is refused before the chain starts. ---
mkdir -p "$work/samples/photosets"
cp -r "$samples/photosets/ellipsoid-01" "$work/samples/photosets/"
run demo -o "$work/demo" --samples "$work/samples"
check "demo, no demo.toml: exit 1" test "$rc" -eq 1
check "demo, no demo.toml: names the file" grep -q "samples/demo.toml: no such file" <<<"$err"
check "demo, no demo.toml: no demo folder" test ! -e "$work/demo"


# --- simulate stopped by Ctrl-C: it says how to go on, dies of the signal, and resumes. ---
small_bed "$work/int.toml"
"$bin" --quiet --threads 1 simulate "$work/int.toml" -o "$work/int-run" 2>"$work/stderr" &
pid=$!
# Once its first restart files are there the run is under way (a run of about 9 s).
for _ in $(seq 1 1200); do
  test -e "$work/int-run/checkpoint/driver.json" && break
  sleep 0.05
done
kill -INT "$pid"
wait "$pid" && rc=0 || rc=$?
check "simulate, Ctrl-C: exit 130 (the signal's)" test "$rc" -eq 130
check "simulate, Ctrl-C: says how to resume" \
  grep -qF "stopped: \`pebbledem simulate --resume $work/int-run\` goes on" "$work/stderr"
check "simulate, Ctrl-C: its restart files" test -s "$work/int-run/checkpoint/driver.json"

finish
