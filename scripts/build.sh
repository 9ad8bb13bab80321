#!/usr/bin/env bash
# Configures and builds promanim in build/ (Release with debug info). Extra arguments go to cmake.
#   PROMANIM_BUILD_DIR=build-asan scripts/build.sh -DPROMANIM_SANITIZE=ON
#   PROMANIM_BUILD_TARGETS="promanim promanim_tests" scripts/build.sh    only those targets (default: all)
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir="${PROMANIM_BUILD_DIR:-build}"
targets=()
[[ -z "${PROMANIM_BUILD_TARGETS:-}" ]] || targets=(--target ${PROMANIM_BUILD_TARGETS})
# Ninja schedules every target's files in one graph (with Makefiles a target's files waited for the
# targets it links, so a lone big file, e.g. the command line's, left a core idle). A build folder
# configured earlier keeps its generator.
generator=()
if [[ ! -f "$build_dir/CMakeCache.txt" ]] && command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
cmake -S . -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" >/dev/null
cmake --build "$build_dir" -j "$(nproc)" "${targets[@]}"
