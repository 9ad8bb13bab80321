#!/usr/bin/env bash
# The speed goals of issue 15 as whole processes in the same run on the same file: a 60 min 16 kHz
# mono WAV of espeak-ng speech (examples/speech.ssml spoken by a few voices and rates, concatenated
# with sox and repeated to length), then RUNS rounds of, interleaved,
#   sox F -n stat
#   promanim analyze F -o tags.json
#   promanim F --rig rigs/pim.glb --profile profiles/pim.json -o out.glb     (the whole animate command)
# each on every CPU the process may use (promanim's analysis runs on all of them, sox on one), or, with
# CORE=N, each pinned to core N (taskset -c N: promanim then runs on one thread, like sox). Prints
# each command's median wall time and the two ratios against sox: analyze <= 4x, animate <= 6x; and
# the same for the CPU time (user + sys, GNU time): the work done, which threads do not reduce.
# The input is cached in BENCH_DIR (kept when given), so a second run skips the synthesis.
# usage: bench/bench_ratios.sh [--generate-only]   (env: RUNS=3, MINUTES=60, BENCH_DIR=tmp dir, BUILD=build, CORE=unset,
#                                 PROMANIM=BUILD/src/promanim)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RUNS="${RUNS:-3}"; MINUTES="${MINUTES:-60}"; BUILD="${BUILD:-$repo/build}"; CORE="${CORE:-}"
PROMANIM="${PROMANIM:-$BUILD/src/promanim}"
generate_only=0
case "${1:-}" in
  --generate-only) generate_only=1 ;;
  "") ;;
  *) echo "bench_ratios: unknown argument $1 (usage: bench/bench_ratios.sh [--generate-only])" >&2; exit 2 ;;
esac
die() { echo "bench_ratios: $*" >&2; exit 1; }
[[ -x /usr/bin/time ]] || die "/usr/bin/time is missing (Debian package time)"
for tool in espeak-ng sox soxi taskset bc; do command -v "$tool" >/dev/null || die "$tool not found (scripts/setup.sh)"; done
[[ "$RUNS" =~ ^[1-9][0-9]*$ ]] || die "RUNS must be a positive integer, got '$RUNS'"
[[ "$MINUTES" =~ ^[1-9][0-9]*$ ]] || die "MINUTES must be whole minutes, got '$MINUTES'"
[[ -z "$CORE" || "$CORE" =~ ^[0-9]+$ ]] || die "CORE must be a core number, got '$CORE'"
pin=()
[[ -n "$CORE" ]] && pin=(taskset -c "$CORE")
(( generate_only )) || [[ -x "$PROMANIM" ]] || die "$PROMANIM not found; build first (scripts/build.sh)"
dir="${BENCH_DIR:-$(mktemp -d)}"; mkdir -p "$dir"
[ -n "${BENCH_DIR:-}" ] || trap 'rm -rf "$dir"' EXIT

in="$dir/espeak_${MINUTES}min_16k.wav"
if [[ ! -s "$in" ]]; then
  # About 4 min of distinct speech: the example monologue by four voices at two rates, 16 kHz mono,
  # each peak-normalised; then repeated and cut to exactly MINUTES.
  parts=()
  for voice in en-us en-gb en-us+f3 en-gb-scotland; do
    for rate in 150 175; do
      part="$dir/part_${voice//[^a-z0-9]/_}_$rate.wav"
      espeak-ng -v "$voice" -s "$rate" -m -w "$dir/raw.wav" -f "$repo/examples/speech.ssml"
      sox -D "$dir/raw.wav" -r 16000 -b 16 -c 1 "$part" gain -n -1
      parts+=("$part")
    done
  done
  sox "${parts[@]}" "$dir/one.wav"
  secs=$((MINUTES * 60)); one=$(soxi -D "$dir/one.wav")
  reps=$(python3 -c "import math; print(math.ceil($secs / $one) - 1)")
  sox "$dir/one.wav" "$in" repeat "$reps" trim 0 "$secs"
  rm -f "$dir/raw.wav" "$dir/one.wav" "${parts[@]}"
fi
(( generate_only )) && { echo "$in: $(soxi -D "$in") s"; exit 0; }

median() { sort -g | awk '{ v[NR] = $1 } END { if (NR % 2) print v[(NR + 1) / 2]; else print (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
timeit() {  # appends "wall cpu" of "$@" (pinned with CORE) to $dir/times_$1.txt; fails loudly if the command does
  local name=$1
  shift
  /usr/bin/time -f '%e %U %S' -o "$dir/time.txt" "${pin[@]}" "$@" >/dev/null 2>"$dir/stderr.txt" ||
    { cat "$dir/stderr.txt" >&2; die "failed: $*"; }
  awk '{ printf "%.3f %.3f\n", $1, $2 + $3 }' "$dir/time.txt" | tee -a "$dir/times_$name.txt"
}
where=$([[ -n "$CORE" ]] && echo "pinned to core $CORE" || echo "on all $(nproc) CPUs")
echo "input: $in ($(soxi -D "$in") s, $(soxi -r "$in") Hz, $(soxi -c "$in") channel); $RUNS rounds, $where"
rm -f "$dir"/times_*.txt
for ((r = 1; r <= RUNS; r++)); do
  s=$(timeit sox sox "$in" -n stat)
  a=$(timeit analyze "$PROMANIM" analyze "$in" -o "$dir/tags.json" --quiet)
  c=$(timeit animate "$PROMANIM" "$in" --rig "$repo/rigs/pim.glb" --profile "$repo/profiles/pim.json" -o "$dir/out.glb" --quiet)
  echo "  round $r (wall cpu, s): sox $s, analyze $a, animate $c"
done
col() { awk -v c="$2" '{ print $c }' "$dir/times_$1.txt" | median; }
for c in 1 2; do
  kind=$([[ $c == 1 ]] && echo wall || echo "CPU (user + sys)")
  s=$(col sox $c); a=$(col analyze $c); n=$(col animate $c)
  printf '%s medians: sox stat %.3f s, analyze %.3f s, animate %.3f s\n' "$kind" "$s" "$a" "$n"
  printf '  analyze / sox stat: %.2f x (goal <= 4)\n' "$(echo "$a / $s" | bc -l)"
  printf '  animate / sox stat: %.2f x (goal <= 6)\n' "$(echo "$n / $s" | bc -l)"
done
