#!/bin/bash
# examples/bridge (built out of tree against the installed package) as lvi_controller's plant,
# over UDP multicast inside a network namespace this script creates and removes. In order:
#   1. the installed lvi_controller (real time) runs a short task (the installed paper scenario,
#      its line scaled as in install_test.sh's launch run) with the bridge as its plant: it must
#      exit 0 ("completed") with max EE error <= 1e-3 m, no fallback and no rejected state;
#   2. with the controller gone, a forger (lvi_fault impostor, another key, the bridge's plant run
#      id read off its stderr, so that only the MAC stands in its way) sends 50 N*m commands at
#      1 kHz for 0.3 s: every one must be dropped unauthenticated, none may take the arm;
#   3. a second controller (--resume) takes the arm over and is killed (SIGKILL) mid-task: the
#      bridge's watchdog must trip and its controlled stop bring the arm to standstill.
# The bridge runs --drive-gravity-comp throughout (its drives add g(q); it sends tau - g(q)).
# Its final counters (one JSON line at SIGTERM) must show: 2 watchdog trips, exactly 2 sessions
# (the two controllers), the forgeries counted as unauthenticated, mode "safe" at standstill.
# 1e-3 m, not the paper's 1e-4 m: bridge and controller both run in real time (zero-order hold,
# a period of latency, no real-time priority), and a command that misses its period leaves the
# previous torque on for another. Measured: about 2.7e-6 m in five runs alone, but 1.002e-4 m
# once in the full suite at load average 13-19 (docs/HARDWARE.md); the paper's bound is kept by
# the lockstep and embedded runs (examples/embed_step.cc). The no-gravity-subtraction mutation
# gives 0.019 m.
# usage: bridge_netns_test.sh EXAMPLES_BUILD_DIR PREFIX
# Exit 77 (skipped) without root; tools/test.sh fails on any skip.
set -u
EX=$1 PREFIX=$2
BRIDGE=$EX/bridge CTL=$PREFIX/bin/lvi_controller FAULT=$PREFIX/bin/lvi_fault DATA=$PREFIX/share/lvictl
if [ "$(id -u)" -ne 0 ]; then echo "SKIP: needs root (ip netns add)"; exit 77; fi
for f in "$BRIDGE" "$CTL" "$FAULT"; do [ -x "$f" ] || { echo "FAIL: missing $f"; exit 1; }; done
NS="lvictl-bridge-$$"
TMP=$(mktemp -d)
ip netns add "$NS" || { echo "FAIL: running as root and 'ip netns add $NS' failed"; exit 1; }
cleanup() {
  [ -n "${BP:-}" ] && kill "$BP" 2>/dev/null
  [ -n "${CP:-}" ] && kill -9 "$CP" 2>/dev/null
  wait 2>/dev/null
  ip netns del "$NS" 2>/dev/null
  rm -rf "$TMP"
}
trap cleanup EXIT
fail() { echo "bridge_netns_test: FAIL: $*"; for f in "$TMP"/*.log; do echo "== $f"; tail -5 "$f"; done; exit 1; }
ip -n "$NS" link set lo up && ip -n "$NS" link set lo multicast on &&
  ip -n "$NS" route add 224.0.0.0/4 dev lo || fail "namespace setup"
URL="udpm://239.255.76.67:7667?ttl=0"
(umask 077; head -c 32 /dev/urandom > "$TMP/key"; head -c 32 /dev/urandom > "$TMP/other.key")
sed -e 's/^duration = .*/duration = 0.5/' -e 's/^hold = .*/hold = 0.1/' \
    -e 's/^delta = .*/delta = [-0.002, 0.002, 0.0]/' "$DATA/scenarios/paper.toml" > "$TMP/short.toml"
Q0=$(sed -n 's/^q0 *= *\[\(.*\)\].*/\1/p' "$TMP/short.toml" | tr -d ' ')
export LVI_DATA_DIR=$DATA
in_ns() { ip netns exec "$NS" "$@"; }  # foreground only: for "&", ip itself, so that $! is the process

ip netns exec "$NS" "$BRIDGE" --urdf "$DATA/models/puma560/puma560.urdf" --q0 "$Q0" --lcm-url "$URL" \
  --key-file "$TMP/key" --drive-gravity-comp > "$TMP/bridge.json" 2> "$TMP/bridge.log" &
BP=$!
sleep 0.3
kill -0 "$BP" 2>/dev/null || fail "the bridge did not start"

# 1. A short task with the bridge as the plant.
in_ns "$CTL" --lcm-url "$URL" --scenario "$TMP/short.toml" --scheme mtn --quiet --startup-timeout 5 \
  --key-file "$TMP/key" > "$TMP/run1.json" 2> "$TMP/run1.log" || fail "lvi_controller exit $?"
python3 - "$TMP/run1.json" <<'PY' || fail "controller summary"
import json, sys
d = json.load(open(sys.argv[1]))
# The only states rejected: those the bridge published before it heard the controller's hello
# (they answer no challenge; docs/SECURITY.md), a few at most.
wc = d["rejected"]["wrong_challenge"]
ok = d["exit"] == "completed" and d["max_ee_error"] <= 1e-3 and d["fallbacks"] == 0 \
     and d["states_rejected"] == wc and wc <= 10
print("run 1: exit", d["exit"], "max_ee_error", d["max_ee_error"], "fallbacks", d["fallbacks"],
      "states_rejected", d["states_rejected"], "wrong_challenge", wc, "->", "ok" if ok else "FAIL")
sys.exit(0 if ok else 1)
PY

# 2. Forged commands (another key, the right plant run) while nobody holds the arm.
RUN_ID=$(sed -n 's/^bridge: plant run id \([0-9]*\),.*/\1/p' "$TMP/bridge.log")
[ -n "$RUN_ID" ] || fail "no plant run id on the bridge's stderr"
in_ns "$FAULT" impostor --lcm-url "$URL" --key-file "$TMP/other.key" --plant-session "$RUN_ID" --tau 50 --rate 1000 \
  --duration 0.3 > "$TMP/impostor.log" 2>&1 || fail "lvi_fault impostor exit $?"

# 3. A second controller takes over and is killed mid-task.
ip netns exec "$NS" "$CTL" --lcm-url "$URL" --scenario "$TMP/short.toml" --scheme mtn --quiet --startup-timeout 5 \
  --resume --key-file "$TMP/key" > "$TMP/run2.json" 2> "$TMP/run2.log" &
CP=$!
sleep 0.6
kill -0 "$CP" 2>/dev/null || fail "the second controller ended before it was killed"
kill -9 "$CP"; wait "$CP" 2>/dev/null; CP=
sleep 0.5
kill -TERM "$BP"; wait "$BP"; RC=$?; BP=
[ "$RC" -eq 0 ] || fail "bridge exit $RC"
cat "$TMP/bridge.json"
python3 - "$TMP/bridge.json" <<'PY' || fail "bridge counters"
import json, sys
d = json.load(open(sys.argv[1]))
checks = {
    "two watchdog trips (after run 1, after the kill)": d["watchdog_trips"] == 2,
    "exactly the two controllers' sessions": d["sessions"] == 2,
    "forgeries dropped unauthenticated": d["unauthenticated"] >= 100,
    "no command rejected (nothing forged reached the rules)": d["rejected"] == 0,
    "safe mode at the end": d["mode"] == "safe",
    "standstill at the end": d["standstill"] is True and d["standstill_steps"] > 0,
}
for k, v in checks.items():
    print(("ok   " if v else "FAIL ") + k)
sys.exit(0 if all(checks.values()) else 1)
PY
echo "bridge_netns_test: ok"
