#!/usr/bin/env bash
# The README's promise that events.lcmlog plays in lcm-logplayer, checked: a lockstep run of the
# short paper task through tools/launch.sh records its event log; lcm-logplayer then plays that
# log into a fresh lvi_logger (same key: the log holds the signed messages) in the same network
# namespace. The second summary must equal the first in every figure computed from the messages
# (ticks, duration, EE error, limit violations, loss, solver counts, timing from the messages'
# own wall-clock fields, per-channel counts). Needs root (a namespace this script creates).
# Usage: logplayer_test.sh SOURCE_DIR BUILD_DIR
set -uo pipefail
src="$1"; build="$2"
lvi_test_root="$src"
# shellcheck source=tests/fault/netns_test_lib.sh
source "$src/tests/fault/netns_test_lib.sh"
command -v lcm-logplayer >/dev/null || { echo "FAIL: lcm-logplayer missing (liblcm-bin)"; exit 1; }
ip netns exec "$ns" "$src/tools/launch.sh" --build "$build" --scenario "$src/tests/fault/short_paper.toml" \
  --mode lockstep --lcm-url "$url" --out "$tmp/run" --keep-key --quiet >"$tmp/launch.out" 2>&1 ||
  { echo "FAIL: launch.sh"; tail -20 "$tmp/launch.out"; exit 1; }
ip netns exec "$ns" "$build/tools/logger/lvi_logger" --lcm-url "$url" --key-file "$tmp/run/lvi.key" \
  --out "$tmp/replay" --scenario short_paper --scheme man --mode lockstep --rate 1000 --task-duration 6 \
  --urdf "$src/models/puma560/puma560.urdf" --idle-timeout 1.5 --progress 0 >"$tmp/logger.out" 2>&1 &
lpid=$!; pids+=($lpid)
for _ in $(seq 50); do grep -q listening "$tmp/logger.out" && break; sleep 0.1; done
ip netns exec "$ns" lcm-logplayer --lcm-url "$url" "$tmp/run/events.lcmlog" >"$tmp/player.out" 2>&1 ||
  { echo "FAIL: lcm-logplayer"; cat "$tmp/player.out"; exit 1; }
wait "$lpid" || { echo "FAIL: lvi_logger"; cat "$tmp/logger.out"; exit 1; }
python3 - "$tmp/run/summary.json" "$tmp/replay/summary.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
keys = ["completed", "ticks", "duration_s", "ee_error_max_m", "ee_error_rms_m", "limit_violations",
        "max_abs_torque_nm", "diverged", "deadline_misses", "messages_lost", "timing_us",
        "solver_status_counts", "solver_iterations", "kkt_residual_max", "messages", "rejected",
        "unauthenticated_messages", "foreign_session_commands"]
bad = [k for k in keys if a.get(k) != b.get(k)]
ca = {k: v["received"] for k, v in a["channels"].items()}
cb = {k: v["received"] for k, v in b["channels"].items()}
if ca != cb: bad.append("channels.received")
if a["ticks"] < 6000: bad.append("ticks (the recorded run is too short to prove anything)")
for k in bad:
    print(f"FAIL: {k}: recorded {a.get(k)} vs played back {b.get(k)}")
if not bad:
    print(f"ok: lcm-logplayer played {sum(ca.values())} messages; the replayed summary equals the "
          f"recorded one in {len(keys)} figures and the per-channel counts ({a['ticks']} ticks)")
sys.exit(1 if bad else 0)
PY
