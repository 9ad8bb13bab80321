#!/bin/sh
# Blender as an animator opens promanim's output: animates examples/speech.wav onto the bundled rig
# and onto Godette (VRM 0.x, from ../shared when present), imports each in Debian's Blender headless
# and runs tests/blender_check.py on it (active action on armature and shape keys, motion, frame range).
# The samples it writes (WORK/NAME.blender.json) are what tests/test_threejs.mjs compares three.js with.
#   sh tests/blender_test.sh PROMANIM_EXE SOURCE_DIR WORK
# Exit status: 0 pass, 1 fail, 77 skipped (no blender; CTest SKIP_RETURN_CODE).
set -eu
exe=$1
src=$2
work=$3
# Stale samples from an earlier run must not stand in for this one (the three.js test reads them).
rm -f "$work"/*.blender.json
if ! command -v blender >/dev/null 2>&1; then
  echo "SKIPPED (tool: blender): blender is not installed (scripts/setup.sh installs Debian's blender)"
  exit 77
fi
mkdir -p "$work"
# Blender finds its Python modules through PATH: a pyenv or virtualenv python3 ahead of /usr/bin would
# hide Debian's numpy from it. Debian's blender is in /usr/bin.
clean_path=/usr/bin:/bin
check() {  # NAME BONES
  name=$1
  bones=$2
  out=$(ls "$work/$name".glb "$work/$name".vrm 2>/dev/null | head -1)
  env -u PYTHONPATH -u PYTHONHOME -u VIRTUAL_ENV PATH="$clean_path" \
    blender -b --factory-startup --python-exit-code 1 --python "$src/tests/blender_check.py" -- "$out" \
    --animation promanim --schedule "$work/$name.schedule.json" --bones "$bones" \
    --samples-out "$work/$name.blender.json" >"$work/$name.blender.log" 2>&1 || {
    cat "$work/$name.blender.log"
    echo "FAIL blender check of $out"
    exit 1
  }
  grep '^blender_check' "$work/$name.blender.log"
}

"$exe" "$src/examples/speech.wav" --rig "$src/rigs/pim.glb" --profile "$src/profiles/pim.json" \
  -o "$work/speech.glb" --schedule-out "$work/speech.schedule.json" --quiet
check speech Head,Hand_L,Hand_R,Jaw,Eye_L

godette="$src/../shared/rigs/Godette_vrm_v4.vrm"
if [ -f "$godette" ]; then
  "$exe" "$src/examples/speech.wav" --rig "$godette" --profile "$src/tests/profiles/Godette_vrm_v4.json" \
    -o "$work/godette.vrm" --schedule-out "$work/godette.schedule.json" --quiet
  check godette head_Armature,hand.l_Armature,hand.r_Armature,neck_Armature
else
  echo "note: ../shared/rigs/Godette_vrm_v4.vrm is absent: only the bundled rig was checked"
fi
echo "ok: Blender plays the baked animation"
