#!/usr/bin/env bash
# Quick start, step 2: sets up, builds and runs the whole test suite (CTest + Catch2). Every test runs
# once, in the build where it means something:
#   - the Catch2 suite under AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/), which is what
#     CI runs;
#   - in the normal build (build/): the real clients (Blender, three.js and three-vrm in Chromium, the
#     review pages), which test the files and not promanim's memory, and the [normal-build] cases, which
#     measure the normal build itself (its allocator, its memory over 10 hours of audio). build/ builds
#     only promanim and their runner (tests/test_normal_build.cpp), and they run in the background while
#     the sanitizer build compiles.
#   PROMANIM_SANITIZE=0 scripts/test.sh      the whole suite in the normal build only (no sanitizer build)
#   PROMANIM_SANITIZE=only scripts/test.sh   only the sanitizer build and its suite
#
# Skips are reported, never hidden: a test whose tool is missing reports "SKIPPED (tool: NAME)" and
# CTest shows it as skipped. setup.sh installs every tool the suite uses, so here a tool skip is a
# failure naming the tool. Missing ../shared data (a user's clone) and conditions of the machine
# (not root, no transparent huge pages) stay visible skips and are listed at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
sanitize="${PROMANIM_SANITIZE:-1}"

# What the builds need first, in the foreground: the build packages, and node, npm and node_modules
# (the build embeds three.js from node_modules and finds node when it configures). The test tools
# (Blender, Chromium, sox, praat, ...: most of a fresh machine's set-up) install in the background
# while the builds compile; each test run first waits for them (setup_finished).
scripts/setup.sh --build-tests
setup_log=$(mktemp -t promanim-setup.XXXXXX)
setup_status=$(mktemp -t promanim-setup-status.XXXXXX)  # the background set-up's exit status, once it ends
(
  status=0
  scripts/setup.sh >"$setup_log" 2>&1 || status=$?
  echo "$status" >"$setup_status"
) &
# Waits for the background set-up (from any subshell, unlike `wait`) and succeeds if it did.
setup_finished() {
  while [[ ! -s "$setup_status" ]]; do sleep 1; done
  [[ "$(cat "$setup_status")" == 0 ]]
}
# Waits for it, prints its output and stops the test command if it failed.
report_setup() {
  local ok=1
  setup_finished || ok=0
  cat "$setup_log"
  if ((!ok)); then
    echo "test: FAILED: scripts/setup.sh (the test tools) exited with $(cat "$setup_status")" >&2
    exit 1
  fi
}
trap 'rm -f "$setup_log" "$setup_status"' EXIT

# Runs ctest in a build folder (extra arguments go to ctest), then fails if any test skipped for a
# missing tool.
run_suite() {
  local build_dir="$1"
  shift
  local status=0
  ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)" "$@" || status=$?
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

case "$sanitize" in
  0)
    scripts/build.sh
    report_setup
    run_suite build
    ;;
  only)
    PROMANIM_BUILD_DIR=build-asan scripts/build.sh -DPROMANIM_SANITIZE=ON
    report_setup
    run_suite build-asan
    ;;
  *)
    # build/ builds only what its tests use: promanim (the clients run it) and the small
    # [normal-build] runner; the Catch2 suite is compiled in the sanitizer build only. In build/,
    # `cmake --build build` (scripts/build.sh) still builds everything, and plain `ctest` runs all.
    PROMANIM_BUILD_TARGETS="promanim promanim_normal_build_tests" scripts/build.sh
    # The normal build's part (clients, [normal-build]) in the background, once the test tools are
    # installed, while the sanitizer build compiles: the client tests spend much of their time
    # starting Blender and Chromium, and the two together keep both cores busy. Its output is printed
    # when it ends.
    normal_log="build/Testing/normal-pass.log"
    mkdir -p build/Testing
    echo "test: the normal build's client and [normal-build] tests in the background ($normal_log)"
    (
      if ! setup_finished; then echo "test: not run: scripts/setup.sh failed"; exit 1; fi
      run_suite build -L 'clients|normal_build'
    ) >"$normal_log" 2>&1 &
    normal_pid=$!
    trap 'kill "$normal_pid" 2>/dev/null || true; rm -f "$setup_log" "$setup_status"' EXIT
    echo "test: the Catch2 suite under AddressSanitizer + UBSan (build-asan/)"
    asan_status=0
    { PROMANIM_BUILD_DIR=build-asan scripts/build.sh -DPROMANIM_SANITIZE=ON && report_setup && run_suite build-asan; } ||
      asan_status=$?
    normal_status=0
    wait "$normal_pid" || normal_status=$?
    trap 'rm -f "$setup_log" "$setup_status"' EXIT
    echo "test: the normal build's client and [normal-build] tests:"
    cat "$normal_log"
    if ((asan_status != 0 || normal_status != 0)); then
      echo "test: FAILED (sanitizer suite: exit $asan_status, normal build's tests: exit $normal_status)" >&2
      exit 1
    fi
    ;;
esac
