#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (AddressSanitizer and coverage in the whole library)
# and runs the detector's for a while. Usage: scripts/fuzz.sh [SECONDS]   (default 60)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-60}
command -v clang++ >/dev/null || { echo "fuzz: needs clang++ (apt-get install clang libclang-rt-14-dev)" >&2; exit 1; }
build="$root/build/fuzz"
if [[ ! -f "$build/build.ninja" ]]; then
  CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DMARKERSERVO_FUZZ=ON -DMARKERSERVO_WERROR=OFF -DMARKERSERVO_BUILD_TESTS=OFF \
    -DMARKERSERVO_BUILD_BENCH=OFF \
    -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined,fuzzer-no-link -fno-omit-frame-pointer"
fi
cmake --build "$build" --target fuzz_detector -j "$(nproc)"
mkdir -p "$build/corpus"
"$build/fuzz/fuzz_detector" -max_total_time="$seconds" -max_len=4096 "$build/corpus"
