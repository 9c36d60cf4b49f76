#!/usr/bin/env bash
# The test command: installs what is missing, builds, and runs the whole test suite.
# Usage: scripts/test.sh             the suite on the release build (and the package check)
#        scripts/test.sh --sanitize  the suite under AddressSanitizer + UndefinedBehaviorSanitizer
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
kind=release
[[ ${1:-} == --sanitize ]] && kind=sanitize

"$root/scripts/setup.sh" "$kind"
cd "$root/build/$kind"
if [[ $kind == sanitize ]]; then
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  export LSAN_OPTIONS=suppressions=$root/tests/lsan.supp:print_suppressions=0
  ctest -j "$(nproc)" --output-on-failure --label-exclude package
else
  ctest -j "$(nproc)" --output-on-failure
fi
