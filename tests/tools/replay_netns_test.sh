#!/usr/bin/env bash
# Issue 15: a 3-process run (lvi_plant, lvi_controller, lvi_logger through tools/launch.sh, lockstep,
# inside a network namespace this script creates) replayed from the logger's event log into a
# fresh control::Controller gives bit-identical torques tick by tick (lvi_replay_check).
#
# The solver's CPU-time cap: with the default [solver] time_cap_us = 200 a solve that runs out of
# CPU time returns its best point so far, so a torque can depend on the machine's load
# (qp/lvi_solver.h). The run here uses a copy of tests/fault/short_paper.toml with
# time_cap_us = 0 (cap off), and the replay the same file: every solve is then a function of its
# inputs only. (At ~1 us per discrete solve the default cap does not trip on an idle machine
# either, but a test must not depend on the load.)
# Usage: replay_netns_test.sh SOURCE_DIR BUILD_DIR LVI_REPLAY_CHECK
set -uo pipefail
src="$1"; build="$2"; check="$3"
lvi_test_root="$src"
# shellcheck source=tests/fault/netns_test_lib.sh
source "$src/tests/fault/netns_test_lib.sh"
scenario="$tmp/replay_paper.toml"
sed "s|^urdf = .*|urdf = \"$src/models/puma560/puma560.urdf\"|" "$src/tests/fault/short_paper.toml" >"$scenario"
printf '\n[solver]\ntime_cap_us = 0.0   # cap off: solves independent of the CPU load\n' >>"$scenario"
ip netns exec "$ns" "$src/tools/launch.sh" --build "$build" --scenario "$scenario" --scheme man \
  --mode lockstep --lcm-url "$url" --out "$tmp/run" --keep-key --quiet >"$tmp/launch.out" 2>&1 ||
  { echo "FAIL: launch.sh"; tail -20 "$tmp/launch.out"; exit 1; }
[ -f "$tmp/run/events.lcmlog" ] || { echo "FAIL: no event log"; ls "$tmp/run"; exit 1; }
"$check" --log "$tmp/run/events.lcmlog" --scenario "$scenario" --scheme man \
  --key-file "$tmp/run/lvi.key" --min-ticks 6000 >"$tmp/check.out" 2>&1
rc=$?
cat "$tmp/check.out"
[ "$rc" -eq 0 ] || { echo "FAIL: replayed torques differ from the recorded ones (or too few ticks)"; exit 1; }
echo "ok: every recorded torque equals the fresh controller's, bit for bit"
