#!/usr/bin/env bash
# Installs what markerservo needs on Debian 12 when it is missing, then configures and builds.
# Usage: scripts/setup.sh [release|sanitize]   (default: release)
# Quick when everything is in place: it checks the packages and rebuilds only what changed.
# MARKERSERVO_TEST_PACKAGES=1 (scripts/test.sh sets it) also installs test_packages below, the
# tests' data: not needed to build, run the demo or use the program.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
kind=${1:-release}

packages=(
  g++ cmake ninja-build pkg-config
  libopencv-dev libeigen3-dev libyaml-cpp-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  libcairo2-dev libpng-dev libspnav-dev libevdev-dev cyclonedds-dev cyclonedds-tools
  libgtest-dev libgmock-dev libbenchmark-dev
  libopencv-contrib-dev libapriltag-dev
  gstreamer1.0-plugins-base
  xvfb xauth clang-format
)
# The tests' data only: real AprilTag images with their ground truth (75 MB), for
# tests/detect/test_apriltag_real_images.cpp.
test_packages=(visp-images-data)
if [[ ${MARKERSERVO_TEST_PACKAGES:-0} == 1 ]]; then
  packages+=("${test_packages[@]}")
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if ((${#missing[@]})); then
  echo "setup: installing ${#missing[@]} Debian packages: ${missing[*]}"
  sudo=""
  if [[ $(id -u) -ne 0 ]]; then
    command -v sudo >/dev/null || { echo "setup: need root or sudo to install packages" >&2; exit 1; }
    sudo=sudo
  fi
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

build="$root/build/$kind"
case "$kind" in
  release) flags=(-DCMAKE_BUILD_TYPE=Release) ;;
  sanitize) flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DMARKERSERVO_SANITIZE=ON) ;;
  *) echo "setup: unknown build kind '$kind' (release or sanitize)" >&2; exit 2 ;;
esac
# A developer's ccache, when there is one, makes rebuilds of other checkouts quick. It caches
# sources compiled with the precompiled headers (cmake/Pch.cmake) only when told to trust them.
if command -v ccache >/dev/null; then
  flags+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_SLOPPINESS=${CCACHE_SLOPPINESS:-pch_defines,time_macros,include_file_mtime,include_file_ctime}
fi
if [[ ! -f "$build/build.ninja" ]]; then
  cmake -S "$root" -B "$build" -G Ninja "${flags[@]}"
fi
cmake --build "$build" -j "$(nproc)"
