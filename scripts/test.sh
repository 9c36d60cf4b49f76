#!/usr/bin/env bash
# The test command: installs what is missing, builds, and runs the whole test suite.
# Usage: scripts/test.sh            the whole suite, built with AddressSanitizer and
#                                   UndefinedBehaviorSanitizer (build/sanitize); what CI runs
#        scripts/test.sh --release  the same suite on the release build (build/release), the
#                                   one demo.sh uses: quicker to run, no sanitizer checks
# Options after these go to ctest, e.g. scripts/test.sh -R SafetyFilter or -L slow.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
kind=sanitize
if [[ ${1:-} == --release ]]; then
  kind=release
  shift
elif [[ ${1:-} == --sanitize ]]; then
  shift  # the default; kept so that older instructions still work
fi

# The tests' data packages too (setup.sh's test_packages), which the demo does without.
MARKERSERVO_TEST_PACKAGES=1 "$root/scripts/setup.sh" "$kind"
cd "$root/build/$kind"
if [[ $kind == sanitize ]]; then
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  export LSAN_OPTIONS=suppressions=$root/tests/lsan.supp:print_suppressions=0
fi
ctest -j "$(nproc)" --output-on-failure "$@"
