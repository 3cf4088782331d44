#!/usr/bin/env bash
# The `pebbledem` command as a user meets it: help, version, exit codes, one-line errors and no
# partial output. Usage: cli_test.sh PATH/TO/pebbledem
set -uo pipefail
bin=$1
source "$(dirname "$0")/lib.sh"

run() {  # run ARGS...: sets rc, out, err
  out=$("$bin" "$@" 2>"$work/stderr") && rc=0 || rc=$?
  err=$(cat "$work/stderr")
}

run --help
check "--help exits 0" test "$rc" -eq 0
top_help=$out
for sub in process export import simulate calibrate study report demo; do
  check "--help lists $sub" grep -q "$sub" <<<"$top_help"
  run "$sub" --help
  check "$sub --help exits 0" test "$rc" -eq 0
  check "$sub --help prints usage" grep -qi "usage" <<<"$out"
done
run --version
check "--version exits 0" test "$rc" -eq 0
check "--version names the program" grep -q "^pebbledem [0-9]" <<<"$out"

# No subcommand is a mistake (a script that forgot it did nothing): the usage and exit 1.
run
check "no subcommand: exit 1" test "$rc" -eq 1
check "no subcommand: the usage on stderr" grep -qi "usage" <<<"$err"
check "no subcommand: says what to give" grep -q "no subcommand: expected one of process" <<<"$err"
run --threads -1 report "$work"
check "--threads -1: exit 1" test "$rc" -ne 0
check "--threads -1: a readable range" grep -q "not in range 0 to 1024$" <<<"$err"

# The defaults as a configuration to start from, and any configuration with its defaults filled.
run simulate --print-config
check "simulate --print-config exits 0" test "$rc" -eq 0
check "--print-config: every table" grep -q "^\[material\]" <<<"$out"
check "--print-config: the paper's friction" grep -q "^friction = 0.37$" <<<"$out"
check "--print-config: the library a placeholder" grep -q "^library = .PATH/TO/YOUR/LIBRARY.$" <<<"$out"
sed "s|PATH/TO/YOUR/LIBRARY|$work/lib|" <<<"$out" >"$work/defaults.toml"
run simulate "$work/defaults.toml" --print-config
check "--print-config of the defaults reads back to the same keys" \
  diff <(grep -v '^#' "$work/defaults.toml") <(grep -v '^#' <<<"$out")
# The deposition's friction follows the material's unless given: the print leaves it a comment,
# so a file started from it and given another material.friction still follows (it froze 0.37).
check "--print-config: the deposition's friction follows the material's" \
  grep -q "^# friction = 0.37  (follows material.friction unless set)$" <<<"$out"
check "--print-config: the deposition's wall friction follows the walls'" \
  grep -q "^# wall_friction = 0.37  (follows material.wall_friction unless set)$" <<<"$out"
sed "s|^friction = 0.37$|friction = 0.6|" "$work/defaults.toml" >"$work/friction.toml"
run simulate "$work/friction.toml" --print-config
check "a file from the print, another friction: the deposition's follows it" \
  grep -q "^# friction = 0.6  (follows material.friction unless set)$" <<<"$out"
printf 'librery = "x"\n' >"$work/librery.toml"
run simulate "$work/librery.toml" --print-config
check "a misspelt library key is named" grep -q "library: missing: expected a path (the file has librery: is it library?)" <<<"$err"
run export "$work" --format csv --density 0
check "--density 0: a readable message" grep -q "0 is not a number above 0$" <<<"$err"
printf 'library = "x"\n[plate]\nspeeed_mm_per_min = 3\n' >"$work/typo.toml"
run simulate "$work/typo.toml" --print-config
check "a misspelt key: exit 1" test "$rc" -eq 1
check "a misspelt key: the key meant" grep -q "plate.speeed_mm_per_min: unknown key: did you mean plate.speed_mm_per_min?" <<<"$err"

# process: an empty folder is a mistake (exit 1, nothing written).
mkdir -p "$work/photos"
run process "$work/photos" -o "$work/lib"
check "process, no photo sets: exit 1" test "$rc" -eq 1
check "process, no photo sets: says so" grep -q "no photo set here" <<<"$err"
check "process, no photo sets: writes nothing" test ! -e "$work/lib"

# process: a good sample and a broken copy; the batch finishes the good one, lists the bad one
# and exits 1. Global options may follow the subcommand.
samples="$(dirname "$0")/../../samples/photosets"
cp -r "$samples/ellipsoid-01" "$work/photos/good"
cp -r "$samples/pebble-01" "$work/photos/broken"
rm "$work/photos/broken/left.jpg"
run process "$work/photos" -o "$work/lib" --threads 2 --quiet
check "process, one bad set: exit 1" test "$rc" -eq 1
check "process, one bad set: names the file" grep -q "broken/left: missing image" <<<"$err"
check "process, one bad set: good one written" test -s "$work/lib/contours/ellipsoid-01/contours.json"
# Its results on stdout, as simulate's (even with --quiet); the failures on stderr.
check "process: the summary on stdout" grep -q "^1 clumps (three-view, .* spheres on average) in .* s: .*lib/library.json$" <<<"$out"
check "process: the failures on stderr, not stdout" test -z "$(grep broken <<<"$out")"
check "process, one bad set: QA image" test -s "$work/lib/contours/ellipsoid-01/front_qa.png"
check "process, one bad set: bad one not written" test ! -e "$work/lib/contours/pebble-01"
check "process: summary lists the good pebble" test "$(wc -l <"$work/lib/contours/summary.csv")" -eq 2
check "process: library lists the good clump" grep -q '"ellipsoid-01.json"' "$work/lib/library.json"
check "process: library holds one clump" test "$(wc -l <"$work/lib/clumps.csv")" -eq 2
check "process: count table, five counts" test "$(wc -l <"$work/lib/count_table.csv")" -eq 6
check "process: clump figure" grep -q "<svg" "$work/lib/figures/ellipsoid-01.svg"
check "process: metadata" grep -q '"command": "process"' "$work/lib/contours/metadata.json"
check "process: validation row" grep -q "^ellipsoid-01,three-view,pass," "$work/lib/validation.csv"
check "process: thresholds" grep -q "^iou_flag,0.95," "$work/lib/validation_thresholds.csv"
check "process: the sample's true volume used" grep -q '"volume_error_vs_truth"' "$work/lib/ellipsoid-01.json"
check "process: mesh checked closed" grep -q '"closed": true' "$work/lib/ellipsoid-01.json"
check "process: Hausdorff to the visual hull" grep -q '"visual_hull":' "$work/lib/ellipsoid-01.json"
check "process: exact mass properties" grep -q '"relative_error_estimate"' "$work/lib/ellipsoid-01.json"
check "process: the clump's glb" test "$(head -c 4 "$work/lib/meshes/ellipsoid-01.glb")" = "glTF"
check "process: the library's glb" test -s "$work/lib/meshes/library.glb"
run report "$work/lib"
check "report of a library: exit 0" test "$rc" -eq 0
check "report of a library: report.html" grep -q "count_error" "$work/lib/report.html"
check "report of a library: the figure as SVG and PNG" test -s "$work/lib/figures/report/count_error.png"
run report "$work/photos"
check "report of no known folder: exit 1" test "$rc" -eq 1
check "report of no known folder: says what it expected" grep -q "is not a clump library" <<<"$err"
run process "$work/photos/good" -o "$work/lib2" --sigma 2.0 --quiet
check "process, one set with --sigma: exit 0" test "$rc" -eq 0
check "process: --sigma used" grep -q '"sigma_px": 2.0' "$work/lib2/contours/ellipsoid-01/contours.json"
run process "$work/photos/good" -o "$work/lib4" --builder visual-hull --spheres 25 --quiet
check "process, visual hull: exit 0" test "$rc" -eq 0
check "process, visual hull: builder recorded" grep -q '"builder": "visual-hull"' "$work/lib4/ellipsoid-01.json"
check "process, visual hull: 25 spheres at most" test "$(cut -d, -f3 "$work/lib4/clumps.csv" | tail -1)" -le 25
run process "$work/photos/good" -o "$work/lib3" --sigma 0.1
check "process, bad --sigma: exit 1" test "$rc" -eq 1
check "process, bad --sigma: names the field" grep -q "sigma_px = 0.1" <<<"$err"

# A negative stiffness: one line naming file and key, exit 1, nothing written.
cat >"$work/bad.toml" <<TOML
library = "$(dirname "$0")/../../samples/library"
[material]
kn_N_per_m = -4.8e6
TOML
run simulate "$work/bad.toml" -o "$work/run"
check "bad value: exit 1" test "$rc" -eq 1
check "bad value: one line" test "$(printf '%s\n' "$err" | wc -l)" -eq 1
check "bad value: names file and key" grep -q "bad.toml: material.kn_N_per_m = -4800000.0: expected a number > 0" <<<"$err"
check "bad value: no output folder" test ! -e "$work/run"

# A missing file: exit 1, the file named.
run simulate "$work/missing.toml" -o "$work/run"
check "missing file: exit 1" test "$rc" -eq 1
check "missing file: named" grep -q "missing.toml: no such file" <<<"$err"
check "missing file: no output folder" test ! -e "$work/run"

# A bad command-line value: exit 1 with CLI11's message.
run --threads -3 demo -o "$work/demo"
check "bad --threads: exit 1" test "$rc" -eq 1

# A bad value of a test-procedure key: named with its file and key.
cat >"$work/bad2.toml" <<TOML
library = "$(dirname "$0")/../../samples/library"
[deposition]
stiffness_factor = 2
TOML
run simulate "$work/bad2.toml" -o "$work/run"
check "bad deposition key: exit 1" test "$rc" -eq 1
check "bad deposition key: named" grep -q "bad2.toml: deposition.stiffness_factor = 2: expected a number in (0, 1]" <<<"$err"

# simulate needs CONFIG and -o, or --resume; resuming needs restart files.
run simulate "$work/bad2.toml"
check "simulate without -o: exit 1" test "$rc" -eq 1
check "simulate without -o: says what is needed" grep -q "give CONFIG and -o RUN, or --resume RUN" <<<"$err"
mkdir -p "$work/empty-run"
run simulate --resume "$work/empty-run"
check "resume without restart files: exit 1" test "$rc" -eq 1
check "resume without restart files: says so" grep -q "nothing to resume" <<<"$err"

# A folder that holds a finished run is not overwritten without --force.
cat >"$work/ok.toml" <<TOML
library = "$(cd "$(dirname "$0")/../../samples/library" && pwd)"
TOML
mkdir -p "$work/done-run"
echo '{"command": "simulate"}' >"$work/done-run/metadata.json"
run simulate "$work/ok.toml" -o "$work/done-run"
check "finished run: exit 1" test "$rc" -eq 1
check "finished run: refused, --force named" grep -q "holds a finished run; choose another folder or pass --force" <<<"$err"
check "finished run: left as it was" grep -q '"simulate"' "$work/done-run/metadata.json"

# --force replaces a run and nothing else: a folder holding files no run writes (here a
# library's, whose metadata.json another command wrote) is refused, --force or not, and left
# whole; -o naming a file is refused.
mkdir -p "$work/lib-folder"
echo '{"command": "process"}' >"$work/lib-folder/metadata.json"
echo '{"clumps": []}' >"$work/lib-folder/library.json"
echo 'a,b' >"$work/lib-folder/notes.csv"
run simulate "$work/ok.toml" -o "$work/lib-folder" --force
check "somebody's folder with --force: exit 1" test "$rc" -eq 1
check "somebody's folder: names its first file" \
  grep -q "lib-folder: holds 'library.json' and no run" <<<"$err"
check "somebody's folder: left whole" test "$(ls "$work/lib-folder" | wc -l)" -eq 3
check "somebody's folder: metadata.json kept" grep -q process "$work/lib-folder/metadata.json"
# Files named as a run's but not written by one (a config.toml, a metadata.json of one's own)
# are somebody's too: refused without and with --force, kept.
mkdir -p "$work/own-files"
echo '{"mine": 1}' >"$work/own-files/metadata.json"
echo '# mine' >"$work/own-files/config.toml"
for f in "" --force; do
  run simulate "$work/ok.toml" -o "$work/own-files" $f
  check "own files named as a run's ${f:-without --force}: exit 1" test "$rc" -eq 1
  check "own files: named" grep -q "own-files: holds 'config.toml' and no run" <<<"$err"
done
check "own files: metadata.json kept" grep -q mine "$work/own-files/metadata.json"
check "own files: config.toml kept" grep -qx '# mine' "$work/own-files/config.toml"
# A run that cannot start (a pebble too big for the box) is refused before it writes anything.
# A folder holding only the config.toml this run would write (a run of an earlier version that
# failed before its first step, or one killed then) is the run's own: started again over it,
# the run goes on to its own error (here: --specimen names no specimen), and the folder is left
# as it was. The config.toml is the one a deck-only LIGGGHTS run writes (the same keys).
cat >"$work/big.toml" <<TOML
library = "$(cd "$(dirname "$0")/../../samples/library" && pwd)"
[specimen]
size_ratio = 40
TOML
run simulate "$work/big.toml" -o "$work/failed-run"
check "a run that cannot start: exit 1" test "$rc" -eq 1
check "a run that cannot start: nothing written" test ! -e "$work/failed-run"
cat >"$work/top.toml" <<TOML
library = "$(cd "$(dirname "$0")/../../samples/library" && pwd)"
[specimen]
levelling = "top"
TOML
run simulate "$work/top.toml" --engine liggghts --deck-only -o "$work/deck"
check "a deck-only run: exit 0" test "$rc" -eq 0
mkdir -p "$work/retry" "$work/no-specimen"
cp "$work/deck/config.toml" "$work/retry/config.toml"
run simulate "$work/top.toml" -o "$work/retry" --specimen "$work/no-specimen" --no-limits
check "started again over its own config.toml: the run's error, not the folder's" \
  grep -q "holds no saved specimen" <<<"$err"
check "started again over its own config.toml: left as it was" \
  cmp -s "$work/deck/config.toml" "$work/retry/config.toml"
check "started again over its own config.toml: nothing else" test "$(ls -A "$work/retry")" = config.toml
mkdir -p "$work/retry2"
{ cat "$work/deck/config.toml"; echo '# edited'; } >"$work/retry2/config.toml"
run simulate "$work/top.toml" -o "$work/retry2" --specimen "$work/no-specimen" --no-limits
check "a config.toml that differs: the folder refused" \
  grep -q "retry2: holds 'config.toml' and no run" <<<"$err"
check "a config.toml that differs: kept" grep -qx '# edited' "$work/retry2/config.toml"
echo 'x' >"$work/a-file"
run simulate "$work/ok.toml" -o "$work/a-file" --force
check "-o a file: exit 1" test "$rc" -eq 1
check "-o a file: says so" grep -q "a-file: is not a folder" <<<"$err"
check "-o a file: left as it was" grep -qx 'x' "$work/a-file"

finish
