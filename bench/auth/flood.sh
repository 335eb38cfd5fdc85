#!/usr/bin/env bash
# What a flood of unauthenticated messages does to the real-time loop (docs/SECURITY.md,
# "Flooding"). Needs root (network namespaces). For each of --runs rounds, in this order:
#   1. cyclictest -m -p 80 -i 1000 for the run's length: the machine's own floor;
#   2. the paper task in real time (tools/fault/fault_run.sh --fault none);
#   3. the same with `lvi_fault hostile --flood` publishing --rate random command-sized
#      messages per second on the command channel from 1 s to the end of the task.
# Prints one JSON line per round with, side by side: cyclictest's wake-up latency p99 / max and
# the count of wake-ups later than 1 ms; the controller's deadline misses, tick compute and
# state->command latency p50 / p99; the plant's late cycles and steps without a new command; the
# plant's count of dropped messages; the logger's EE error and limit violations.
#
# Usage: sudo bench/auth/flood.sh [--build DIR] [--rate HZ] [--runs N] [--out DIR]
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${LVI_BUILD_DIR:-$root/build}"; rate=10000; runs=3; out=""
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) sed -n '2,15p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --build) build="${2:?--build needs a value}"; shift 2 ;;
    --rate) rate="${2:?--rate needs a value}"; shift 2 ;;
    --runs) runs="${2:?--runs needs a value}"; shift 2 ;;
    --out) out="${2:?--out needs a value}"; shift 2 ;;
    *) echo "flood.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ "$(id -u)" -eq 0 ] || { echo "flood.sh: needs root (network namespaces, SCHED_FIFO)" >&2; exit 2; }
command -v cyclictest >/dev/null || { echo "flood.sh: cyclictest missing (apt-get install rt-tests)" >&2; exit 2; }
[ -n "$out" ] || out="$build/bench/flood-$(date -u +%Y%m%dT%H%M%SZ)"
mkdir -p "$out"
secs=11   # the paper task: 10 s + 0.5 s hold, plus start-up
for r in $(seq "$runs"); do
  cyclictest -m -p 80 -i 1000 -D "$secs" -q -h 20000 >"$out/cyclic$r.txt" 2>&1
  "$root/tools/fault/fault_run.sh" --fault none --build "$build" --out "$out/clean$r" >/dev/null 2>&1
  "$root/tools/fault/fault_run.sh" --fault hostile --hostile-flood --hostile-rate "$rate" \
    --hostile-start 1 --hostile-duration 10 --build "$build" --out "$out/flood$r" >/dev/null 2>&1
  LVI_FAULT_DIR="$root/tests/fault" python3 - "$out" "$r" "$rate" "$(uptime | sed 's/.*load average: //')" <<'PY'
import json, os, sys
sys.path.insert(0, os.environ["LVI_FAULT_DIR"])
from check_fault import last_json_line as last_json
out, r, rate, load = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
def cyclic(p):
    hist, over, mx = [], 0, 0
    for line in open(p):
        if line.startswith("#"):
            if "Histogram Overflows" in line: over = int(line.split(":")[1].split()[0])
            if "Max Latencies" in line: mx = int(line.split(":")[1].split()[0])
            continue
        f = line.split()
        if len(f) >= 2 and f[0].isdigit(): hist.append((int(f[0]), int(f[1])))
    n = sum(c for _, c in hist) + over
    acc, p99 = 0, None
    for us, c in hist:
        acc += c
        if p99 is None and acc >= 0.99 * n: p99 = us
    late = sum(c for us, c in hist if us >= 1000) + over
    return {"p99_us": p99, "max_us": mx, "wakeups_later_than_1ms": late, "samples": n}
def run(d):
    c = last_json(os.path.join(d, "controller.out")) or {}
    p = last_json(os.path.join(d, "plant.out")) or {}
    s = json.load(open(os.path.join(d, "summary.json"))) if os.path.exists(os.path.join(d, "summary.json")) else {}
    h = last_json(os.path.join(d, "hostile.out")) if os.path.exists(os.path.join(d, "hostile.out")) else None
    return {"controller_exit": c.get("exit"), "deadline_misses": c.get("deadline_misses"),
            "tick_us_p50": c.get("tick_us", {}).get("p50"), "tick_us_p99": c.get("tick_us", {}).get("p99"),
            "latency_us_p50": c.get("latency_us", {}).get("p50"), "latency_us_p99": c.get("latency_us", {}).get("p99"),
            "plant_late_cycles": p.get("late_cycles"), "plant_missing_commands": p.get("missing_commands"),
            "plant_unauthenticated": p.get("unauthenticated"), "plant_watchdog_trips": p.get("watchdog_trips"),
            "ee_error_max_m": s.get("ee_error_max_m"), "limit_violations": s.get("limit_violations"),
            "flood_sent": h["hostile"]["total"] if h else 0}
print(json.dumps({"round": int(r), "flood_rate_hz": rate, "load": load,
                  "cyclictest": cyclic(os.path.join(out, f"cyclic{r}.txt")),
                  "clean": run(os.path.join(out, f"clean{r}")), "flood": run(os.path.join(out, f"flood{r}"))}))
PY
done
