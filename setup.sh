#!/usr/bin/env bash
# pebbledem's one setup script.
#
#   ./setup.sh            install the Debian 12 packages that are missing (nothing if all are there)
#   ./setup.sh build      ... then configure and build the release preset
#   ./setup.sh demo       ... then run the main job on the shipped samples (pebbledem demo)
#   ./setup.sh test       ... then run the whole test suite (release), and the fast tests and a
#                         short run of each fuzz target under ASan+UBSan (asan preset, clang-14)
#   ./setup.sh fuzz [S]   ... clang-14 and libFuzzer too, then run each fuzz target S seconds
#                         (default 600; fuzz/run.sh)
#
# Idempotent: packages already installed are not touched, builds are incremental.
set -euo pipefail
cd "$(dirname "$0")"

packages=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  libopencv-dev libeigen3-dev libceres-dev libcgal-dev libassimp-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libspdlog-dev libfmt-dev
  zlib1g-dev clang-format gnuplot-nox
)
# npm bundles the report page's 3D viewer at build time (a machine's own Node.js may bring it).
if ! command -v npm >/dev/null 2>&1; then packages+=(nodejs npm); fi
# The browser test (the report pages in headless Chromium), the LIGGGHTS comparison, and the
# peers that read back what pebbledem writes: ParaView (the VTK collections; pvpython is in
# python3-paraview, which paraview only recommends), LIGGGHTS and Yade
# (the clump templates), pandas (python/pebbledem.py).
test_packages=(chromium chromium-driver python3-selenium python3-pandas liggghts openmpi-bin paraview python3-paraview yade)
# The fuzz targets (fuzz/) and the asan preset, which builds them beside the tests: clang, its
# libFuzzer and sanitizer runtimes, and its OpenMP (clang's -fopenmp is libomp's, not GCC's).
fuzz_packages=(clang-14 libclang-rt-14-dev libomp-14-dev)

install_missing() {
  local missing=()
  for p in "${packages[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
      missing+=("$p")
    fi
  done
  if [ ${#missing[@]} -eq 0 ]; then
    echo "setup: all ${#packages[@]} Debian packages present"
    return
  fi
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then sudo=(sudo); fi
  echo "setup: installing ${missing[*]}"
  "${sudo[@]}" apt-get update -q
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
}

build() {  # build PRESET
  # A tree another compiler configured (build/asan was GCC's before the preset took clang-14)
  # cannot change compiler in place: it is configured afresh, its cache discarded.
  cmake --preset "$1" >/dev/null 2>&1 || cmake --preset "$1" --fresh >/dev/null
  cmake --build --preset "$1" -j "$(nproc)"
}

mode=${1:-deps}
case "$mode" in
  deps)
    install_missing
    ;;
  build)
    install_missing
    build release
    ;;
  demo)
    install_missing
    build release
    build/release/app/pebbledem --version
    build/release/app/pebbledem demo -o "${PEBBLEDEM_DEMO_OUT:-demo-out}"
    ;;
  test)
    packages+=("${test_packages[@]}" "${fuzz_packages[@]}")
    install_missing
    build release
    ctest --preset release
    build asan
    ctest --preset asan
    ;;
  fuzz)
    packages+=("${fuzz_packages[@]}")
    install_missing
    fuzz/run.sh "${2:-600}"
    ;;
  *)
    echo "usage: ./setup.sh [deps|build|demo|test|fuzz [SECONDS]]" >&2
    exit 1
    ;;
esac
