#!/usr/bin/env bash
# The user's view of authenticated traffic: tools/launch.sh runs the paper's task in real time
# (a fresh key made for the run) while, in the same network namespace, a keyless hostile
# publisher (lvi_fault hostile: garbage, forgeries, byte-exact replays, 2 000 messages/s from
# t = 2 s for 5 s) and a second lvi_controller started by mistake with --insecure (from t = 3 s
# until the run ends) share the bus. Checks: launch.sh exits 0; the logger's summary says completed, EE error
# <= 1e-4 m, zero limit violations, one command session, nothing lost, unauthenticated traffic
# counted; the plant applied one session and rejected nothing but replays; the keyless controller
# was on the bus during the run (it saw states answering another challenge and announced itself
# again), commanded nothing, and the plant dropped every hello it sent. Its hello count is not
# bounded below by a number: it answers states at most once per 5 ms, so how many it sends depends
# on how often a loaded machine schedules it (docs/dev/RELIABILITY.md, "fault_launch_hostile").
# Needs root (a network namespace this script creates and deletes). Usage: launch_hostile_test.sh BUILD_DIR
set -uo pipefail
build="$1"
lvi_test_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
root="$lvi_test_root"
# shellcheck source=tests/fault/netns_test_lib.sh
source "$root/tests/fault/netns_test_lib.sh"
rt=(); if chrt -f 20 true 2>/dev/null; then rt=(chrt -f 20); fi

# launch.sh without --netns inside our namespace: its processes use this namespace's network.
ip netns exec "$ns" "${rt[@]}" "$root/tools/launch.sh" --build "$build" --scenario "$root/scenarios/paper.toml" \
  --scheme mtn --mode realtime --lcm-url "$url" --out "$tmp/run" --quiet >"$tmp/launch.out" 2>&1 &
lpid=$!
sleep 2
ip netns exec "$ns" "$build/tools/fault/lvi_fault" hostile --lcm-url "$url" --capture 0.5 --duration 5 \
  --rate 2000 --seed 3 >"$tmp/hostile.out" 2>"$tmp/hostile.err" &
pids+=($!)
sleep 1
ip netns exec "$ns" "$build/controller/main/lvi_controller" --scenario "$root/scenarios/paper.toml" \
  --mode realtime --lcm-url "$url" --insecure --quiet --startup-timeout 120 >"$tmp/keyless.out" 2>"$tmp/keyless.err" &
kpid=$!; pids+=($kpid)
rc=0; wait "$lpid" || rc=$?
kill -TERM "$kpid" 2>/dev/null; wait "$kpid" 2>/dev/null   # it prints its summary on SIGTERM
fails=0
if [ "$rc" -eq 0 ]; then echo "ok: launch.sh exit 0"; else echo "FAIL: launch.sh exit $rc"; tail -20 "$tmp/launch.out"; fails=1; fi
grep -q "WARNING: --insecure" "$tmp/keyless.err" && echo "ok: the keyless controller warned on stderr" ||
  { echo "FAIL: no --insecure warning from the keyless controller"; fails=1; }
LVI_FAULT_DIR="$root/tests/fault" python3 - "$tmp" <<'PY' || fails=1
import json, os, sys
sys.path.insert(0, os.environ["LVI_FAULT_DIR"])
from check_fault import last_json_line as last_json
d = sys.argv[1]
s = json.load(open(os.path.join(d, "run", "summary.json")))
plant = last_json(os.path.join(d, "run", "plant.log"))
h = last_json(os.path.join(d, "hostile.out"))["hostile"]
keyless = last_json(os.path.join(d, "keyless.out")) or {}
lim = s["limit_violations"]
khellos = keyless.get("hellos", 0)
kwrong = keyless.get("rejected", {}).get("wrong_challenge", 0)
replays = h["sent"].get("cmd_replay_newest", 0) + h["sent"].get("cmd_replay_old", 0)
checks = [
    ("completed", s["completed"] is True),
    (f"ee_error_max_m {s['ee_error_max_m']:.3g} <= 1e-4", s["ee_error_max_m"] <= 1e-4),
    (f"limit violations {lim} all 0", all(v == 0 for v in lim.values())),
    (f"messages_lost {s['messages_lost']} == 0", s["messages_lost"] == 0),
    (f"command sessions {s['messages']['command_sessions']} == 1", s["messages"]["command_sessions"] == 1),
    (f"logger unauthenticated {s['unauthenticated_messages']} > 0", s["unauthenticated_messages"] > 0),
    (f"hostile sent {h['total']} > 5000", h["total"] > 5000),
    # It verifies nothing, but no state answers its challenge (the plant serves the genuine
    # controller and drops its unsigned hellos), so it never accepts a state or computes a
    # command. It saw the run (states answering another challenge), re-announced itself in
    # answer to them (a hello beyond its start-up one, and at most one per such state), and
    # every hello must have been dropped.
    (f"keyless controller saw the run: wrong-challenge states {kwrong} >= 1", kwrong >= 1),
    (f"keyless controller hellos {khellos}: >= 2 and <= 1 + wrong-challenge states",
     2 <= khellos <= 1 + kwrong),
    (f"keyless controller accepted {keyless.get('states_accepted')} states, "
     f"published {keyless.get('commands')} commands, both 0",
     keyless.get("states_accepted") == 0 and keyless.get("commands") == 0),
    (f"plant sessions {plant['sessions']} == 1", plant["sessions"] == 1),
    (f"plant unsigned {plant['unauthenticated_by_reason']['unsigned']} >= keyless hellos",
     plant["unauthenticated_by_reason"]["unsigned"] >= keyless.get("hellos", 0)),
    (f"plant rejected {plant['rejected']} (stale/duplicate only) <= replays {replays}",
     plant["rejected"] == plant["rejected_by_reason"]["stale_seq"] + plant["rejected_by_reason"]["duplicate_seq"]
     and plant["rejected"] <= replays),
]
bad = 0
for what, ok in checks:
    print(("ok: " if ok else "FAIL: ") + what)
    bad += not ok
sys.exit(1 if bad else 0)
PY
# launch.sh keeps its outputs private and deletes its per-run key (docs/SECURITY.md, "Keys").
if [ -e "$tmp/run/lvi.key" ]; then echo "FAIL: launch.sh left its key behind"; fails=1; else echo "ok: the run's key is deleted"; fi
modes="$(stat -c '%a' "$tmp/run" "$tmp/run/events.lcmlog" "$tmp/run/summary.json" | tr '\n' ' ')"
if [ "$modes" = "700 600 600 " ]; then echo "ok: run folder 0700, event log and summary 0600"
else echo "FAIL: modes of run folder, event log, summary: $modes (want 700 600 600)"; fails=1; fi
[ "$fails" -eq 0 ]
