#!/usr/bin/env bash
# A sphere bed of bench/solver_bench.cc in the paper's 0.343 x 0.236 m container, a 0.1 x 0.1 x
# 0.01 m plate coming down at 0.1 m/s, run in LIGGGHTS-PUBLIC and in pebbledem, in one run, and
# the ratio of throughputs. Two beds:
#   lattice: 70,560 spheres of 4.9 mm in a simple cubic lattice, touching (the default);
#   random:  70,000 spheres of 4-7 mm rained and settled by solver_bench (about 14 minutes on
#            two threads), written as a LIGGGHTS data file that both engines then read.
#
#   bench/liggghts_compare.sh [BUILD_DIR] [NP] [BED]  (defaults: build/release, 2, lattice)
#
# Both sides: linear (Hooke) springs kn = 4.8e6, kt = 2.4e7 N/m, friction 0.37, no viscous
# damping, dt = 5e-7 s, gravity; 2000 warm-up steps, then timing. The skin: LIGGGHTS a fixed
# 0.4 of the smallest radius (0.98 mm lattice, 0.8 mm random); pebbledem's first list is built
# with the same and later ones adapt below it (one build in these runs). The timed steps are of
# one state: the plate coming down above the bed, which it reaches at step 4000. LIGGGHTS times
# its 1500 steps after the warm-up (LIGGGHTS_WARMUP, LIGGGHTS_STEPS: steps 2000-3500);
# pebbledem Google Benchmark's blocks of 100 steps after its warm-up for 3 s (200-700 steps,
# from step 2000). (Until 2026-12-24 LIGGGHTS timed 5000, 3000 of them with the plate on the
# bed.)
# (dt = 1.5e-6 s blows up on both engines here: with kt = 2.4e7 N/m and six contacts a
# sphere the rotational critical step is 2 / sqrt(15 kt / m) = 1.4e-6 s.)
# Two comparisons, each said by name in the output:
#   damping off: no local damping on either side.
#   damping on:  pebbledem's local damping 0.7 (forces and moments) against LIGGGHTS with the
#                same damping emulated on forces only by fix addforce (LIGGGHTS has none built in).
# Installs liggghts and openmpi-bin from Debian if missing.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
np=${2:-2}
bed=${3:-lattice}
case "$bed" in
  lattice) skin=0.00098 bench_prefix=BM_SphereBed ;;
  random) skin=0.0008 bench_prefix=BM_RandomSphereBed ;;
  *) echo "liggghts_compare.sh: BED = '$bed': expected lattice or random" >&2; exit 2 ;;
esac
case "$np" in
  1 | 2) ;;
  *) echo "liggghts_compare.sh: NP = '$np': expected 1 or 2 (solver_bench's thread counts)" >&2; exit 2 ;;
esac

# shellcheck source=bench/liggghts_lib.sh
source bench/liggghts_lib.sh
ensure_liggghts
cmake --build "$build" --target solver_bench > /dev/null  # never a stale solver_bench

make_work

if [ "$bed" = random ]; then
  # solver_bench rains the bed and writes it (about 14 minutes on two cores), or a bed it wrote
  # before is reused: PEBBLEDEM_BENCH_BED=FILE keeps it for the next run. Then the plate's
  # height: 0.2 mm above the highest sphere, as solver_bench places it.
  # (The rain's call also runs the 1-thread benchmark once: its own MinTime is not shortened.)
  if [ -n "${PEBBLEDEM_BENCH_BED:-}" ] && [ -s "$PEBBLEDEM_BENCH_BED" ]; then
    echo "the random bed from $PEBBLEDEM_BENCH_BED"
    cp "$PEBBLEDEM_BENCH_BED" "$work/bed.data"
  else
    target=${PEBBLEDEM_BENCH_BED:-$work/bed.data}
    echo "raining the random bed into $target (solver_bench, about 14 minutes on two cores)"
    if ! PEBBLEDEM_BENCH_BED="$target" "$build/bench/solver_bench" \
      --benchmark_filter="^BM_RandomSphereBed/1/" > "$work/rain.out" 2>&1; then
      echo "liggghts_compare.sh: solver_bench failed raining the bed; the end of its output:" >&2
      tail -n 20 "$work/rain.out" >&2
      exit 1
    fi
    [ "$target" = "$work/bed.data" ] || cp "$target" "$work/bed.data"
  fi
  n=$(awk '/^Atoms/ { on = 1; next } on && NF == 7 { n++ } END { print n + 0 }' "$work/bed.data")
  [ "$n" = 70000 ] || {
    echo "liggghts_compare.sh: $work/bed.data: $n spheres on 'id type diameter density x y z' lines, expected solver_bench's 70000 (remove the file to rain it again)" >&2
    exit 1
  }
  awk '/^Atoms/ { on = 1; next } on && NF == 7 { t = $7 + $3 / 2; if (t > top) top = t }
       END { printf "%.9g\n", top + 0.0002 }' "$work/bed.data" > "$work/top.txt"
else
r=0.00245
awk -v r="$r" 'BEGIN {
  pitch = 2 * r * (1 - 1e-5); L = 0.343; W = 0.236; layers = 21;
  nx = int(L / pitch); ny = int(W / pitch); n = nx * ny * layers;
  printf "LIGGGHTS data file: pebbledem bench bed\n\n%d atoms\n1 atom types\n\n", n;
  printf "%.6f %.6f xlo xhi\n%.6f %.6f ylo yhi\n0 0.3 zlo zhi\n\nAtoms\n\n", -L/2, L/2, -W/2, W/2;
  id = 0;
  for (k = 0; k < layers; k++) for (j = 0; j < ny; j++) for (i = 0; i < nx; i++)
    printf "%d 1 %.8f 2777 %.9f %.9f %.9f\n", ++id, 2 * r, -L/2 + pitch * (i + 0.5),
           -W/2 + pitch * (j + 0.5), r * (1 - 1e-5) + pitch * k;
  top = pitch * layers + 0.0002;
  print top > "'"$work"'/top.txt";
}' > "$work/bed.data"
fi
top=$(cat "$work/top.txt")

# The plate as a closed box of 12 triangles (ASCII STL).
awk -v z0="$top" 'function tri(a, b, c) {
  printf "facet normal 0 0 0\n outer loop\n  vertex %s\n  vertex %s\n  vertex %s\n endloop\nendfacet\n", a, b, c }
BEGIN {
  z1 = z0 + 0.01; h = 0.05;
  # (-h) in parentheses: awk reads " " -h as a subtraction, which wrote "-0.05-0.05 z" and
  # left LIGGGHTS a plate of misplaced triangles.
  p[0] = (-h) " " (-h) " " z0; p[1] = h " " (-h) " " z0; p[2] = h " " h " " z0; p[3] = (-h) " " h " " z0;
  p[4] = (-h) " " (-h) " " z1; p[5] = h " " (-h) " " z1; p[6] = h " " h " " z1; p[7] = (-h) " " h " " z1;
  print "solid plate";
  tri(p[0], p[2], p[1]); tri(p[0], p[3], p[2]); tri(p[4], p[5], p[6]); tri(p[4], p[6], p[7]);
  tri(p[0], p[1], p[5]); tri(p[0], p[5], p[4]); tri(p[1], p[2], p[6]); tri(p[1], p[6], p[5]);
  tri(p[2], p[3], p[7]); tri(p[2], p[7], p[6]); tri(p[3], p[0], p[4]); tri(p[3], p[4], p[7]);
  print "endsolid plate" }' > "$work/plate.stl"

deck() {  # deck DAMPING(0|1)
  cat <<EOF
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
read_data bed.data
neighbor $skin bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 5e7
fix m2 all property/global poissonsRatio peratomtype 0.3
fix m3 all property/global kn peratomtypepair 1 4.8e6
fix m4 all property/global kt peratomtypepair 1 2.4e7
fix m5 all property/global gamman peratomtypepair 1 0.0
fix m6 all property/global gammat peratomtypepair 1 0.0
fix m7 all property/global coefficientFriction peratomtypepair 1 0.37
pair_style gran model hooke/stiffness tangential history
pair_coeff * *
timestep 5e-7
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
fix floor all wall/gran model hooke/stiffness tangential history primitive type 1 zplane 0.0
fix xlo all wall/gran model hooke/stiffness tangential history primitive type 1 xplane -0.1715
fix xhi all wall/gran model hooke/stiffness tangential history primitive type 1 xplane 0.1715
fix ylo all wall/gran model hooke/stiffness tangential history primitive type 1 yplane -0.118
fix yhi all wall/gran model hooke/stiffness tangential history primitive type 1 yplane 0.118
fix pl all mesh/surface/stress file plate.stl type 1
fix wplate all wall/gran model hooke/stiffness tangential history mesh n_meshes 1 meshes pl
fix mv all move/mesh mesh pl linear 0.0 0.0 -0.1
fix integr all nve/sphere
EOF
  if [ "$1" = 1 ]; then
    cat <<'EOF'
variable dx atom -0.7*abs(fx)*vx/(abs(vx)+1e-30)
variable dy atom -0.7*abs(fy)*vy/(abs(vy)+1e-30)
variable dz atom -0.7*abs(fz)*vz/(abs(vz)+1e-30)
fix localdamp all addforce v_dx v_dy v_dz
EOF
  fi
  cat <<EOF
thermo 1000
run ${LIGGGHTS_WARMUP:-2000}
run ${LIGGGHTS_STEPS:-1500}
EOF
}

liggghts_rate() {  # liggghts_rate DAMPING -> sphere-steps per second of the timed run
  deck "$1" > "$work/in.bench"
  if ! (cd "$work" && mpirun --allow-run-as-root --oversubscribe -np "$np" liggghts -in in.bench -log "log.$1" > "out.$1" 2>&1); then
    echo "liggghts_compare.sh: LIGGGHTS failed; the end of its output:" >&2
    tail -n 20 "$work/out.$1" >&2
    return 1
  fi
  liggghts_last_rate "$work/log.$1" ||
    { echo "liggghts_compare.sh: no timed run in $work/log.$1" >&2; return 1; }
}

pebbledem_rate() {  # pebbledem_rate BENCHMARK -> sphere-steps per second at NP threads
  if ! PEBBLEDEM_BENCH_BED="$work/bed.data" "$build/bench/solver_bench" --benchmark_filter="^$1/$np/" \
    --benchmark_format=json > "$work/bench.json" 2> "$work/bench.err"; then
    echo "liggghts_compare.sh: solver_bench failed on $1/$np; the end of its output:" >&2
    tail -n 20 "$work/bench.err" >&2
    return 1
  fi
  awk -F: '/"sphere_steps_per_s"/ { gsub(/[ ,]/, "", $2); print $2; exit }' "$work/bench.json"
}

echo "bed: $bed, $(grep -c '^[0-9]* 1 ' "$work/bed.data") spheres; $np MPI processes (LIGGGHTS) and $np threads (pebbledem)"
for damping in 0 1; do
  name=$([ "$damping" = 1 ] && echo "damping on (pebbledem local damping; LIGGGHTS fix addforce emulation)" || echo "damping off")
  bench=$([ "$damping" = 1 ] && echo "${bench_prefix}LocalDamping" || echo "$bench_prefix")
  l=$(liggghts_rate "$damping") || exit 1
  p=$(pebbledem_rate "$bench") || exit 1
  [ -n "$p" ] || { echo "liggghts_compare.sh: solver_bench gave no rate for $bench/$np" >&2; exit 1; }
  awk -v n="$name" -v l="$l" -v p="$p" 'BEGIN {
    printf "%s: LIGGGHTS %.3g sphere-steps/s, pebbledem %.3g sphere-steps/s, ratio %.2f\n", n, l, p, p / l }'
done
