#!/usr/bin/env bash
# tools/launch.sh --netns end to end with stand-in plant and controller (lvi_fake_peer) and the
# real lvi_logger: a clean run passes and writes every output; a failing controller, a
# diverging run and an interrupted run exit non-zero; the namespace is always torn down and
# no process is left behind. Needs root (network namespaces); ctest label "netns".
# Usage: launch_fake_test.sh SOURCE_DIR LVI_LOGGER LVI_FAKE_PEER LVI_KEYGEN LVI_SIM
set -uo pipefail
src="$1"
logger="$2"
fake="$3"
keygen="$4"
sim="$5"  # the real lvi_sim: launch.sh reads the scenario through it (--print-scenario)
[ "$(id -u)" -eq 0 ] || { echo "SKIP: needs root"; exit 77; }
fails=0
tmp="$(mktemp -d)"
trap '[ -n "${KEEP:-}" ] || rm -rf "$tmp"' EXIT

# A build directory whose plant and controller are the fake peer.
b="$tmp/build"
mkdir -p "$b/tools/logger" "$b/plant" "$b/controller/main" "$b/tools/keygen" "$b/tools/lvi_sim"
ln -s "$(cd "$(dirname "$sim")" && pwd)/$(basename "$sim")" "$b/tools/lvi_sim/lvi_sim"
ln -s "$(cd "$(dirname "$logger")" && pwd)/$(basename "$logger")" "$b/tools/logger/lvi_logger"
ln -s "$(cd "$(dirname "$keygen")" && pwd)/$(basename "$keygen")" "$b/tools/keygen/lvi_keygen"
printf '#!/bin/sh\nexec "%s" --role plant --rate 1000 "$@"\n' "$fake" >"$b/plant/lvi_plant"
printf '#!/bin/sh\nexec "%s" --role controller --ticks 600 "$@"\n' "$fake" >"$b/controller/main/lvi_controller"
chmod +x "$b/plant/lvi_plant" "$b/controller/main/lvi_controller"
# Valid scenarios (the controller's parser reads them): only their durations matter here.
printf 'name = "short"\nq0 = [0, 0.5, -2, 0, 0, 0]\nduration = 0.5 # s\n[line]\ndelta = [0.01, 0, 0]\n' >"$tmp/short.toml"
printf 'name = "long"\nq0 = [0, 0.5, -2, 0, 0, 0]\nduration = 100.0\n[line]\ndelta = [0.01, 0, 0]\n' >"$tmp/long.toml"

check() {  # check DESCRIPTION CONDITION...
  local what="$1"; shift
  if "$@"; then echo "ok: $what"; else echo "FAIL: $what"; fails=$((fails + 1)); fi
}
ns_of() { sed -n 's/^launch.sh: network namespace \(lvi-[0-9-]*\)$/\1/p' "$1" | head -n 1; }
ns_gone() { local ns; ns="$(ns_of "$1")"; [ -n "$ns" ] && ! ip netns list | awk '{print $1}' | grep -qx "$ns"; }
# Only this test's processes: other netns tests may run loggers from the same build in parallel.
# Every process this test starts has "$tmp/" in its arguments (scenario or output paths).
# The fake peers of this build only ("$fake" is its absolute path): another build's on the same
# machine are not this test's.
no_leftovers() { ! pgrep -f -- "$fake --role" >/dev/null && ! pgrep -f -- "$tmp/" >/dev/null; }
json_has() { grep -q "$2" "$1"; }

run() {  # run NAME [launch args...]: sets rc
  local name="$1"; shift
  rc=0
  timeout 60 "$src/tools/launch.sh" --netns --build "$b" --scenario "$tmp/short.toml" --mode lockstep \
    --out "$tmp/$name" --quiet "$@" >"$tmp/$name.out" 2>&1 || rc=$?
}

# 1. A clean run.
run ok
check "clean run exits 0 (rc=$rc)" [ "$rc" -eq 0 ]
check "summary completed" json_has "$tmp/ok/summary.json" '"completed": true'
check "summary 600 ticks" json_has "$tmp/ok/summary.json" '"ticks": 600'
check "summary not diverged" json_has "$tmp/ok/summary.json" '"diverged": false'
check "summary scheme label" json_has "$tmp/ok/summary.json" '"scheme": "mtn"'
check "summary printed" grep -q "^lvi_logger summary:" "$tmp/ok.out"
check "CSV has a header and 600 rows" [ "$(wc -l <"$tmp/ok/ticks.csv")" -eq 601 ]
check "event log written" [ -s "$tmp/ok/events.lcmlog" ]
# The run's own key is deleted when the run ends (docs/SECURITY.md, "Keys"; --keep-key keeps it);
# it was used (the summary says authenticated), and the outputs are private.
check "the run's key deleted after the run" [ ! -e "$tmp/ok/lvi.key" ]
check "run folder 0700, event log 0600" \
  [ "$(stat -c '%a' "$tmp/ok" "$tmp/ok/events.lcmlog" 2>/dev/null | tr '\n' ' ')" = "700 600 " ]
check "summary: authenticated, nothing unauthenticated" \
  json_has "$tmp/ok/summary.json" '"unauthenticated_messages": 0'
check "namespace torn down" ns_gone "$tmp/ok.out"
check "no process left" no_leftovers
[ "$rc" -eq 0 ] || cat "$tmp/ok.out"

# 2. The controller dies: non-zero, with the reason.
run fail --controller-arg --fail-at --controller-arg 100
check "failing controller exits 1 (rc=$rc)" [ "$rc" -eq 1 ]
check "failure names the controller" grep -q "lvi_controller exited with status 3" "$tmp/fail.out"
check "namespace torn down after failure" ns_gone "$tmp/fail.out"
check "no process left after failure" no_leftovers

# 3. A diverging run (end-effector error 0.5 m): non-zero.
run div --controller-arg --ee-error --controller-arg 0.5
check "diverged run exits 1 (rc=$rc)" [ "$rc" -eq 1 ]
check "summary says diverged" json_has "$tmp/div/summary.json" '"diverged": true'
check "failure says diverged" grep -q "diverged" "$tmp/div.out"

# 4. Ctrl-C mid-run: SIGINT to the whole process group, as a terminal sends it (python3 gives
#    the run a new session with SIGINT at its default, which a background shell job lacks).
#    It exits 130, the logger still writes its summary, everything is cleaned up.
rc=0
timeout 60 python3 - "$src/tools/launch.sh" --netns --build "$b" --mode lockstep --out "$tmp/int" --quiet \
    --scenario "$tmp/long.toml" --controller-arg --ticks --controller-arg 10000000 >"$tmp/int.out" 2>&1 <<'PY' || rc=$?
import os, signal, subprocess, sys, time
signal.signal(signal.SIGINT, signal.SIG_DFL)
p = subprocess.Popen(sys.argv[1:], start_new_session=True)
time.sleep(3)
os.killpg(p.pid, signal.SIGINT)
sys.exit(p.wait())
PY
check "interrupted run exits 130 (rc=$rc)" [ "$rc" -eq 130 ]
check "interrupted run still has a summary" [ -s "$tmp/int/summary.json" ]
check "interrupted run is not completed" json_has "$tmp/int/summary.json" '"completed": false'
check "namespace torn down after interrupt" ns_gone "$tmp/int.out"
check "no process left after interrupt" no_leftovers

# 5. SIGTERM to launch.sh alone (e.g. from a supervisor): same clean stop.
timeout 60 "$src/tools/launch.sh" --netns --build "$b" --mode lockstep --out "$tmp/term" --quiet \
  --scenario "$tmp/long.toml" --controller-arg --ticks --controller-arg 10000000 >"$tmp/term.out" 2>&1 &
lp=$!
for _ in $(seq 100); do grep -q "outputs in" "$tmp/term.out" 2>/dev/null && break; sleep 0.1; done
sleep 2
kill -TERM "$lp"
rc=0
wait "$lp" || rc=$?
check "terminated run exits 130 (rc=$rc)" [ "$rc" -eq 130 ]
check "terminated run has a summary" [ -s "$tmp/term/summary.json" ]
check "namespace torn down after SIGTERM" ns_gone "$tmp/term.out"
check "no process left after SIGTERM" no_leftovers

if [ "$fails" -ne 0 ]; then
  for f in "$tmp"/*.out; do echo "=== $f"; cat "$f"; done
  echo "$fails check(s) failed"
  exit 1
fi
echo "all checks passed"
