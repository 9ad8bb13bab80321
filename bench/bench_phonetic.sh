#!/usr/bin/env bash
# Phonetic lip sync against pocketsphinx's own run (issue 13): 60 s of 16 kHz mono speech made from
# examples/speech.wav repeated with sox; prints the median wall time of RUNS whole promanim commands
# with --lipsync phonetic (decode, analysis, phone recognition on every core, bake, write), the median
# of RUNS `pocketsphinx_continuous` runs with the settings the phonetic source uses (allphone mode,
# context-independent phones, the en-us phone LM, -remove_silence no), and their ratio (target < 1).
# usage: bench/bench_phonetic.sh   (env: RUNS=5, SECONDS_OF_SPEECH=60, BENCH_DIR=tmp dir, BUILD=build,
#        MODEL=/usr/share/pocketsphinx/model/en-us; needs sox, bc, pocketsphinx, pocketsphinx-en-us)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RUNS="${RUNS:-5}"; SECS="${SECONDS_OF_SPEECH:-60}"; BUILD="${BUILD:-$repo/build}"
MODEL="${MODEL:-/usr/share/pocketsphinx/model/en-us}"
dir="${BENCH_DIR:-$(mktemp -d)}"; mkdir -p "$dir"
[ -n "${BENCH_DIR:-}" ] || trap 'rm -rf "$dir"' EXIT
in="$dir/speech_${SECS}s.wav"
if [ ! -f "$in" ]; then
  one=$(soxi -D "$repo/examples/speech.wav")
  reps=$(python3 -c "import math; print(math.ceil($SECS / $one))")
  # 16 kHz 16-bit mono: the only input pocketsphinx_continuous -infile reads.
  sox "$repo/examples/speech.wav" -r 16000 -c 1 -b 16 "$in" repeat "$reps" trim 0 "$SECS"
fi
median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
timeit() { local t0 t1; t0=$(date +%s.%N); "$@" >/dev/null 2>&1; t1=$(date +%s.%N); echo "$t1 - $t0" | bc -l; }
echo "input: $in ($(soxi -D "$in") s, $(soxi -r "$in") Hz), $(nproc) cores"
ours=() theirs=()
for _ in $(seq "$RUNS"); do
  ours+=("$(timeit "$BUILD/src/promanim" "$in" --rig "$repo/rigs/pim.glb" --profile "$repo/profiles/pim.json" \
            -o "$dir/out.glb" --lipsync phonetic --quiet)")
  theirs+=("$(timeit pocketsphinx_continuous -infile "$in" -hmm "$MODEL/en-us" -allphone "$MODEL/en-us-phone.lm.bin" \
              -allphone_ci yes -beam 1e-20 -pbeam 1e-20 -lw 2.0 -remove_silence no -time yes -logfn /dev/null)")
done
o=$(printf '%s\n' "${ours[@]}" | median); t=$(printf '%s\n' "${theirs[@]}" | median)
printf 'promanim --lipsync phonetic median %.3f s, pocketsphinx_continuous median %.3f s, ratio %.2f (target < 1)\n' \
  "$o" "$t" "$(echo "$o / $t" | bc -l)"
