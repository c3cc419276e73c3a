#!/usr/bin/env bash
# Set-up, build and run for SLGP Explorer on Debian 12.
#   ./setup.sh          install missing packages, build, start the explorer
#   ./setup.sh test     install missing packages, build, run the whole test suite
#   ./setup.sh build    install missing packages and build only
# Environment: BUILD_DIR (default build), SLGP_JOBS (default: number of cores).
set -euo pipefail

cd "$(dirname "$0")"
mode="${1:-run}"
build_dir="${BUILD_DIR:-build}"
jobs="${SLGP_JOBS:-$(nproc)}"

# Debian packages the build and the tests need (see docs/DEPENDENCIES.md).
packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libfmt-dev libcli11-dev nlohmann-json3-dev libxxhash-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 libncurses-dev tmux libegl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri libstb-dev zlib1g-dev
  libgif-dev
  pybind11-dev python3-dev python3-numpy python3-pytest
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=()
  if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
# The explorer needs the program alone, the tests the program and the test
# executables (target slgp_tests); `./setup.sh build` builds everything,
# the benchmarks too.
if [[ "$mode" == run ]]; then
  cmake --build "$build_dir" -j "$jobs" --target slgp slgp_python
elif [[ "$mode" == test ]]; then
  cmake --build "$build_dir" -j "$jobs" --target slgp_tests
else
  cmake --build "$build_dir" -j "$jobs"
fi

case "$mode" in
  run) exec "$build_dir/app/slgp" "${@:2}" ;;
  test) ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" ;;
  build) ;;
  *) echo "usage: ./setup.sh [run|test|build]" >&2; exit 2 ;;
esac
