#!/usr/bin/env bash
# Regenerates examples/speech.wav from examples/speech.ssml (eSpeak NG + SoX, both Debian packages:
# espeak-ng, sox). Output: 16 kHz, 16-bit, mono WAV, peak-normalised to -1 dBFS.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf -- "$tmp"' EXIT

espeak-ng -v en-us -s 160 -m -w "$tmp/raw.wav" -f "$here/speech.ssml"
sox -D "$tmp/raw.wav" -r 16000 -b 16 -c 1 "$here/speech.wav" gain -n -1
soxi "$here/speech.wav"
