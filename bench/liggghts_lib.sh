# shellcheck shell=bash
# Shared by the LIGGGHTS comparisons (bench/liggghts_compare.sh, bench/liggghts_clump_compare.sh);
# source it from the project root.

# Installs Debian's liggghts and openmpi-bin if either is missing.
ensure_liggghts() {
  local p sudo=()
  for p in liggghts openmpi-bin; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
      [ "$(id -u)" -ne 0 ] && sudo=(sudo)
      "${sudo[@]}" apt-get update -q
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

# Each timed run of a LIGGGHTS log, a line each: "PHASE RATE ATOMS". RATE is sphere-steps per
# second, A S / T from its "Loop time of T on P procs [(...)] for S steps with A atoms" line, read
# by the words around the numbers (an OpenMP build words the line differently), 0 where they are
# not there; PHASE is X of the last "bench: X" line before it since the previous run, else "-".
liggghts_loop_rates() {
  awk '/^bench: / { phase = $2 }
    /^Loop time of/ {
      t = $4; steps = 0; atoms = 0
      for (i = 5; i < NF; i++) {
        if ($i == "for" && $(i + 2) == "steps") steps = $(i + 1)
        if ($i == "with" && $(i + 2) ~ /^atoms/) atoms = $(i + 1)
      }
      rate = (t > 0 && steps > 0 && atoms > 0) ? atoms * steps / t : 0
      printf "%s %.6g %d\n", phase == "" ? "-" : phase, rate, atoms
      phase = ""
    }' "$1"
}

# The sphere-steps per second of the last timed run in a LIGGGHTS log; none, or no rate: exit 1.
liggghts_last_rate() {
  liggghts_loop_rates "$1" | awk 'END { if (!($2 > 0)) exit 1; print $2 }'
}
