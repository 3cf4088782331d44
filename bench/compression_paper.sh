#!/usr/bin/env bash
# The paper's compression test (samples/paper.toml: full-size container, 88.5 mm layer, the
# twelve sample pebbles) end to end on this machine's cores: once with the plate sped up ten
# times (2000 mm/min) and once at the laboratory speed (200 mm/min), each from an empty
# container. Prints the wall time of each stage, the peak memory, the specimen, the peak
# pressure and the inertial number (quasi-static below 1e-3) from each run's metadata.json.
# Usage: bench/compression_paper.sh [build/release/app/pebbledem] [fast|lab|both]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="${1:-$here/build/release/app/pebbledem}"
which="${2:-both}"
out="${PEBBLEDEM_BENCH_OUT:-$(mktemp -d)}"
echo "runs in $out"
run() {  # run NAME SPEED
  sed "s|^library = .*|library = \"$here/samples/library-photos\"|" "$here/samples/paper.toml" >"$out/$1.toml"
  printf '[plate]\nspeed_mm_per_min = %s\n' "$2" >>"$out/$1.toml"
  local start end
  start=$(date +%s.%N)
  "$bin" --quiet simulate "$out/$1.toml" -o "$out/$1" --force
  end=$(date +%s.%N)
  awk -v a="$start" -v b="$end" -v n="$1" -v v="$2" 'BEGIN { printf "%s (plate %s mm/min): %.1f s wall\n", n, v, b - a }'
  python3 - "$out/$1/metadata.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
print("  stages: " + ", ".join(f"{k} {v:.0f} s" for k, v in m["timings_s"].items()))
n = m["notes"]
print(f"  {n['clumps']} clumps, {n['spheres']} spheres, surface {n['surface_mean_mm']:.2f} mm, "
      f"porosity {n['porosity']:.4f}, coordination {n['coordination_number']:.3f}, "
      f"peak memory {n['peak_resident_MB']:.0f} MB")
print(f"  peak pressure {n['peak_pressure_kPa']:.4g} kPa, inertial number {n['inertial_number']}, "
      f"steps {n['steps']}, time steps {n['time_step_deposition_s']:.4g} / {n['time_step_test_s']:.4g} s")
PY
}
case "$which" in
  fast) run fast 2000 ;;
  lab) run lab 200 ;;
  both) run fast 2000; run lab 200 ;;
esac
