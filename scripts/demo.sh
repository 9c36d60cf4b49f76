#!/usr/bin/env bash
# The main job on the built-in defaults: installs what is missing, builds, writes the
# printable board and runs `markerservo demo`: synthetic footage, detection, the control law,
# the safety layer and the simulated arm, an annotated video and the report, into out/demo/.
# Extra arguments go to `markerservo demo` (e.g. --scenario combined --lighting evening).
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh" release
bin="$root/build/release/tools/markerservo"
out="$root/out/demo"
mkdir -p "$out"

"$bin" board --png "$out/board.png" --pdf "$out/board.pdf"
"$bin" demo --out "$out" "$@"
echo "demo: everything is in $out (the report: $out/report/report.md)"
