#!/usr/bin/env bash
# Quick start, step 2: sets up, builds and runs the whole test suite (CTest + Catch2), first in the
# normal build (build/), then again built with AddressSanitizer + UndefinedBehaviorSanitizer
# (build-asan/), which is what CI runs.
#   PROMANIM_SANITIZE=0 scripts/test.sh   only the normal build (about half the time)
#   PROMANIM_SANITIZE=only scripts/test.sh   only the sanitizer build
#
# Skips are reported, never hidden: a test whose tool is missing reports "SKIPPED (tool: NAME)" and
# CTest shows it as skipped. setup.sh installs every tool the suite uses, so here a tool skip is a
# failure naming the tool. Missing ../shared data (a user's clone) and conditions of the machine
# (not root, a sanitizer build) stay visible skips and are listed at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
sanitize="${PROMANIM_SANITIZE:-1}"

# Everything first, in the foreground: the build embeds three.js from node_modules (npm ci, here) when
# it configures, so the test tools cannot install behind the first build.
scripts/setup.sh

# Runs ctest in a build folder, then fails if any test skipped for a missing tool.
run_suite() {
  local build_dir="$1"
  local status=0
  ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)" || status=$?
  local log="$build_dir/Testing/Temporary/LastTest.log"
  if [[ -f "$log" ]]; then
    local tools others
    tools=$(grep -o 'SKIPPED (tool: [^)]*)' "$log" | sed 's/SKIPPED (tool: //; s/)$//' | sort -u | tr '\n' ' ' || true)
    others=$(grep -o 'SKIPPED ([a-z]*: [^)]*).*\[.*\]' "$log" | grep -v '^SKIPPED (tool:' | sort -u || true)
    if [[ -n "$others" ]]; then
      echo "test: skipped for data or environment (allowed):"
      echo "$others" | sed 's/^/  /'
    fi
    if [[ -n "$tools" ]]; then
      echo "test: FAILED: tests skipped because these tools are missing: $tools(scripts/setup.sh installs them)" >&2
      return 1
    fi
  fi
  return "$status"
}

if [[ "$sanitize" != only ]]; then
  scripts/build.sh
  run_suite build
fi
if [[ "$sanitize" != 0 ]]; then
  echo "test: the same suite under AddressSanitizer + UBSan (build-asan/)"
  PROMANIM_BUILD_DIR=build-asan scripts/build.sh -DPROMANIM_SANITIZE=ON
  run_suite build-asan
fi
