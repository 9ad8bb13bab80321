#!/usr/bin/env bash
# Prints the motion figures (issue 12's "done when") for every humanoid: the bundled character and the
# humanoids in ../shared/rigs, each with its init-profile defaults and examples/speech.wav. The figures
# come from world joint positions of the output (build/tests/promanim-motion-figures, the same code the
# [rigmap] motion test asserts on).
#   scripts/motion_figures.sh [BUILD_DIR] [--apexes]   default build/; --apexes lists every head gesture
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
extra=()
[[ "${2:-}" == "--apexes" ]] && extra=(--apexes)
promanim="$build/src/promanim"
figures="$build/tests/promanim-motion-figures"
for tool in "$promanim" "$figures"; do
  [[ -x "$tool" ]] || { echo "motion_figures: $tool missing; build first (cmake --build $build)" >&2; exit 2; }
done
rigs=(rigs/pim.glb)
for r in RobotExpressive.glb RobotExpressive_meshopt.glb Godette_vrm_v4.vrm VALID_Asian_M_1_Casual.glb; do
  [[ -f ../shared/rigs/$r ]] && rigs+=("../shared/rigs/$r")
done
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
for rig in "${rigs[@]}"; do
  name=$(basename "${rig%.*}")
  "$promanim" init-profile --rig "$rig" -o "$dir/$name.json" 2>/dev/null
  "$promanim" examples/speech.wav --rig "$rig" --profile "$dir/$name.json" -o "$dir/$name.glb" \
    --tags-out "$dir/$name.tags.json" --schedule-out "$dir/$name.schedule.json" --quiet
  "$figures" "$dir/$name.glb" "$dir/$name.tags.json" "$dir/$name.schedule.json" "$name" "${extra[@]}"
done
