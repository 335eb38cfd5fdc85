#!/usr/bin/env bash
# Issue 22, the user's view of streamed targets: tools/launch.sh runs scenarios/panda_targets.toml
# (a copy with duration 12 s) in real time in a network namespace of this script's own; while it
# runs, lvi_target sends a target for an unknown frame and an unsigned one (--insecure: it takes
# the session id from an unverified status), both to be rejected and counted, then ten targets
# from a file with --from-file (each after the last was reached), then one with a rotation (the
# hand turned 0.3 rad about the vertical) with --wait. Checks: lvi_target exits 0 (all eleven
# reached); launch.sh exits 0; the controller's summary counts 11 reached in the order sent, 0
# given up, 1 unauthenticated, 1 unknown_frame; the logger's summary: completed, 0 limit
# violations, and its own target counts (it verifies LVI_TARGET too; it does not know the task
# frame): 12 received, 1 unauthenticated, 12 accepted, 1 with a rotation; 11 reached (statuses).
# Needs root. Usage: targets_netns_test.sh BUILD_DIR
set -uo pipefail
build="$1"
lvi_test_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
root="$lvi_test_root"
# shellcheck source=tests/fault/netns_test_lib.sh
source "$root/tests/fault/netns_test_lib.sh"

sed 's/^duration = .*/duration = 14.0/' "$root/scenarios/panda_targets.toml" >"$tmp/targets.toml"
sed -i "s|^urdf = .*|urdf = \"$root/models/panda/panda.urdf\"|" "$tmp/targets.toml"
"$build/tools/keygen/lvi_keygen" "$tmp/lvi.key" >/dev/null
# Ten targets 2-4 cm apart around the TCP's start (0.30689, 0, 0.48688); t_s is ignored.
cat >"$tmp/ten.csv" <<'CSV'
t_s,x,y,z
0, 0.33, 0.00, 0.49
0, 0.33, 0.03, 0.49
0, 0.30, 0.03, 0.47
0, 0.30, 0.00, 0.47
0, 0.32, -0.02, 0.50
0, 0.34, -0.02, 0.48
0, 0.34, 0.02, 0.46
0, 0.31, 0.02, 0.49
0, 0.29, 0.00, 0.50
0, 0.30689, 0.0, 0.48688
CSV

ip netns exec "$ns" "$root/tools/launch.sh" --build "$build" --scenario "$tmp/targets.toml" \
  --mode realtime --lcm-url "$url" --key-file "$tmp/lvi.key" --out "$tmp/run" --quiet \
  >"$tmp/launch.out" 2>&1 &
lpid=$!
# --timeout: wall s per target (on a loaded machine a target took 4-7 s of wall time to be reached).
target=("$build/tools/lvi_target/lvi_target" --lcm-url "$url" --timeout 10)
fail=0
# lvi_target waits (up to --timeout) for the controller's first status, then sends.
ip netns exec "$ns" "${target[@]}" --key-file "$tmp/lvi.key" --frame panda_link4 --position 0.33 0 0.49 \
  >"$tmp/bad_frame.out" 2>&1 || { echo "FAIL: lvi_target (unknown frame) did not send"; fail=1; }
ip netns exec "$ns" "${target[@]}" --insecure --position 0.33 0 0.49 >"$tmp/unsigned.out" 2>&1 ||
  { echo "FAIL: lvi_target --insecure did not send"; fail=1; }
ip netns exec "$ns" "${target[@]}" --key-file "$tmp/lvi.key" --from-file "$tmp/ten.csv" >"$tmp/ten.out" 2>&1
rc=$?
[ "$rc" -eq 0 ] || { echo "FAIL: lvi_target --from-file exited $rc"; cat "$tmp/ten.out"; fail=1; }
# The TCP at q0 points down: R0 = Rx(pi); Exp((3.10632, 0.46947, 0)) = Rz(0.3) R0.
ip netns exec "$ns" "${target[@]}" --key-file "$tmp/lvi.key" --position 0.30689 0 0.48688 \
  --rotation 3.1063160 0.4694737 0 --wait >"$tmp/rot.out" 2>&1
rc=$?
[ "$rc" -eq 0 ] || { echo "FAIL: lvi_target --rotation --wait exited $rc"; cat "$tmp/rot.out"; fail=1; }
lrc=0; wait "$lpid" || lrc=$?
[ "$lrc" -eq 0 ] || { echo "FAIL: launch.sh exited $lrc"; tail -20 "$tmp/launch.out"; fail=1; }

python3 - "$tmp" <<'PY' || fail=1
import json, sys
tmp = sys.argv[1]
ctl = json.loads(open(f"{tmp}/run/controller.log").read().strip().splitlines()[-1])
t = ctl["targets"]
sent = [json.loads(l)["seq"] for f in ("ten", "rot") for l in open(f"{tmp}/{f}.out") if l.startswith("{")]
log = json.load(open(f"{tmp}/run/summary.json"))
bad = []
if t["reached"] != 11: bad.append(f"reached {t['reached']} != 11")
if t["given_up"] != 0: bad.append(f"given_up {t['given_up']}")
if t["reach_seq"] != sent: bad.append(f"reached in the order {t['reach_seq']}, sent {sent}")
if t["rejected"]["unauthenticated"] != 1: bad.append(f"unauthenticated {t['rejected']['unauthenticated']} != 1")
if t["rejected"]["unknown_frame"] != 1: bad.append(f"unknown_frame {t['rejected']['unknown_frame']} != 1")
if t["accepted"] != 11: bad.append(f"accepted {t['accepted']} != 11")
lt = log["targets"]
want = {"received": 12, "unauthenticated": 1, "accepted": 12, "with_rotation": 1}
for k, v in want.items():
    if lt["messages"][k] != v: bad.append(f"logger target messages {k} {lt['messages'][k]} != {v}")
if lt["reached"] != 11 or lt["given_up"] != 0: bad.append(f"logger: reached {lt['reached']}, given up {lt['given_up']}")
print("logger targets:", json.dumps(lt))
if not log["completed"] or log["diverged"]: bad.append("logger: not completed or diverged")
if sum(log["limit_violations"].values()) != 0: bad.append(f"limit violations {log['limit_violations']}")
print("targets:", json.dumps(t))
for b in bad: print("FAIL:", b)
sys.exit(1 if bad else 0)
PY
[ "$fail" -eq 0 ] && echo "PASS: eleven targets reached in order; the hostile ones counted" 
exit "$fail"
