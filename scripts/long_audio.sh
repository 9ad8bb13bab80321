#!/usr/bin/env bash
# Measures promanim on very long audio: peak memory (max RSS) and time for HOURS of 16 kHz audio.
#   scripts/long_audio.sh [HOURS] [BUILD_DIR]      default 1 hour, build/
# The audio is a sparse WAV (a header then a hole: silence that costs no disk and no time to make),
# so the run measures promanim, not the disk. The default cap is 12 h (longer runs pass
# --max-audio-seconds, which this script always does). Too slow for the test suite; the suite checks
# instead that a 13-hour file is refused at once by the default cap.
set -euo pipefail
cd "$(dirname "$0")/.."
hours="${1:-1}"
build="${2:-build}"
command -v /usr/bin/time >/dev/null || { echo "long_audio: /usr/bin/time missing (apt-get install time)"; exit 2; }
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
python3 - "$dir/long.wav" "$hours" <<'PY'
import struct, sys
path, hours = sys.argv[1], float(sys.argv[2])
data = int(hours * 3600 * 16000) * 2
with open(path, "wb") as f:
    f.write(b"RIFF" + struct.pack("<I", 36 + data) + b"WAVEfmt " +
            struct.pack("<IHHIIHH", 16, 1, 1, 16000, 32000, 2, 16) + b"data" + struct.pack("<I", data))
    f.truncate(44 + data)
PY
seconds=$(python3 -c "print(int($hours * 3600) + 1)")
/usr/bin/time -f "long_audio: ${hours} h of audio: %e s wall, %M KiB max RSS, exit %x" \
  "$build/src/promanim" "$dir/long.wav" --rig rigs/pim.glb --profile profiles/pim.json -o "$dir/out.glb" \
  --max-audio-seconds "$seconds" --quiet
