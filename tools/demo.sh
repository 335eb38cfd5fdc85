#!/usr/bin/env bash
# The main job: install dependencies, build, and run the demonstration.
# (Until the controller lands this prints the PUMA560 model at the paper's start
# configuration; it becomes the paper's task over LCM once it exists.)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
build="${LVI_BUILD_DIR:-$root/build}"

"$here/install-deps.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j "$(nproc)"

"$build/tools/lvi_model/lvi_model" --q 0,0.7853981633974483,-2.6179938779914944,0,0,0
