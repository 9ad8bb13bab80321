#!/usr/bin/env bash
# Two promanim binaries back to back on the same file, alternating (A B, then B A, ...), with
# `sox F -n stat` in every round: the comparison that survives a shared, noisy machine (both binaries
# meet the same load), where bench_ratios.sh's absolute ratios do not. Prints each binary's median wall,
# user and sys time and its ratio to sox's median, and whether the two outputs are byte-identical.
# usage: bench/bench_ab.sh OLD_PROMANIM NEW_PROMANIM [analyze|animate]
#        (env: RUNS=9, F=/tmp/bench60/espeak_60min_16k.wav (bench_ratios.sh makes it), OUT=tmp dir)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
[[ $# -ge 2 ]] || { echo "usage: bench/bench_ab.sh OLD_PROMANIM NEW_PROMANIM [analyze|animate]" >&2; exit 2; }
A=$1 B=$2 what=${3:-analyze}
RUNS="${RUNS:-9}"; F="${F:-/tmp/bench60/espeak_60min_16k.wav}"
[[ -s "$F" ]] || { echo "bench_ab: $F not found (BENCH_DIR=/tmp/bench60 bench/bench_ratios.sh --generate-only)" >&2; exit 1; }
o="${OUT:-$(mktemp -d)}"; mkdir -p "$o"; rm -f "$o"/times_*.txt
[ -n "${OUT:-}" ] || trap 'rm -rf "$o"' EXIT
run() {  # run NAME BINARY
  local out="$o/$1.json" cmd
  if [[ $what == animate ]]; then out="$o/$1.glb"; cmd=("$2" "$F" --rig "$repo/rigs/pim.glb" --profile "$repo/profiles/pim.json" -o "$out" --quiet)
  else cmd=("$2" analyze "$F" -o "$out" --quiet); fi
  /usr/bin/time -f '%e %U %S' -a -o "$o/times_$1.txt" "${cmd[@]}" >/dev/null
}
for ((r = 0; r < RUNS; r++)); do
  /usr/bin/time -f '%e %U %S' -a -o "$o/times_sox.txt" sox "$F" -n stat 2>/dev/null
  if ((r % 2)); then run B "$B"; run A "$A"; else run A "$A"; run B "$B"; fi
done
med() { awk -v c="$2" '{ print $c }' "$o/times_$1.txt" | sort -g | awk '{ v[NR] = $1 } END { if (NR % 2) print v[(NR + 1) / 2]; else print (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
s=$(med sox 1)
for x in A B; do
  printf '%s %s: wall %s s, user %s s, sys %s s; / sox stat %.2f x\n' "$what" "$x" "$(med $x 1)" "$(med $x 2)" "$(med $x 3)" "$(echo "$(med $x 1) / $s" | bc -l)"
done
echo "sox stat wall median $s s; load average $(cut -d' ' -f1-3 /proc/loadavg); $RUNS rounds"
ext=$([[ $what == animate ]] && echo glb || echo json)
cmp -s "$o/A.$ext" "$o/B.$ext" && echo "outputs byte-identical" || echo "OUTPUTS DIFFER"
