#!/usr/bin/env bash
# Builds the libFuzzer targets (clang-14, ASan + UBSan) in build-fuzz/ and runs each for a given time.
#   scripts/fuzz.sh [SECONDS] [TARGET...]     default: 60 s each, all targets, one after the other
#   scripts/fuzz.sh 600 decode_audio read_rig  (targets: decode_audio, read_rig, parse_profile, read_schedule)
# The seed corpus (fuzz/corpus/<name>, read only) is combined with a working corpus in
# build-fuzz/corpus/<name>, which grows across runs; crashes land in build-fuzz/crashes/<name>/.
# Each run is one process on one core (libFuzzer's default without -jobs/-fork), polite on a shared
# machine; run two targets at once with two invocations. Needs: apt-get install clang-14 libclang-rt-14-dev.
# The log of each run ends with libFuzzer's final "#N DONE cov: C ft: F" line: executions, edges
# and features reached.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
targets=("$@")
((${#targets[@]})) || targets=(decode_audio read_rig parse_profile read_schedule)

command -v clang++-14 >/dev/null || { echo "fuzz: clang++-14 missing (apt-get install clang-14 libclang-rt-14-dev)"; exit 2; }
build=build-fuzz
if [[ ! -f $build/CMakeCache.txt ]]; then
  CC=clang-14 CXX=clang++-14 cmake -S fuzz -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
fi
cmake --build "$build" -j"${PROMANIM_JOBS:-2}" --target "${targets[@]/#/fuzz_}" >/dev/null

declare -A dict=([decode_audio]=audio [read_rig]=rig [parse_profile]=profile [read_schedule]=schedule)
status=0
for t in "${targets[@]}"; do
  seed="fuzz/corpus/${dict[$t]}"
  work="$build/corpus/$t"
  crashes="$build/crashes/$t"
  mkdir -p "$work" "$crashes"
  log="$build/fuzz_$t.log"
  echo "fuzz: $t for ${seconds} s (log $log)"
  # -rss_limit_mb: a parser that trusts a size field shows up as an out-of-memory crash.
  # -timeout: a single input taking more than 10 s is a hang.
  if ! ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      "$build/fuzz_$t" "$work" "$seed" -dict="fuzz/${dict[$t]}.dict" -max_total_time="$seconds" \
      -timeout=10 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
      -artifact_prefix="$crashes/" >"$log" 2>&1; then
    echo "fuzz: $t FOUND A PROBLEM; inputs in $crashes/, see $log"
    status=1
  fi
  grep -E '^#[0-9]+[[:space:]]+(DONE|pulse)' "$log" | tail -1 || true
done
exit $status
