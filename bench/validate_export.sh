#!/usr/bin/env bash
# Validation and mesh export of a 100-clump library, at 1 and 2 threads in the same run (the
# 1-thread figures are the baseline: read the ratio). The library is built by `pebbledem process`
# from 100 photo sets: the 12 shipped samples copied under new ids. Validation's time is the
# "validation" timing in the library's metadata.json; export is timed whole.
#   bench/validate_export.sh [BUILD_DIR]   (default build/release; alone on the machine)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-$root/build/release}/app/pebbledem
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/photos"
sets=("$root"/samples/photosets/*/)
for i in $(seq 0 99); do
  src=${sets[$((i % ${#sets[@]}))]}
  id=$(basename "$src")-$(printf %03d "$i")
  cp -r "$src" "$work/photos/$id"
  sed -i "s/^id = .*/id = \"$id\"/" "$work/photos/$id/pebble.toml"
  grep -q '^id = ' "$work/photos/$id/pebble.toml" || echo "id = \"$id\"" >>"$work/photos/$id/pebble.toml"
done
seconds() { grep -o "\"$2\": [0-9.e+-]*" "$1" | head -1 | awk '{ print $2 }'; }
now() { date +%s.%N; }
printf '%-8s %14s %14s %14s %10s\n' threads validation_s export_glb_s export_stl_s clumps
for t in 1 2; do
  "$bin" --quiet --threads "$t" process "$work/photos" -o "$work/lib$t"
  v=$(seconds "$work/lib$t/metadata.json" validation)
  a=$(now); "$bin" --quiet --threads "$t" export "$work/lib$t" --format glb -o "$work/glb$t"; b=$(now)
  "$bin" --quiet --threads "$t" export "$work/lib$t" --format stl -o "$work/stl$t"; c=$(now)
  n=$(($(wc -l <"$work/lib$t/validation.csv") - 1))
  printf '%-8s %14.2f %14.2f %14.2f %10d\n' "$t" "$v" "$(awk -v x="$a" -v y="$b" 'BEGIN { print y - x }')" \
    "$(awk -v x="$b" -v y="$c" 'BEGIN { print y - x }')" "$n"
done
echo "library.glb: $(du -h "$work/glb2/library.glb" | cut -f1), library.stl: $(du -h "$work/stl2/library.stl" | cut -f1)"
