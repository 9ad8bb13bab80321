#!/usr/bin/env bash
# Installs everything promanim needs to build and test: Debian packages with apt-get and the npm tools
# of the tests (the Khronos glTF-Validator) from the committed package-lock.json.
# Idempotent and non-interactive; when everything is present it only checks, in about a second.
#   scripts/setup.sh              build + test dependencies
#   scripts/setup.sh --build      build dependencies only (enough to run promanim)
#   scripts/setup.sh --build-tests  what configuring and building the test suite needs: the build
#                                 dependencies, node and npm, and npm ci (the build embeds three.js from
#                                 node_modules and finds node when it configures). scripts/test.sh runs
#                                 this first and then the whole set-up in the background while the
#                                 normal build compiles: on a fresh machine installing Blender, Chromium
#                                 and the other test tools takes about a minute, mostly not compiling.
#   scripts/setup.sh --fuzz     also clang-14 and libFuzzer (scripts/fuzz.sh)
#   scripts/setup.sh --bench    also the libraries of the library A/Bs (bench/bench_libraries.sh) and perf
#   scripts/setup.sh --dev-data also Festival and its voices (scripts/make_dev_data.py's accent-truth speech)
set -euo pipefail
cd "$(dirname "$0")/.."

build_packages=(build-essential cmake ninja-build pkg-config libtinygltf-dev libglm-dev libsndfile1-dev libeigen3-dev
                libcli11-dev catch2 nlohmann-json3-dev libsamplerate0-dev libmeshoptimizer-dev nettle-dev
                libmimalloc-dev zlib1g-dev libpocketsphinx-dev pocketsphinx-en-us libespeak-ng-dev)
# libpocketsphinx-dev + pocketsphinx-en-us (its US English models, 40 MB) drive the phonetic and transcript
# lip sync; libespeak-ng-dev gives the transcript's unknown words a pronunciation.
# sox and espeak-ng make test audio, praat is the pitch/intensity oracle, time measures benchmarks,
# pocketsphinx (pocketsphinx_continuous) is bench/bench_phonetic.sh's reference, parallel runs the
# batch recipe test, chromium + nodejs/npm run the validator, the report test and the
# three.js client test, blender + python3-numpy (its glTF importer needs numpy) the Blender import test.
# Blender is the big one: on this machine (chromium already present) 150 packages, 627 MB installed
# (79.5 MB downloaded, the rest was cached), 159 s for `apt-get install blender`, 21 s for python3-numpy.
test_packages=(sox libsox-fmt-all espeak-ng praat time parallel pocketsphinx chromium nodejs npm blender python3-numpy)
fuzz_packages=(clang-14 libclang-rt-14-dev)
# FFTW lost its A/B against LaneFft, jemalloc against mimalloc (docs/performance.md); bench/ still builds
# them in when present, to repeat the comparison.
bench_packages=(libfftw3-dev libjemalloc-dev linux-perf)
# scripts/make_dev_data.py's Festival speech (the only generated speech with accent truth, so the
# prominence cross-validation needs it): Festival and the three voices it uses.
dev_data_packages=(festival festvox-kallpc16k festvox-kdlpc16k festvox-us-slt-hts)

# The test packages the build itself needs (node at configure time, npm for node_modules).
build_test_packages=(nodejs npm)

packages=("${build_packages[@]}")
case "${1:-}" in
  --build) ;;
  --build-tests) packages+=("${build_test_packages[@]}") ;;
  *) packages+=("${test_packages[@]}") ;;
esac
[[ "${1:-}" == "--fuzz" ]] && packages+=("${fuzz_packages[@]}")
[[ "${1:-}" == "--bench" ]] && packages+=("${bench_packages[@]}")
[[ "${1:-}" == "--dev-data" ]] && packages+=("${dev_data_packages[@]}")

missing=()
for p in "${packages[@]}"; do
  # A node that came from elsewhere (nvm, NodeSource) is fine: do not fight it with Debian's.
  if [[ "$p" == nodejs || "$p" == npm ]] && command -v "${p/nodejs/node}" >/dev/null 2>&1; then continue; fi
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo=""
  [[ $(id -u) -eq 0 ]] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

if [[ "${1:-}" != "--build" ]]; then
  # npm ci only when the installed tree is missing or older than the lockfile.
  if [[ ! -f node_modules/.package-lock.json || package-lock.json -nt node_modules/.package-lock.json ]]; then
    echo "setup: npm ci (gltf-validator, playwright-core, three, @pixiv/three-vrm and three-vrm-animation from package-lock.json)"
    npm ci --no-audit --no-fund --loglevel=error >/dev/null
  fi
fi
echo "setup: ok"
