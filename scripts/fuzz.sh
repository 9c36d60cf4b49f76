#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (AddressSanitizer and coverage in the whole library)
# and runs one for a while. Usage: scripts/fuzz.sh [SECONDS [TARGET]]   (default 60 fuzz_detector;
# the others: fuzz_spnav_protocol, fuzz_spnav_server, fuzz_twist_datagram, fuzz_config,
# fuzz_melfa_packet)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-60}
target=${2:-fuzz_detector}
command -v clang++ >/dev/null || { echo "fuzz: needs clang++ (apt-get install clang libclang-rt-14-dev)" >&2; exit 1; }
build="${MARKERSERVO_FUZZ_BUILD:-$root/build/fuzz}"   # the build folder, overridable
if [[ ! -f "$build/build.ninja" ]]; then
  CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DMARKERSERVO_FUZZ=ON -DMARKERSERVO_WERROR=OFF -DMARKERSERVO_BUILD_TESTS=OFF \
    -DMARKERSERVO_BUILD_BENCH=OFF \
    -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined,fuzzer-no-link -fno-omit-frame-pointer"
fi
cmake --build "$build" --target "$target" -j "$(nproc)"
corpus="$build/corpus"
[[ $target == fuzz_detector ]] || corpus="$build/corpus-$target"
mkdir -p "$corpus"
"$build/fuzz/$target" -max_total_time="$seconds" -max_len=4096 "$corpus"
