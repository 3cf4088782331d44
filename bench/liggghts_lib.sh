# shellcheck shell=bash
# Shared by the LIGGGHTS comparisons (bench/liggghts_compare.sh, bench/liggghts_clump_compare.sh);
# source it from the project root.

# Installs Debian's liggghts and openmpi-bin if either is missing.
ensure_liggghts() {
  local p sudo=()
  for p in liggghts openmpi-bin; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
      [ "$(id -u)" -ne 0 ] && sudo=(sudo)
      "${sudo[@]}" apt-get install -y -q --no-install-recommends liggghts openmpi-bin
      return
    fi
  done
}

# A scratch folder in $work, removed at exit unless KEEP_WORK is set (then its path is printed).
make_work() {
  work=$(mktemp -d)
  if [ -n "${KEEP_WORK:-}" ]; then
    echo "work folder: $work"
  else
    trap 'rm -rf "$work"' EXIT
  fi
}
