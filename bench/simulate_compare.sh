#!/usr/bin/env bash
# One compression test run by two builds of pebbledem, one after the other on this machine,
# for a speed ratio measured in one session (a change's baseline beside it): the wall time of
# each stage and of the whole run for both, their ratio, and whether the two curves are the
# same bits (a change meant to be only faster must keep them).
# Usage: bench/simulate_compare.sh BASELINE_BIN CANDIDATE_BIN [CONFIG] [THREADS]
#   CONFIG defaults to samples/small.toml (on the shipped sample library), THREADS to 2.
#   Build a baseline with: git worktree add /tmp/base REV && cmake --preset release -S /tmp/base
#   && cmake --build /tmp/base/build/release --target pebbledem
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
[ $# -ge 2 ] || { echo "usage: $0 BASELINE_BIN CANDIDATE_BIN [CONFIG] [THREADS]" >&2; exit 2; }
base=$1 cand=$2 config=${3:-$here/samples/small.toml} threads=${4:-2}
for b in "$base" "$cand"; do [ -x "$b" ] || { echo "$b: not an executable" >&2; exit 2; }; done
out=$(mktemp -d)
[ -n "${KEEP_WORK:-}" ] && echo "work folder: $out" || trap 'rm -rf "$out"' EXIT
# The config's library, relative to the config's own folder, made absolute for the copies.
dir=$(cd "$(dirname "$config")" && pwd)
lib=$(sed -n 's/^library *= *"\([^"]*\)".*/\1/p' "$config" | head -1)
case "$lib" in /*) ;; *) lib="$dir/$lib" ;; esac
sed "s|^library *=.*|library = \"$lib\"|" "$config" >"$out/config.toml"
for side in base cand; do
  bin=$base; [ "$side" = cand ] && bin=$cand
  "$bin" --quiet --threads "$threads" simulate "$out/config.toml" -o "$out/$side" >/dev/null
done
python3 - "$out/base/metadata.json" "$out/cand/metadata.json" <<'PY'
import json, sys
a, b = (json.load(open(p))["timings_s"] for p in sys.argv[1:3])
print(f"{'stage':28s} {'baseline s':>11s} {'candidate s':>12s} {'ratio':>7s}")
for k in a:
    if k in b and a[k] > 0.05:
        print(f"{k:28s} {a[k]:11.1f} {b[k]:12.1f} {a[k] / max(b[k], 1e-9):7.2f}")
PY
if cmp -s "$out/base/pressure_strain.csv" "$out/cand/pressure_strain.csv"; then
  echo "curves: the same bits"
else
  echo "curves: differ (last rows: $(tail -n 1 "$out/base/pressure_strain.csv" | cut -d, -f1-3) vs" \
    "$(tail -n 1 "$out/cand/pressure_strain.csv" | cut -d, -f1-3))"
fi
