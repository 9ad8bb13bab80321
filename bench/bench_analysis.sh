#!/usr/bin/env bash
# Analysis-stage benchmark (issue 3): 60 min of 16 kHz mono speech made from examples/speech.wav
# repeated with sox; prints the median of RUNS analysis-only times (bench/analysis_bench.cpp; like
# everything here pinned to core 0, since the goal is for one core), the
# median whole-command time, the median `sox FILE -n stat` time on the same file, and their ratio.
# usage: bench/bench_analysis.sh   (env: RUNS=5, MINUTES=60, BENCH_DIR=tmp dir, BUILD=build)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RUNS="${RUNS:-5}"; MINUTES="${MINUTES:-60}"; BUILD="${BUILD:-$repo/build}"
dir="${BENCH_DIR:-$(mktemp -d)}"; mkdir -p "$dir"
[ -n "${BENCH_DIR:-}" ] || trap 'rm -rf "$dir"' EXIT
in="$dir/speech_${MINUTES}min.wav"
if [ ! -f "$in" ]; then
  secs=$((MINUTES * 60)); one=$(soxi -D "$repo/examples/speech.wav")
  reps=$(python3 -c "import math; print(math.ceil($secs / $one))")
  sox "$repo/examples/speech.wav" -r 16000 -c 1 "$in" repeat "$reps" trim 0 "$secs"
fi
median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
timeit() { local t0 t1; t0=$(date +%s.%N); "$@" >/dev/null 2>&1; t1=$(date +%s.%N); echo "$t1 - $t0" | bc -l; }
echo "input: $in ($(soxi -D "$in") s, $(soxi -r "$in") Hz)"
taskset -c 0 "$BUILD/bench/promanim_analysis_bench" --runs "$RUNS" "$in" | sed 's/^/analysis only: /'
cmd=() sox_t=()
for _ in $(seq "$RUNS"); do
  cmd+=("$(timeit taskset -c 0 "$BUILD/src/promanim" "$in" --rig "$repo/rigs/pim.glb" --profile "$repo/profiles/pim.json" -o "$dir/out.glb" --quiet)")
  sox_t+=("$(timeit taskset -c 0 sox "$in" -n stat)")
done
c=$(printf '%s\n' "${cmd[@]}" | median); s=$(printf '%s\n' "${sox_t[@]}" | median)
printf 'whole command median %.3f s, sox stat median %.3f s, ratio %.2f x (target <= 6)\n' "$c" "$s" "$(echo "$c / $s" | bc -l)"
