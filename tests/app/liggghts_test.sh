#!/usr/bin/env bash
# A small compression test on LIGGGHTS against the embedded solver over three seeds, from the
# same configuration and the shipped twelve-clump library, with the plate 20 times faster than
# the laboratory's (4000 mm/min). One MPI process and one thread each: ctest runs two tests at
# once on CI's two cores, and with two processes and two threads this test took 385 s beside
# the others where it takes 150 s alone (LIGGGHTS: 123 s on two processes, 195 s on one).
# Needs the Debian packages liggghts and openmpi-bin (`./setup.sh test` installs them).
#
# Compared, with the band each is held to (the two specimens differ at random):
#   - mass: the mass LIGGGHTS integrates the specimen's clumps with against the sum of the same
#     clumps' exact masses (their templates'): within 1 % (the deck gives LIGGGHTS the exact
#     masses; its own Monte Carlo estimate would miss by more);
#   - clump count and specimen mass: within the embedded solver's range over the three seeds,
#     widened by 15 % each way (the embedded solver's own seed-to-seed spread is about 20 %);
#   - layer height: LIGGGHTS's surface within one mean pebble diameter of the embedded solver's
#     mean surface and of the configured layer;
#   - the curve: LIGGGHTS's peak pressure within the embedded solver's range over the seeds,
#     widened by a factor 2 each way: a weak check, since on this bed (2.4 pebbles deep, its top
#     levelled by removing whole clumps) one pebble jammed under the plate decides the peak, and
#     the embedded peaks at seeds 1-3 were 9.4, 27.0 and 1,524 kPa (2026-12-25).
# Usage: liggghts_test.sh PATH/TO/pebbledem
set -uo pipefail
bin=$1
source "$(dirname "$0")/lib.sh"
samples=$(cd "$(dirname "${BASH_SOURCE[0]}")/../../samples" && pwd)

json_number() {  # json_number FILE KEY: the first number after "KEY":
  grep -o "\"$2\": *[-0-9.e+]*" "$1" | head -1 | sed 's/.*: *//'
}
# The peak pressure of a run's curve.
peak_pressure() {  # peak_pressure RUN
  awk -F, 'NR > 1 && $3 > p { p = $3 } END { printf "%.6g\n", p }' "$1/pressure_strain.csv"
}

# A small box (about 100 of the twelve 25 mm sample pebbles: a minute or two per run), its own
# configuration so that the demo's can grow to a valid scale without slowing this comparison.
cat >"$work/base.toml" <<EOF
library = "$samples/library-photos"
seed = 2024
[container]
length_m = 0.2
width_m = 0.15
height_m = 0.12
[specimen]
layer_thickness_m = 0.06
size_ratio = 1.0
levelling = "top"  # the one the LIGGGHTS deck exports
[plate]
length_m = 0.08
width_m = 0.08
speed_mm_per_min = 4000
EOF

# The embedded solver at three seeds.
clump_counts=() masses=() surfaces=() pressures=()
for seed in 1 2 3; do
  sed "s/^seed = .*/seed = $seed/" "$work/base.toml" >"$work/embedded_$seed.toml"
  "$bin" --quiet --threads 1 simulate "$work/embedded_$seed.toml" -o "$work/embedded_$seed" \
    >"$work/embedded_$seed.out" 2>&1
  check "embedded seed $seed exits 0" test "$?" -eq 0
  clump_counts+=("$(json_number "$work/embedded_$seed/specimen.json" clumps)")
  masses+=("$(json_number "$work/embedded_$seed/specimen.json" mass_kg)")
  surfaces+=("$(json_number "$work/embedded_$seed/specimen.json" surface_mean_m)")
  pressures+=("$(peak_pressure "$work/embedded_$seed")")
done
diameter=$(json_number "$work/embedded_1/specimen.json" mean_diameter_m)
surface=$(printf '%s\n' "${surfaces[@]}" | awk '{ s += $1 } END { printf "%.6f\n", s / NR }')
echo "embedded: clumps ${clump_counts[*]}, mass ${masses[*]} kg, surface ${surfaces[*]} m, peak pressure ${pressures[*]} kPa"

# LIGGGHTS on the same configuration.
cp "$work/base.toml" "$work/liggghts.toml"
"$bin" --quiet simulate "$work/liggghts.toml" --engine liggghts --np 1 -o "$work/lig" >"$work/lig.out" 2>&1
rc=$?
check "LIGGGHTS run exits 0" test "$rc" -eq 0
cat "$work/lig.out"
l=$work/lig
for f in config.toml metadata.json pressure_strain.csv contact_forces.csv specimen.json \
  liggghts/in.pebbledem liggghts/deck.json; do
  check "LIGGGHTS run wrote $f" test -s "$l/$f"
done
for s in 0.00 1.13 2.26 3.39 4.52 5.65; do
  for f in contacts force_pdf directions; do check "LIGGGHTS run wrote ${f}_$s.csv" test -s "$l/${f}_$s.csv"; done
done
check "metadata names the engine" grep -q '"engine": "liggghts"' "$l/metadata.json"
check "curve reaches 5.65 %" awk -F, 'END { exit !($1 > 5.64 && $1 < 5.66) }' "$l/pressure_strain.csv"
check "Table 2 at six checkpoints" test "$(wc -l <"$l/contact_forces.csv")" -eq 7

# within RANGE LO_FACTOR HI_FACTOR VALUE: VALUE in [LO_FACTOR x min, HI_FACTOR x max] of RANGE.
within() {
  awk -v list="$1" -v a="$2" -v b="$3" -v x="$4" 'BEGIN {
    n = split(list, v, " "); lo = v[1]; hi = v[1]
    for (i = 2; i <= n; i++) { if (v[i] < lo) lo = v[i]; if (v[i] > hi) hi = v[i] }
    exit !(x >= a * lo && x <= b * hi) }'
}
mass=$(json_number "$l/specimen.json" mass_kg)
exact=$(json_number "$l/specimen.json" mass_from_templates_kg)
clumps=$(json_number "$l/specimen.json" clumps)
lig_surface=$(json_number "$l/specimen.json" surface_mean_m)
lig_pressure=$(peak_pressure "$l")
echo "LIGGGHTS: $clumps clumps, $mass kg (exact $exact), surface $lig_surface m (layer 0.06, embedded mean $surface, diameter $diameter), peak pressure $lig_pressure kPa"
check "LIGGGHTS integrates the clumps' exact masses (within 1 %)" \
  awk -v m="$mass" -v e="$exact" 'BEGIN { d = m - e; if (d < 0) d = -d; exit !(e > 0 && d <= 0.01 * e) }'
check "clump count within the embedded range (15 % wider)" within "${clump_counts[*]}" 0.85 1.15 "$clumps"
check "specimen mass within the embedded range (15 % wider)" within "${masses[*]}" 0.85 1.15 "$mass"
check "layer within one pebble diameter of the configured 60 mm" \
  awk -v s="$lig_surface" -v d="$diameter" 'BEGIN { x = s - 0.06; if (x < 0) x = -x; exit !(x <= d) }'
check "layer within one pebble diameter of the embedded solver's" \
  awk -v s="$lig_surface" -v e="$surface" -v d="$diameter" 'BEGIN { x = s - e; if (x < 0) x = -x; exit !(x <= d) }'
check "peak pressure within the embedded solver's band over seeds (x1/2 .. x2)" \
  within "${pressures[*]}" 0.5 2 "$lig_pressure"
check "the report reads a LIGGGHTS run" "$bin" --quiet report "$l"
# A deck run elsewhere (a cluster) and brought back: --convert-only rebuilds the same files.
cp "$l/pressure_strain.csv" "$work/curve.csv"
rm "$l/pressure_strain.csv" "$l/contact_forces.csv"
"$bin" --quiet simulate --engine liggghts --convert-only -o "$l" >"$work/convert.out" 2>&1
check "--convert-only exits 0" test "$?" -eq 0
check "--convert-only rebuilds the same curve" cmp -s "$work/curve.csv" "$l/pressure_strain.csv"
check "--convert-only rebuilds Table 2" test "$(wc -l <"$l/contact_forces.csv")" -eq 7

# A deck LIGGGHTS rejects, and a LIGGGHTS that is not there: one clear line each, exit 1.
printf '#!/bin/sh\necho "ERROR: Unknown fix style particletemplate/multisphere (./src/modify.cpp:745)"\nexit 1\n' >"$work/fake"
chmod +x "$work/fake"
PEBBLEDEM_LIGGGHTS=$work/fake "$bin" --quiet simulate "$work/liggghts.toml" --engine liggghts --np 1 \
  -o "$work/rejected" >"$work/rejected.out" 2>&1
check "a rejected deck exits 1" test "$?" -eq 1
check "a rejected deck names LIGGGHTS's error" grep -q "ERROR: Unknown fix style" "$work/rejected.out"
PEBBLEDEM_LIGGGHTS=/nonexistent/liggghts "$bin" --quiet simulate "$work/liggghts.toml" --engine liggghts \
  -o "$work/missing" >"$work/missing.out" 2>&1
check "no LIGGGHTS exits 1" test "$?" -eq 1
check "no LIGGGHTS names the Debian packages" grep -q "liggghts and openmpi-bin" "$work/missing.out"

finish
