#!/usr/bin/env bash
# The paper's task over LCM, from a fresh clone: installs what the binaries need
# (tools/install-deps.sh --runtime), configures and builds only the binaries the run uses (no
# tests, benchmarks, fuzzers or Java jar: tools/test.sh builds everything), then runs the
# PUMA560 along the paper's straight line (scenarios/paper.toml) with the MTN QP scheme, in real
# time, through tools/launch.sh, with progress on the terminal and the summary at the end.
#
# Usage: tools/demo.sh [demo options] [launch.sh options...]   e.g. tools/demo.sh --scheme mvn --mode lockstep
#   --no-install      do not run tools/install-deps.sh --runtime (the packages are present)
#   --no-build        do not configure or build: run the binaries already built in the build
#                     directory (any configuration that has the five binaries, e.g. tools/test.sh's)
#   --build-dir DIR   the build directory (default: $LVI_BUILD_DIR, else ./build)
#   -h, --help        this text
# Other arguments go to launch.sh. Environment: LVI_BUILD_DIR, LVI_JOBS (build parallelism,
# default nproc). ctest demo_netns_test runs `tools/demo.sh --no-install --no-build --build-dir
# BUILD` and checks the summary it prints against the paper's bounds.
#
# Networking: with root (directly or through passwordless sudo) every process runs in a
# private network namespace (launch.sh --netns), deleted afterwards. Without root it uses the
# host network with udpm://239.255.76.67:7667?ttl=0 (multicast stays on this host).
# Exit status: launch.sh's (0 = completed cleanly); 2 on bad usage.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
build="${LVI_BUILD_DIR:-$root/build}"
jobs="${LVI_JOBS:-$(nproc)}"
install=1
make=1
launch_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) sed -n '2,21p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --no-install) install=0; shift ;;
    --no-build) make=0; shift ;;
    --build-dir)
      [ $# -ge 2 ] && [ -n "$2" ] || { echo "demo.sh: --build-dir needs a directory (see --help)" >&2; exit 2; }
      build="$2"; shift 2 ;;
    *) launch_args+=("$1"); shift ;;
  esac
done

if [ "$install" -eq 1 ]; then
  echo "demo: installing what the binaries need"
  "$here/install-deps.sh" --runtime
fi
# What launch.sh runs: the three processes, the key maker and lvi_sim (it reads the scenario).
binaries=(lvi_controller lvi_plant lvi_logger lvi_keygen lvi_sim)
if [ "$make" -eq 1 ]; then
  echo "demo: configuring and building the binaries in $build"
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DLVI_BUILD_TESTS=OFF \
    -DLVI_BUILD_BENCH=OFF -DLVI_BUILD_JAVA=OFF -DLVI_BUILD_FUZZ=OFF
  cmake --build "$build" -j "$jobs" --target "${binaries[@]}"
elif [ ! -x "$build/controller/main/lvi_controller" ]; then
  echo "demo.sh: --no-build: no built lvi_controller in '$build' (build it, or drop --no-build)" >&2
  exit 2
fi

args=(--scenario "$root/scenarios/paper.toml" --scheme mtn --mode realtime --build "$build" ${launch_args[@]+"${launch_args[@]}"})
if [ "$(id -u)" -eq 0 ]; then
  echo "demo: running in a private network namespace"
  exec "$here/launch.sh" --netns "${args[@]}"
elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
  echo "demo: running in a private network namespace (through sudo)"
  exec sudo -n --preserve-env=LCM_DEFAULT_URL,LVI_BUILD_DIR "$here/launch.sh" --netns "${args[@]}"
else
  echo "demo: no root: using the host network with ttl=0 (traffic stays on this host)"
  exec "$here/launch.sh" "${args[@]}"
fi
