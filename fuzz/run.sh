#!/usr/bin/env bash
# Builds the libFuzzer targets (the `fuzz` preset: clang-14, ASan+UBSan) and runs each for a stated
# time on a corpus seeded from the shipped samples, then prints per target the executions, the
# coverage and any finding (a crash, hang, leak, sanitizer report or an exception other than
# pebbledem::Error; its input kept under build/fuzz/findings/TARGET/).
#
#   fuzz/run.sh [SECONDS] [TARGET...]     default 600 s each, every target
#
# The corpus grows under build/fuzz/corpus/TARGET and is reused by the next run.
#
# PEBBLEDEM_FUZZ_BUILD=DIR runs the targets of a build tree already built instead (the asan
# preset's, which builds them beside the tests: its ctest tests fuzz.short.TARGET run each here
# for a short time, in CI), its corpus (DIR/corpus/TARGET) and findings (DIR/findings/TARGET)
# under DIR; a relative DIR is taken from the project's folder. PEBBLEDEM_FUZZ_INPUT_TIMEOUT is
# the seconds one input may take before it counts as a hang (default 10).
set -uo pipefail
cd "$(dirname "$0")/.." || exit 1
all=(fuzz_config_toml fuzz_pebble_toml fuzz_clump_json fuzz_mesh fuzz_run_csv fuzz_photograph
  fuzz_checkpoint fuzz_contours)
usage="usage: fuzz/run.sh [SECONDS] [TARGET...]; the targets: ${all[*]}"
seconds=${1:-600}
[[ $seconds =~ ^[1-9][0-9]*$ ]] || { echo "fuzz/run.sh: SECONDS is '$seconds': expected a whole number of seconds, at least 1; $usage" >&2; exit 1; }
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=("${all[@]}")
for t in "${targets[@]}"; do
  [[ " ${all[*]} " == *" $t "* ]] || { echo "fuzz/run.sh: no target '$t'; $usage" >&2; exit 1; }
done

if [ -n "${PEBBLEDEM_FUZZ_BUILD:-}" ]; then
  root=$PEBBLEDEM_FUZZ_BUILD
  for t in "${targets[@]}"; do
    [ -x "$root/fuzz/$t" ] || {
      echo "$root/fuzz/$t: not built: PEBBLEDEM_FUZZ_BUILD names a build folder with the fuzz targets (PEBBLEDEM_FUZZ=ON: the asan preset's build/asan, after cmake --build --preset asan)" >&2
      exit 1
    }
  done
else
  cmake --preset fuzz >/dev/null || exit 1
  cmake --build --preset fuzz --target "${targets[@]}" || exit 1
  root=build/fuzz
fi
input_timeout=${PEBBLEDEM_FUZZ_INPUT_TIMEOUT:-10}
seed() {  # seed TARGET: the corpus's first inputs, once
  local dir=$root/corpus/$1
  [ -d "$dir" ] && return
  mkdir -p "$dir"
  case $1 in
    fuzz_config_toml) cp samples/*.toml "$dir/" ;;
    fuzz_pebble_toml)
      for f in samples/photosets/*/pebble.toml; do cp "$f" "$dir/$(basename "$(dirname "$f")").toml"; done ;;
    fuzz_clump_json)
      for f in samples/library/*.json samples/library-photos/*.json; do
        cp "$f" "$dir/$(basename "$(dirname "$f")")-$(basename "$f")"
      done ;;
    fuzz_mesh)  # a tetrahedron in each format, behind the byte that picks it (0 STL, 1 OBJ, 2 PLY)
      { printf '\0'; cat <<'STL'
solid t
facet normal 0 0 -1
outer loop
vertex 0 0 0
vertex 0 1 0
vertex 1 0 0
endloop
endfacet
facet normal 0 -1 0
outer loop
vertex 0 0 0
vertex 1 0 0
vertex 0 0 1
endloop
endfacet
facet normal -1 0 0
outer loop
vertex 0 0 0
vertex 0 0 1
vertex 0 1 0
endloop
endfacet
facet normal 1 1 1
outer loop
vertex 1 0 0
vertex 0 1 0
vertex 0 0 1
endloop
endfacet
endsolid t
STL
      } >"$dir/tetra.stl"
      { printf '\1'; printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n'; } >"$dir/tetra.obj"
      { printf '\2'; printf 'ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n'; } >"$dir/tetra.ply"
      ;;
    fuzz_run_csv)
      { echo "strain_percent,penetration_mm,pressure_kPa,plate_force_N"
        for k in 0 1 2 3 4 5; do echo "$k.0,$((k * 3)).0,$((k * k * 4)).5,$((k * 12)).25"; done
      } >"$dir/pressure_strain.csv"
      printf 'strain_percent,pressure_kPa\n0,0\n1.13,2.0\n5.65,58.5\n' >"$dir/reference.csv" ;;
    fuzz_photograph)  # a 160 x 120 grey PNG of a dark ellipse on a pale backdrop (behind byte 0)
      python3 - "$dir/ellipse.png" <<'PY'
import struct, sys, zlib
w, h = 160, 120
rows = b"".join(b"\0" + bytes(60 if ((x - 80) / 50) ** 2 + ((y - 60) / 30) ** 2 < 1 else 200
                               for x in range(w)) for y in range(h))
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)) \
    + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")
open(sys.argv[1], "wb").write(b"\0" + png)
PY
      ;;
    fuzz_contours)  # a pebble's contours folder: each file of the fixture, behind its byte
      PEBBLEDEM_FUZZ_WRITE_SEEDS="$dir" "$root/fuzz/$1" >/dev/null ;;
    fuzz_checkpoint)  # the restart files of a small run, the first of each stage, as it wrote them
      PEBBLEDEM_FUZZ_WRITE_SEEDS="$dir" "$root/fuzz/$1" >/dev/null ;;
  esac
}

status=0
for t in "${targets[@]}"; do
  seed "$t"
  mkdir -p "$root/findings/$t"
  log=$root/$t.log
  max_len=65536
  [ "$t" = fuzz_checkpoint ] && max_len=262144  # driver.json and scene.bin of ~30 clumps
  ASAN_OPTIONS=detect_leaks=1 LSAN_OPTIONS=suppressions=$PWD/fuzz/lsan.supp "$root/fuzz/$t" "$root/corpus/$t" -max_total_time="$seconds" \
    -timeout="$input_timeout" -rss_limit_mb=2048 -max_len="$max_len" -print_final_stats=1 \
    -artifact_prefix="$root/findings/$t/" >"$log" 2>&1
  rc=$?
  runs=$(grep -o 'Done [0-9]* runs in [0-9]* second(s)' "$log" | tail -1)
  cov=$(grep -oE 'cov: [0-9]+ ft: [0-9]+' "$log" | tail -1)
  if [ $rc -eq 0 ]; then
    echo "$t: no finding; ${runs:-no runs}; ${cov:-no coverage line}"
  else
    status=1
    echo "$t: FINDING (exit $rc), see $log and $root/findings/$t/:"
    grep -m3 -E 'ERROR|runtime error|terminate|deadly|timeout' "$log" | sed 's/^/  /'
  fi
done
exit $status
