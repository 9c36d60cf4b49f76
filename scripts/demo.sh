#!/usr/bin/env bash
# The main job on the built-in defaults: installs what is missing, builds, renders synthetic
# footage with ground truth and the printable board into out/demo/.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh" release
bin="$root/build/release/tools/markerservo"
out="$root/out/demo"
mkdir -p "$out"

"$bin" board --png "$out/board.png" --pdf "$out/board.pdf"
"$bin" synth --scenario axes --lighting afternoon --output "$out/synth.avi" \
  --truth "$out/truth.csv"
echo "demo: everything is in $out"
