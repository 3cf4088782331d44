#!/usr/bin/env bash
# A bed of multi-sphere clumps under the moving plate, in pebbledem and in LIGGGHTS-PUBLIC
# (`fix multisphere`), in one run: the plate phase's throughput in sphere-steps per second and
# the ratio, at 1 thread against 1 MPI process and 2 against 2.
#
#   bench/liggghts_clump_compare.sh [BUILD_DIR] [NP_LIST]     (defaults: build/release, "1 2")
#
# The bed is the demo's (samples/demo.toml: the twelve sample pebbles, 40-72 spheres each, in
# the 0.3 x 0.3 m box with a 128 mm layer, the paper's springs kn 4.8e6, ks 2.4e7 N/m,
# friction 0.37, step 0.3 of the critical step), made the one way both engines make it:
# rained, struck off at the layer (`levelling = "top"`, the LIGGGHTS deck's only one, and
# no target porosity), settled. Each engine rains its own bed from the same configuration
# (`pebbledem simulate --engine liggghts --deck-only` writes LIGGGHTS's), so the two beds
# differ at random; the sphere counts are printed. The plate then comes down at 1000 mm/min
# to 1 % strain (a throughput measurement, not a test: about 24,000 steps of 3.2e-6 s).
#
# - pebbledem: the bed made once (2 threads), then pressed by `simulate --specimen` at each
#   thread count (the same bits at any count, so the same work); the compression stage's wall
#   time from metadata.json. Local damping 0.7 on (the configuration's).
# - LIGGGHTS: the deck as pebbledem writes it, run at each process count, its plate phase
#   replaced by two timed runs of the same steps: first the raw engine (the deck's emulated
#   local damping unfixed: LIGGGHTS has none built in), then with the emulation
#   (`fix addforce` per sphere, forces only) back on for as many steps, the plate going on
#   down (1 to 2 %).
# "raw" is the headline ratio: pebbledem with its damping against LIGGGHTS without any (the
# damping costs pebbledem little, LIGGGHTS's emulation about half its speed). Throughput counts
# every sphere of the bed in both engines; pebbledem's time is its compression stage's wall
# time, LIGGGHTS's the timed runs' own "Loop time".
# Installs liggghts and openmpi-bin from Debian if missing; builds pebbledem (incremental).
# KEEP_WORK set to anything keeps the work folder.
set -euo pipefail
cd "$(dirname "$0")/.."
here=$(pwd)
build=${1:-build/release}
np_list=${2:-1 2}
bin="$build/app/pebbledem"

# shellcheck source=bench/liggghts_lib.sh
source bench/liggghts_lib.sh
ensure_liggghts
cmake --build "$build" --target pebbledem >/dev/null

make_work

# samples/demo.toml, made the way the deck can make it and pressed for a throughput figure: no
# target porosity (so the lid is not needed), the strike-off, the constant plate at 1000 mm/min
# to 1 %, no VTK.
awk -v lib="$here/samples/library-photos" '
  /^library *=/ { print "library = \"" lib "\""; next }
  /^(target_porosity|control|speed_mm_per_min) *=/ { next }
  { print }
  /^\[specimen\]/ { print "levelling = \"top\"" }
  /^\[plate\]/ { print "speed_mm_per_min = 1000"; print "final_strain_percent = 1.0" }
  END { print "[compression]\ncheckpoints_percent = [0.0, 1.0]\n[output]\nvtk = false" }
' samples/demo.toml >"$work/bed.toml"

# pebbledem: sphere-steps per second of a run's compression stage.
pebbledem_rate() {  # pebbledem_rate RUN -> "rate spheres steps"
  python3 - "$1" <<'PY'
import csv, json, sys
run = sys.argv[1]
m = json.load(open(f"{run}/metadata.json"))
spheres = json.load(open(f"{run}/specimen.json"))["spheres"]
steps = int(list(csv.DictReader(open(f"{run}/pressure_strain.csv")))[-1]["step"])
print(spheres * steps / m["timings_s"]["compression"], spheres, steps)
PY
}

"$bin" --quiet --threads 2 simulate "$work/bed.toml" -o "$work/bed" >/dev/null
declare -A prate
for np in $np_list; do
  "$bin" --quiet --threads "$np" simulate "$work/bed.toml" --specimen "$work/bed" -o "$work/press$np" >/dev/null
  prate[$np]=$(pebbledem_rate "$work/press$np")
done

# LIGGGHTS: the deck, its plate phase (`run N upto` after the plate's `reset_timestep 0`)
# replaced by the two timed runs, each announced in the log.
"$bin" --quiet simulate "$work/bed.toml" --engine liggghts --deck-only -o "$work/lig" >/dev/null
awk '
  /^reset_timestep 0$/ { plate = 1 }
  plate && /^run [0-9]+ upto$/ && !done {
    n = $2
    print "print \"bench: raw\""
    print "unfix local_damping"
    print "run " n
    print "print \"bench: emulated\""
    print "fix local_damping all addforce v_damp_x v_damp_y v_damp_z"
    print "run " n
    done = 1; next
  }
  { print }
  END { if (!done) { print "liggghts_clump_compare: no plate run in the deck" > "/dev/stderr"; exit 1 } }
' "$work/lig/liggghts/in.pebbledem" >"$work/lig/liggghts/in.bench"
declare -A lraw lemu lspheres
for np in $np_list; do
  if ! (cd "$work/lig/liggghts" &&
    mpirun --allow-run-as-root --oversubscribe -np "$np" liggghts -in in.bench -log "log.$np" >"out.$np" 2>&1); then
    echo "liggghts_clump_compare: LIGGGHTS failed on $np process(es); the end of its output:" >&2
    tail -n 20 "$work/lig/liggghts/out.$np" >&2
    exit 1
  fi
  # Each timed run's "Loop time of T on P procs [(...)] for S steps with A atoms": A S / T,
  # read by the words around the numbers; no timed run, or no rate, is an error.
  read -r "lraw[$np]" "lemu[$np]" "lspheres[$np]" < <(liggghts_loop_rates "$work/lig/liggghts/log.$np" |
    awk '$1 == "raw" && $2 > 0 { raw = $2; atoms = $3 } $1 == "emulated" && $2 > 0 { emu = $2 }
      END { if (!(raw > 0 && emu > 0)) exit 1; printf "%s %s %d\n", raw, emu, atoms }' || echo "fail")
  if [ "${lraw[$np]}" = fail ] || [ -z "${lemu[$np]:-}" ]; then
    echo "liggghts_clump_compare: no timed plate runs in $work/lig/liggghts/log.$np" >&2
    exit 1
  fi
done

for np in $np_list; do
  read -r p spheres steps <<<"${prate[$np]}"
  awk -v np="$np" -v p="$p" -v s="$spheres" -v k="$steps" -v ls="${lspheres[$np]}" \
      -v raw="${lraw[$np]}" -v emu="${lemu[$np]}" 'BEGIN {
    printf "%s thread(s) / process(es): pebbledem %d spheres, %d plate steps, %.3g sphere-steps/s (damping on); ", np, s, k, p
    printf "LIGGGHTS %d spheres: raw %.3g, damping emulated %.3g sphere-steps/s; ", ls, raw, emu
    printf "ratio raw %.2f, damping %.2f\n", p / raw, p / emu }'
done
