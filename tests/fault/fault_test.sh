#!/usr/bin/env bash
# ctest wrapper: fault_test.sh FAULT BUILD_DIR [fault_run.sh options]. Runs the fault in its own
# network namespace (tools/fault/fault_run.sh) and asserts on the outputs (check_fault.py).
# Exit 77 (skipped) without root.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
fault="$1"; build="$2"; shift 2
if [ "$(id -u)" -ne 0 ]; then echo "fault_test.sh: needs root (network namespaces); skipped"; exit 77; fi
out="$build/fault/$fault${LVI_FAULT_SUFFIX:-}"
"$root/tools/fault/fault_run.sh" --fault "$fault" --out "$out" --build "$build" "$@" || exit 1
python3 "$here/check_fault.py" "$fault" "$out"
