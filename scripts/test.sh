#!/usr/bin/env bash
# Quick start, step 2: sets up, builds and runs the whole test suite (CTest + Catch2), first in the
# normal build (build/), then again built with AddressSanitizer + UndefinedBehaviorSanitizer
# (build-asan/), which is what CI runs.
#   PROMANIM_SANITIZE=0 scripts/test.sh   only the normal build (about half the time)
#   PROMANIM_SANITIZE=only scripts/test.sh   only the sanitizer build
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
sanitize="${PROMANIM_SANITIZE:-1}"
if [[ "$sanitize" != only ]]; then
  scripts/build.sh
  ctest --test-dir build --output-on-failure -j "$(nproc)"
fi
if [[ "$sanitize" != 0 ]]; then
  echo "test: the same suite under AddressSanitizer + UBSan (build-asan/)"
  PROMANIM_BUILD_DIR=build-asan scripts/build.sh -DPROMANIM_SANITIZE=ON
  ctest --test-dir build-asan --output-on-failure -j "$(nproc)"
fi
