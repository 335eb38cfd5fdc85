#!/usr/bin/env bash
# The newcomer's first command, run as README.md gives it: tools/demo.sh's run stage against an
# already-built tree (`tools/demo.sh --no-install --no-build --build-dir BUILD`: the paper's task,
# MTN, real time over LCM in a private network namespace). Checks the summary demo.sh prints
# against the paper's bounds (completed, not diverged, EE error <= 1e-4 m, zero position,
# velocity, acceleration and torque violations), that the printed figures are the summary
# JSON's, and the exit status 0. Needs root (launch.sh --netns); ctest label "netns".
# Usage: demo_test.sh SOURCE_DIR BUILD_DIR
set -uo pipefail
src="$1"
build="$2"
[ "$(id -u)" -eq 0 ] || { echo "FAIL: needs root (launch.sh --netns)"; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

rc=0
timeout 120 "$src/tools/demo.sh" --no-install --no-build --build-dir "$build" \
  --out "$tmp/run" --timeout 90 >"$tmp/demo.out" 2>&1 || rc=$?
cat "$tmp/demo.out"
python3 - "$tmp/demo.out" "$tmp/run/summary.json" "$rc" <<'PY'
import json, re, sys
text = open(sys.argv[1]).read()
rc = int(sys.argv[3])
fails = []
def check(ok, what):
    print(("ok: " if ok else "FAIL: ") + what)
    if not ok:
        fails.append(what)
check(rc == 0, f"demo.sh exit status 0 (got {rc})")
check("demo: configuring" not in text and "demo: installing" not in text,
      "--no-install --no-build: nothing installed or built")
m = re.search(r"lvi_logger summary: scenario=(\S+) scheme=(\S+) mode=(\S+)\n"
              r"\s+completed=(\S+) ticks=(\d+).*\n"
              r"\s+ee_error_max_m=(\S+) .*\n"
              r"\s+violations: position=(\d+) velocity=(\d+) acceleration=(\d+) torque=(\d+).*\n"
              r"\s+diverged=(\S+)", text)
check(m is not None, "demo.sh printed the logger's summary")
if m:
    scenario, scheme, mode, completed, ticks, ee = m.group(1, 2, 3, 4, 5, 6)
    viol = [int(v) for v in m.group(7, 8, 9, 10)]
    check((scenario, scheme, mode) == ("paper", "mtn", "realtime"),
          f"the paper's task, MTN, real time (got {scenario} {scheme} {mode})")
    check(completed == "yes", f"completed (got {completed})")
    check(m.group(11) == "no", f"not diverged (got {m.group(11)})")
    check(float(ee) <= 1e-4, f"printed ee_error_max_m {ee} <= 1e-4 m (the paper's bound)")
    check(viol == [0, 0, 0, 0], f"printed violations position/velocity/acceleration/torque {viol} all 0")
    # 10 s of task and its hold at 1 kHz: a run that stopped early cannot pass.
    check(int(ticks) >= 10000, f"printed ticks {ticks} >= 10000")
    try:
        s = json.load(open(sys.argv[2]))
        same = (s["completed"] == (completed == "yes") and s["ticks"] == int(ticks)
                and abs(s["ee_error_max_m"] - float(ee)) <= 1e-3 * float(ee) + 1e-15
                and [s["limit_violations"][k] for k in ("position", "velocity", "acceleration", "torque")] == viol)
        check(same, "the printed summary is the summary JSON's")
    except (OSError, ValueError, KeyError) as e:
        check(False, f"summary JSON readable ({e})")
sys.exit(1 if fails else 0)
PY
