#!/usr/bin/env bash
# Configures and builds promanim in build/ (Release with debug info). Extra arguments go to cmake.
#   PROMANIM_BUILD_DIR=build-asan scripts/build.sh -DPROMANIM_SANITIZE=ON
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir="${PROMANIM_BUILD_DIR:-build}"
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" >/dev/null
cmake --build "$build_dir" -j "$(nproc)"
