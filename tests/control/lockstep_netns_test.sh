#!/bin/bash
# Closed loop through LCM (UDP multicast on lo) with the Bullet plant, in lockstep, inside a
# network namespace this script creates and removes. Checks: lvi_controller exits 0 (task
# completed), EE error max <= 1e-4 m, no fallback, no plant hard-stop state, no state rejected
# but at most 3 stale answers to an earlier hello (wrong_challenge).
# usage: lockstep_netns_test.sh LVI_PLANT LVI_CONTROLLER SCENARIO SCHEME
# Exit 77 (skipped) without root; as root, a namespace that cannot be created is a failure
# (exit 1), not a skip. tools/test.sh fails on any skip.
set -u
PLANT=$1; CTL=$2; SCENARIO=$3; SCHEME=$4
NS="lvictl-ctest-$$"
if [ "$(id -u)" -ne 0 ]; then echo "SKIP: needs root (ip netns add)"; exit 77; fi
ip netns add "$NS" || { echo "FAIL: running as root and 'ip netns add $NS' failed"; exit 1; }
cleanup() { [ -n "${PP:-}" ] && kill "$PP" 2>/dev/null; wait 2>/dev/null; ip netns del "$NS" 2>/dev/null; }
trap cleanup EXIT
ip -n "$NS" link set lo up && ip -n "$NS" link set lo multicast on &&
  ip -n "$NS" route add 224.0.0.0/4 dev lo || { echo "namespace setup failed"; exit 1; }
URL="udpm://239.255.76.67:7667?ttl=0"
Q0=$(sed -n 's/^q0 *= *\[\(.*\)\].*/\1/p' "$SCENARIO" | tr -d ' ')
OUT=$(mktemp)
KEY="$(mktemp -u)"
# The documented way to make a key without lvi_keygen (docs/SECURITY.md).
(umask 077; head -c 32 /dev/urandom >"$KEY")
trap 'cleanup; rm -f "$KEY" "$OUT"' EXIT
ip netns exec "$NS" "$PLANT" --mode lockstep --lcm-url "$URL" --q0 "$Q0" --key-file "$KEY" >/dev/null 2>&1 &
PP=$!
sleep 0.3
ip netns exec "$NS" "$CTL" --mode lockstep --lcm-url "$URL" --scenario "$SCENARIO" --scheme "$SCHEME" \
  --quiet --startup-timeout 5 --key-file "$KEY" >"$OUT"
RC=$?
cat "$OUT"
[ "$RC" -eq 0 ] || { echo "lvi_controller exit $RC"; exit 1; }
python3 - "$OUT" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
# A state answering an earlier hello (the controller says hello again while the plant is slow to
# answer: a busy machine) is rejected as wrong_challenge and the handshake goes on; every other
# rejection fails the run.
rej = d["rejected"]
ok = d["exit"] == "completed" and d["max_ee_error"] <= 1e-4 and d["fallbacks"] == 0 \
     and d["plant_at_limit_states"] == 0 \
     and d["states_rejected"] == rej["wrong_challenge"] and rej["wrong_challenge"] <= 3
print("max_ee_error", d["max_ee_error"], "fallbacks", d["fallbacks"],
      "at_limit", d["plant_at_limit_states"], "rejected", d["states_rejected"], rej,
      "->", "PASS" if ok else "FAIL")
sys.exit(0 if ok else 1)
PY
