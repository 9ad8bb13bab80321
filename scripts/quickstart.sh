#!/usr/bin/env bash
# Quick start, step 1: sets up, builds, and animates the bundled example with the bundled character.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --build
scripts/build.sh
mkdir -p out
build/src/promanim examples/speech.wav --rig rigs/pim.glb --profile profiles/pim.json -o out/speech.glb
echo "The animated character is in $(pwd)/out/speech.glb (open it in Blender or any glTF viewer)."
