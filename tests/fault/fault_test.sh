#!/usr/bin/env bash
# ctest wrapper: fault_test.sh FAULT BUILD_DIR [fault_run.sh options]. Runs the fault in its own
# network namespace (tools/fault/fault_run.sh) and asserts on the outputs (check_fault.py).
# Exit 77 (skipped) without root.
#
# A real-time run on a shared machine can be stalled by the host: when the checks fail and the
# controller's own summary shows a wake-up later than the plant's watchdog timeout (the host did
# not run it for longer than the plant waits), the run measured a host stall, not the fault
# under test. Then, and only then, it is run once more; both outcomes are printed.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
fault="$1"; build="$2"; shift 2
if [ "$(id -u)" -ne 0 ]; then echo "fault_test.sh: needs root (network namespaces); skipped"; exit 77; fi
out="$build/fault/$fault${LVI_FAULT_SUFFIX:-}"
WATCHDOG_US=20000
run_once() {
  "$root/tools/fault/fault_run.sh" --fault "$fault" --out "$out" --build "$build" "$@" || return 1
  python3 "$here/check_fault.py" "$fault" "$out"
}
host_stall_us() {  # the controller's largest wake-up delay in the last run, us (0 if unknown)
  LVI_FAULT_DIR="$here" python3 - "$out" <<'PY'
import os, sys
sys.path.insert(0, os.environ["LVI_FAULT_DIR"])
from check_fault import last_json_line
obj = last_json_line(os.path.join(sys.argv[1], "controller.out"))
print(int((obj or {}).get("wake_late_us", {}).get("max", 0) or 0))
PY
}
run_once "$@" && exit 0
stall="$(host_stall_us)"
if [ "$stall" -gt "$WATCHDOG_US" ]; then
  echo "fault_test.sh: the host stalled the controller for ${stall} us (> the ${WATCHDOG_US} us watchdog) in that run: a host stall, not the fault under test; running it once more"
  run_once "$@"
  exit $?
fi
exit 1
