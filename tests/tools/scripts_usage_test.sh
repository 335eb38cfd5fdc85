#!/usr/bin/env bash
# --help and argument errors of the scripts and of lvi_logger: --help exits 0 with usage text;
# a bad argument exits 2 with exactly one line on stderr. Needs no network and no root.
# Usage: scripts_usage_test.sh SOURCE_DIR LVI_LOGGER
set -uo pipefail
src="$1"
logger="$2"
build="$(cd "$(dirname "$logger")/../.." && pwd)"  # <build>/tools/logger/lvi_logger
fails=0
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

expect_help() {  # expect_help WORD CMD...
  local word="$1"; shift
  local rc=0
  "$@" >"$tmp/out" 2>"$tmp/err" || rc=$?
  if [ "$rc" -ne 0 ] || ! grep -qi -- "$word" "$tmp/out"; then
    echo "FAIL: '$*' should exit 0 and print '$word' (rc=$rc)"; cat "$tmp/out" "$tmp/err"; fails=$((fails + 1))
  else
    echo "ok: $*"
  fi
}
expect_usage_error() {  # expect_usage_error PATTERN CMD...
  local pattern="$1"; shift
  local rc=0
  "$@" >"$tmp/out" 2>"$tmp/err" || rc=$?
  local lines
  lines="$(wc -l <"$tmp/err")"
  if [ "$rc" -ne 2 ] || [ "$lines" -ne 1 ] || ! grep -q -- "$pattern" "$tmp/err"; then
    echo "FAIL: '$*' should exit 2 with one stderr line matching '$pattern' (rc=$rc, $lines lines)"
    cat "$tmp/err"; fails=$((fails + 1))
  else
    echo "ok: $* -> $(cat "$tmp/err")"
  fi
}

expect_help "usage" "$src/tools/launch.sh" --help
expect_help "--netns" "$src/tools/launch.sh" -h
expect_help "usage" "$src/tools/spy.sh" --help
expect_help "run" "$src/tools/netns.sh" --help
expect_help "--idle-timeout" "$logger" --help

expect_usage_error "unknown option '--bogus'" "$src/tools/launch.sh" --bogus
expect_help "--plant-pageable" "$src/tools/launch.sh" --help
expect_help "--rounds" "$src/bench/loop/alternate.sh" --help
expect_usage_error "--out is required" "$src/bench/loop/alternate.sh" old=/nonexistent
expect_usage_error "variant 'old=/nonexistent': no lvi_controller in '/nonexistent'" "$src/bench/loop/alternate.sh" --out "$tmp/ab.jsonl" old=/nonexistent
expect_usage_error "--rounds: expected a whole number" "$src/bench/loop/alternate.sh" --rounds 0 --out "$tmp/ab.jsonl" old=/nonexistent
expect_help "--no-build" "$src/tools/demo.sh" --help
expect_usage_error "--build-dir needs a directory" "$src/tools/demo.sh" --build-dir
expect_usage_error "no built lvi_controller in '/nonexistent'" "$src/tools/demo.sh" --no-install --no-build --build-dir /nonexistent
expect_usage_error "expected lockstep or realtime, got 'fast'" "$src/tools/launch.sh" --mode fast
expect_usage_error "expected a positive number of Hz, got 'abc'" "$src/tools/launch.sh" --rate abc
expect_usage_error "expected a positive number of Hz, got '0'" "$src/tools/launch.sh" --rate 0
expect_usage_error "--scheme needs a value" "$src/tools/launch.sh" --scheme
expect_usage_error "no such file '/nonexistent.toml'" "$src/tools/launch.sh" --scenario /nonexistent.toml
expect_usage_error "expected a positive whole number" "$src/tools/launch.sh" --timeout -3
expect_usage_error "missing binary '$tmp/none/tools/logger/lvi_logger'" "$src/tools/launch.sh" --build "$tmp/none"
expect_usage_error "unknown option '--what'" "$src/tools/spy.sh" --what
expect_usage_error "types jar '$tmp/none/lcmtypes/lvi_lcmtypes.jar' not found" "$src/tools/spy.sh" --build "$tmp/none"
expect_usage_error "unknown command 'frobnicate'" "$src/tools/netns.sh" frobnicate
expect_usage_error "run needs a command" "$src/tools/netns.sh" run --
expect_usage_error "--bogus" "$logger" --bogus
expect_usage_error "mode" "$logger" --mode fast --lcm-url memq://
expect_usage_error "cannot open URDF" "$logger" --urdf /nonexistent.urdf --lcm-url memq:// --insecure

# A dry run shows the three commands and the namespace without running anything.
rc=0
"$src/tools/launch.sh" --dry-run --netns --build "$build" --mode lockstep --rate 500 --scheme mvn --scenario "$src/scenarios/paper.toml" >"$tmp/out" 2>&1 || rc=$?
if [ "$rc" -ne 0 ] || ! grep -q "^netns:" "$tmp/out" || ! grep -q "^controller:.*--scheme mvn --mode lockstep" "$tmp/out" ||
   ! grep -q "^logger:.*--task-duration 10" "$tmp/out"; then
  echo "FAIL: --dry-run output"; cat "$tmp/out"; fails=$((fails + 1))
else
  echo "ok: --dry-run"
fi

# launch.sh reads the scenario through the controller's parser (lvi_sim --print-scenario): a
# valid TOML q0 spread over lines with comments reaches the plant exactly as written, the same
# start as the controller's (its awk reader of old saw only one-line values and dropped it).
cat >"$tmp/multiline.toml" <<'TOML'
name = "multiline"
scheme = "mvn"  # a comment
duration = 2.5
q0 = [ 0.125,   # joint 1
       0.5, -2.0,
       0.0, 0.25, -0.375 ]
[line]
delta = [0.05, 0.0, 0.0]
TOML
rc=0
"$src/tools/launch.sh" --dry-run --build "$build" --scenario "$tmp/multiline.toml" >"$tmp/raw" 2>&1 || rc=$?
tr -d '\\' <"$tmp/raw" >"$tmp/out"  # the dry run prints the arguments shell-quoted (printf %q)
if [ "$rc" -ne 0 ] || ! grep -q -- "^plant:.* --q0 0.125,0.5,-2,0,0.25,-0.375\( \|$\)" "$tmp/out" ||
   ! grep -q "^controller:.*--scheme mvn" "$tmp/out" || ! grep -q "^logger:.*--task-duration 2.5" "$tmp/out"; then
  echo "FAIL: a multi-line q0 must reach the plant as written"; cat "$tmp/out"; fails=$((fails + 1))
else
  echo "ok: multi-line q0, scheme and duration from the controller's parser"
fi
printf 'name = "broken"\nq0 = [0.1,\n' >"$tmp/broken.toml"
expect_usage_error "broken.toml" "$src/tools/launch.sh" --dry-run --build "$build" --scenario "$tmp/broken.toml"

# The CPU-latency request (common/loop/cpu_latency.h): the flags' bad values, launch.sh's
# passthrough in real time, and the controller's summary key (memq, no plant: it exits 3 after
# the start-up timeout and still prints its summary). The device is writable by root only.
expect_help "--no-cpu-latency-request" "$src/tools/launch.sh" --help
expect_help "--no-cpu-latency-request" "$src/bench/loop/loop_vs_cyclictest.sh" --help
expect_help "--laptop" "$src/bench/loop/cpu_latency_floor.sh" --help
expect_usage_error "--rounds: expected a whole number" "$src/bench/loop/cpu_latency_floor.sh" --rounds 0
expect_usage_error "no lvi_controller in '/nonexistent'" "$src/bench/loop/cpu_latency_floor.sh" --build /nonexistent
expect_usage_error "--cpu-latency-us" "$build/controller/main/lvi_controller" --cpu-latency-us -1
expect_usage_error "--cpu-latency-us" "$build/controller/main/lvi_controller" --cpu-latency-us 1000001
expect_usage_error "--cpu-latency-us: expected a whole number of us" "$build/plant/lvi_plant" --cpu-latency-us -1
held=-1; [ -w /dev/cpu_dma_latency ] && held=0
rc=0
"$src/tools/launch.sh" --dry-run --build "$build" --mode realtime >"$tmp/on" 2>&1 || rc=$?
"$src/tools/launch.sh" --dry-run --build "$build" --mode realtime --no-cpu-latency-request >"$tmp/off" 2>&1 || rc=$?
if [ "$held" -eq 0 ]; then
  grep -q -- "^plant:.*--cpu-latency-us 0" "$tmp/on" && ! grep -q -- "--no-cpu-latency-request" "$tmp/on" || rc=1
else
  grep -q "not writable" "$tmp/on" && grep -q -- "^controller:.*--no-cpu-latency-request" "$tmp/on" || rc=1
fi
grep -q -- "^controller:.*--no-cpu-latency-request" "$tmp/off" && ! grep -q -- "--cpu-latency-us" "$tmp/off" || rc=1
if [ "$rc" -ne 0 ]; then
  echo "FAIL: launch.sh's CPU-latency request in real time"; cat "$tmp/on" "$tmp/off"; fails=$((fails + 1))
else
  echo "ok: launch.sh --dry-run --mode realtime [--no-cpu-latency-request]"
fi
latency_key() {  # latency_key ARGS...: the controller summary's cpu_latency_request_us
  "$build/controller/main/lvi_controller" --lcm-url memq:// --insecure --quiet --startup-timeout 0.05 "$@" 2>/dev/null |
    python3 -c 'import json, sys; print(json.loads(sys.stdin.read())["cpu_latency_request_us"])'
}
got="$(latency_key --mode realtime) $(latency_key --mode realtime --cpu-latency-us 9) $(latency_key --mode realtime --no-cpu-latency-request) $(latency_key --mode lockstep)"
want="$held $([ "$held" -eq 0 ] && echo 9 || echo -1) -1 -1"
if [ "$got" != "$want" ]; then
  echo "FAIL: lvi_controller cpu_latency_request_us: got '$got', want '$want'"; fails=$((fails + 1))
else
  echo "ok: lvi_controller cpu_latency_request_us $got"
fi

[ "$fails" -eq 0 ] || { echo "$fails check(s) failed"; exit 1; }
echo "all checks passed"
