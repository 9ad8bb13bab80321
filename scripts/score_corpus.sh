#!/usr/bin/env bash
# Runs the analyzer over ../shared/corpus-dev and prints score.py's table (docs/analysis.md).
# usage: scripts/score_corpus.sh [default|paper] [OUT_DIR]
# Uses the [corpus] Catch2 test as the driver (it writes one NAME.json per wav into OUT_DIR).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
preset="${1:-default}"
out="${2:-$(mktemp -d)}"
corpus="$here/../shared/corpus-dev"
[ -f "$corpus/score.py" ] || { echo "no corpus at $corpus" >&2; exit 1; }
cmake --build "$here/build" -j2 --target promanim_tests >/dev/null
mkdir -p "$out"
PROMANIM_CORPUS_OUT="$out" PROMANIM_ANALYSIS_PRESET="$preset" \
  "$here/build/tests/promanim_tests" "dev corpus scores (score.py) and F0 against Praat" >/dev/null || true
python3 "$corpus/score.py" "$out" "$corpus"
echo "candidates in $out (preset: $preset)"
