#!/usr/bin/env bash
# Quick start, step 2: sets up, builds and runs the whole test suite (CTest + Catch2).
#   PROMANIM_SANITIZE=1 scripts/test.sh   runs it under AddressSanitizer + UBSan in build-asan/
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
if [[ "${PROMANIM_SANITIZE:-0}" == 1 ]]; then
  export PROMANIM_BUILD_DIR=build-asan
  scripts/build.sh -DPROMANIM_SANITIZE=ON
else
  scripts/build.sh
fi
ctest --test-dir "${PROMANIM_BUILD_DIR:-build}" --output-on-failure -j "$(nproc)"
