#!/usr/bin/env bash
# End-to-end benchmark: bakes 1 min and 60 min of speech with the whole promanim command and
# prints input duration, median wall time, realtime factor and peak RSS.
#
# Usage: bench/run_benchmarks.sh [--generate-only]
#
# Environment (all optional):
#   PROMANIM   promanim binary              (default: build/src/promanim)
#   RIG        rig passed to --rig          (default: rigs/pim.glb)
#   PROFILE    profile passed to --profile  (default: profiles/pim.json)
#   RUNS       runs per input; the median is reported (default: 3)
#   MINUTES    input lengths in minutes     (default: "1 60")
#   RATE       sample rate of the generated inputs in Hz (default: 44100, like a typical
#              recording, so the resampler is part of what is measured)
#   BENCH_DIR  where to put the generated audio and outputs (default: a fresh mktemp -d folder,
#              removed at exit; a given BENCH_DIR is kept, and inputs already in it are reused)
#
# Needs: espeak-ng, sox (with soxi), GNU time at /usr/bin/time (Debian packages espeak-ng, sox,
# time). The 60 min input at 44.1 kHz is about 320 MB.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PROMANIM="${PROMANIM:-$repo/build/src/promanim}"
RIG="${RIG:-$repo/rigs/pim.glb}"
PROFILE="${PROFILE:-$repo/profiles/pim.json}"
RUNS="${RUNS:-3}"
MINUTES="${MINUTES:-1 60}"
RATE="${RATE:-44100}"
GNU_TIME=/usr/bin/time

generate_only=0
case "${1:-}" in
  --generate-only) generate_only=1 ;;
  "") ;;
  -h|--help) sed -n '2,19p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
  *) echo "unknown argument: $1 (try --help)" >&2; exit 2 ;;
esac

die() { echo "run_benchmarks: $*" >&2; exit 1; }

for tool in espeak-ng sox soxi; do
  command -v "$tool" >/dev/null || die "$tool not found; install it: sudo apt-get install -y espeak-ng sox"
done
[[ "$RUNS" =~ ^[1-9][0-9]*$ ]] || die "RUNS must be a positive integer, got '$RUNS'"
[[ "$RATE" =~ ^[0-9]+$ ]] || die "RATE must be a sample rate in Hz, got '$RATE'"
for m in $MINUTES; do
  [[ "$m" =~ ^[1-9][0-9]*$ ]] || die "MINUTES must list whole minutes, got '$m'"
done
if (( ! generate_only )); then
  [[ -x "$GNU_TIME" ]] || die "$GNU_TIME not found; install GNU time: sudo apt-get install -y time"
  [[ -x "$PROMANIM" ]] || die "promanim binary '$PROMANIM' not found or not executable; build it (cmake --build build) or set PROMANIM"
  [[ -f "$RIG" ]] || die "rig '$RIG' not found; set RIG"
  [[ -f "$PROFILE" ]] || die "profile '$PROFILE' not found; set PROFILE"
fi

if [[ -n "${BENCH_DIR:-}" ]]; then
  work="$BENCH_DIR"
  mkdir -p -- "$work"
else
  work="$(mktemp -d "${TMPDIR:-/tmp}/promanim-bench.XXXXXX")"
  trap 'rm -rf -- "$work"' EXIT
fi

# ---- Inputs ----------------------------------------------------------------------------------
# One minute of speech: the example monologue (51.6 s) spoken twice, cut to exactly 60 s. Longer
# inputs repeat that minute, so every input has the same speech density.
one_min="$work/speech_1min.wav"
if [[ ! -s "$one_min" ]]; then
  echo "generating 1 min of speech at $RATE Hz in $work" >&2
  espeak-ng -v en-us -s 160 -m -w "$work/raw.wav" -f "$repo/examples/speech.ssml"
  sox -D "$work/raw.wav" "$work/raw.wav" -r "$RATE" -b 16 -c 1 "$one_min" trim 0 60 gain -n -1
  rm -f -- "$work/raw.wav"
fi

inputs=()
for m in $MINUTES; do
  f="$work/speech_${m}min.wav"
  if [[ ! -s "$f" ]]; then
    echo "generating $m min of speech" >&2
    sox -D "$one_min" "$f" repeat $((m - 1))
  fi
  inputs+=("$f")
done

if (( generate_only )); then
  printf '%-28s %10s %8s %10s\n' "input" "seconds" "rate Hz" "MB"
  for f in "${inputs[@]}"; do
    printf '%-28s %10.1f %8s %10.1f\n' "$(basename "$f")" "$(soxi -D "$f")" "$(soxi -r "$f")" \
      "$(awk -v b="$(stat -c %s "$f")" 'BEGIN { print b / 1e6 }')"
  done
  [[ -n "${BENCH_DIR:-}" ]] && echo "inputs kept in $work" >&2
  exit 0
fi

# ---- Runs ------------------------------------------------------------------------------------
# "Elapsed (wall clock) time (h:mm:ss or m:ss): 1:02.34" -> seconds
wall_seconds() {
  awk -F': ' '/Elapsed \(wall clock\)/ {
      n = split($2, p, ":"); s = 0
      for (i = 1; i <= n; i++) s = s * 60 + p[i]
      print s }' "$1"
}
peak_rss_mb() { awk -F': ' '/Maximum resident set size/ { printf "%.1f\n", $2 / 1024 }' "$1"; }
median() { sort -g | awk '{ v[NR] = $1 } END { if (NR % 2) print v[(NR + 1) / 2]; else print (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

rows=()
for f in "${inputs[@]}"; do
  dur="$(soxi -D "$f")"
  walls=() rss=()
  for ((r = 1; r <= RUNS; r++)); do
    out="$work/out.glb"
    log="$work/time.txt"
    if ! "$GNU_TIME" -v -o "$log" "$PROMANIM" "$f" --rig "$RIG" --profile "$PROFILE" -o "$out" --quiet \
        2>"$work/stderr.txt"; then
      cat "$work/stderr.txt" >&2
      die "promanim failed on $(basename "$f") (run $r); command: $PROMANIM $f --rig $RIG --profile $PROFILE -o $out --quiet"
    fi
    walls+=("$(wall_seconds "$log")")
    rss+=("$(peak_rss_mb "$log")")
    echo "  $(basename "$f") run $r/$RUNS: ${walls[-1]} s wall, ${rss[-1]} MB peak RSS" >&2
  done
  w="$(printf '%s\n' "${walls[@]}" | median)"
  m="$(printf '%s\n' "${rss[@]}" | median)"
  rows+=("$(awk -v d="$dur" -v w="$w" -v m="$m" 'BEGIN {
      rtf = (w > 0) ? d / w : 0
      printf "%10.1f  %12.2f  %14.1f  %12.1f", d, w, rtf, m }')")
done

echo
echo "promanim benchmark: $RUNS run(s) per input, medians; $(nproc) CPU(s), $(uname -m)"
printf '%10s  %12s  %14s  %12s\n' "audio s" "wall s" "realtime x" "peak RSS MB"
printf '%s\n' "${rows[@]}"
