#!/usr/bin/env bash
# Batch throughput (issue 6): N one-minute files (default 200) made with sox from examples/speech.wav
# (tempo and gain varied per file, repeated and cut to exactly 60 s), animated with `promanim batch`
# at --jobs 1 and --jobs 2. Reports files/s and the speed-up, the peak memory (max RSS of the whole
# batch process, GNU time -v), that both runs wrote identical bytes (cmp), and the time to resume a
# batch whose outputs all exist (up-to-date check with hashes, and --skip-existing).
#   bench/bench_batch.sh [N] [WORK_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-200}
work=${2:-/tmp/promanim-bench-batch}
exe=${PROMANIM:-build/src/promanim}
rig=rigs/pim.glb
profile=profiles/pim.json
command -v sox >/dev/null || { echo "bench_batch: sox is missing (scripts/setup.sh)"; exit 1; }
[[ -x /usr/bin/time ]] || { echo "bench_batch: /usr/bin/time is missing (Debian package time)"; exit 1; }

mkdir -p "$work/audio"
for ((i = 0; i < n; i++)); do
  f=$(printf '%s/audio/ep%03d.wav' "$work" "$i")
  [[ -f $f ]] && continue
  tempo=$(awk -v i="$i" 'BEGIN { printf "%.3f", 0.94 + (i % 13) * 0.01 }')
  gain=$(awk -v i="$i" 'BEGIN { printf "%.1f", -((i * 7) % 6) }')
  sox examples/speech.wav "$f" tempo "$tempo" gain "$gain" repeat 1 trim 0 60
done
audio=("$work"/audio/ep*.wav)
audio=("${audio[@]:0:$n}")
echo "bench_batch: ${#audio[@]} files of $(soxi -D "${audio[0]}") s, $(nproc) CPUs, $exe"

run() {  # run LABEL OUT_DIR ARGS... ; prints wall seconds, files/s and max RSS
  local label=$1 out=$2
  shift 2
  /usr/bin/time -v -o "$work/$label.time" "$exe" batch "${audio[@]}" --rig "$rig" --profile "$profile" -o "$out" \
    --quiet "$@"
  local wall rss
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ { n = split($2, p, ":"); s = 0; for (i = 1; i <= n; i++) s = s * 60 + p[i]; print s }' "$work/$label.time")
  rss=$(awk -F': ' '/Maximum resident set size/ { print $2 }' "$work/$label.time")
  printf '%-22s %8.2f s  %7.3f files/s  max RSS %6.1f MiB\n' "$label" "$wall" \
    "$(awk -v n="${#audio[@]}" -v w="$wall" 'BEGIN { print n / w }')" "$(awk -v k="$rss" 'BEGIN { print k / 1024 }')"
  echo "$wall" > "$work/$label.wall"
}

rm -rf "$work/out1" "$work/out2"
run "jobs 1" "$work/out1" --jobs 1
run "jobs 2" "$work/out2" --jobs 2
awk -v a="$(cat "$work/jobs 1.wall")" -v b="$(cat "$work/jobs 2.wall")" 'BEGIN { printf "speed-up --jobs 2 / --jobs 1: %.2fx\n", a / b }'
same=0
for f in "$work"/out1/*.glb; do cmp -s "$f" "$work/out2/$(basename "$f")" && same=$((same + 1)); done
echo "identical outputs: $same of ${#audio[@]}"
run "resume (up to date)" "$work/out2" --jobs 2
run "resume --skip-existing" "$work/out2" --jobs 2 --skip-existing
