#!/usr/bin/env bash
# The main job on the built-in defaults: installs what is missing, builds, writes the
# printable board, renders synthetic footage with ground truth, detects the board in it and
# writes the evaluation report, all into out/demo/.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh" release
bin="$root/build/release/tools/markerservo"
out="$root/out/demo"
mkdir -p "$out"

"$bin" board --png "$out/board.png" --pdf "$out/board.pdf"
"$bin" synth --scenario axes --lighting afternoon --output "$out/synth.avi" \
  --truth "$out/truth.csv"
"$bin" eval --input "$out/synth.avi" --truth "$out/truth.csv" --report "$out/report" \
  --json "$out/report/eval.json" --title "demo: axes under afternoon light"
echo "demo: everything is in $out (the report: $out/report/report.md)"
