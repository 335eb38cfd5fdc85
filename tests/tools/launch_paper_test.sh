#!/usr/bin/env bash
# The paper's task over LCM, for real: tools/launch.sh --netns --mode lockstep --scenario
# scenarios/paper.toml --scheme mtn with lvi_plant, lvi_controller and lvi_logger, then checks
# the summary: completed, ee_error_max_m <= 1e-4, zero limit violations, not diverged (loss and
# timing are printed, not asserted). Needs root; ctest label "netns". Skips (77) while a binary is missing.
# Usage: launch_paper_test.sh SOURCE_DIR BUILD_DIR
set -uo pipefail
src="$1"
build="$2"
[ "$(id -u)" -eq 0 ] || { echo "SKIP: needs root"; exit 77; }
for b in tools/logger/lvi_logger plant/lvi_plant controller/main/lvi_controller; do
  [ -x "$build/$b" ] || { echo "SKIP: $build/$b not built"; exit 77; }
done
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

rc=0
timeout 300 "$src/tools/launch.sh" --netns --build "$build" --mode lockstep \
  --scenario "$src/scenarios/paper.toml" --scheme mtn --out "$out/run" --quiet --timeout 240 \
  >"$out/launch.out" 2>&1 || rc=$?
cat "$out/launch.out"
s="$out/run/summary.json"
[ -f "$s" ] || { echo "FAIL: no summary (launch.sh exit $rc)"; exit 1; }
python3 - "$s" "$rc" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
rc = int(sys.argv[2])
fails = []
def check(ok, what):
    print(("ok: " if ok else "FAIL: ") + what)
    if not ok: fails.append(what)
check(rc == 0, f"launch.sh exit status 0 (got {rc})")
check(s["completed"] is True, "completed")
check(s["diverged"] is False, "not diverged")
check(s["ee_error_max_m"] is not None and s["ee_error_max_m"] <= 1e-4,
      f"ee_error_max_m <= 1e-4 (got {s['ee_error_max_m']})")
for k, v in s["limit_violations"].items():
    check(v == 0, f"no {k} violations (got {v})")
check(s["ticks"] >= 10000, f"at least 10000 ticks (got {s['ticks']})")
print(f"info: messages_lost={s['messages_lost']} deadline_misses={s['deadline_misses']} timing_us={s['timing_us']}")
check(s["mode"] == "lockstep" and s["scheme"] == "mtn", "labels")
sys.exit(1 if fails else 0)
PY
