#!/usr/bin/env bash
# Installs the built project into a scratch prefix and builds and runs a consumer against it.
# Usage: check_install.sh BUILD_DIR SOURCE_DIR [SANITIZE]   SANITIZE=ON: the installed library
# is instrumented, so the consumer is built and linked with the same sanitizers.
set -euo pipefail
build=$1
source_dir=$2
flags=()
if [[ ${3:-OFF} == ON ]]; then
  san="-fsanitize=address,undefined -fno-omit-frame-pointer"
  flags=(-DCMAKE_CXX_FLAGS="$san" -DCMAKE_EXE_LINKER_FLAGS="$san")
fi
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
cmake --install "$build" --prefix "$scratch/prefix" >/dev/null
cmake -S "$source_dir/tests/package/consumer" -B "$scratch/consumer" -G Ninja \
  -DCMAKE_PREFIX_PATH="$scratch/prefix" -DCMAKE_BUILD_TYPE=Release "${flags[@]}" >/dev/null
cmake --build "$scratch/consumer" >/dev/null
# The consumer links markerservo::core only: no library of a higher layer on its link line.
if grep -qE 'libmarkerservo_(sinks|sim|report|view)' "$scratch/consumer/build.ninja"; then
  echo "check_install: the consumer of markerservo::core links a higher layer" >&2
  exit 1
fi
"$scratch/consumer/consumer"
test -x "$scratch/prefix/bin/markerservo"
test -f "$scratch/prefix/share/markerservo/default.yaml"
