#!/usr/bin/env bash
# Installs dependencies, builds lvictl and runs the whole test suite through ctest.
# Exit status is non-zero on any failure. Usage: tools/test.sh [extra ctest args]
#
# Tests labelled "netns" create network namespaces and need root: when this script runs
# as a normal user they are run through sudo.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
build="${LVI_BUILD_DIR:-$root/build}"
jobs="${LVI_JOBS:-$(nproc)}"

"$here/install-deps.sh"

werror=OFF
if [ -n "${CI:-}" ]; then werror=ON; fi   # CI builds are -Werror

echo "test.sh: configuring $build (LVI_WERROR=$werror)"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DLVI_WERROR="$werror"
echo "test.sh: building"
cmake --build "$build" -j "$jobs"

cd "$build"
if [ "$(id -u)" -eq 0 ]; then
  ctest --output-on-failure -j "$jobs" "$@"
else
  ctest --output-on-failure -j "$jobs" -LE netns "$@"
  if ctest -N -L netns | grep -q "Total Tests: [1-9]"; then
    echo "test.sh: running the network-namespace tests through sudo"
    sudo ctest --output-on-failure -L netns "$@"
  fi
fi
