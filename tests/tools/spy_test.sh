#!/usr/bin/env bash
# tools/spy.sh under Xvfb inside a fresh network namespace, with stand-in publishers on the three
# lvi channels: lcm-spy must load the four lvi types from the jar and run without a Java
# exception. Needs root, xvfb-run and a JDK; ctest label "netns".
# Usage: spy_test.sh SOURCE_DIR BUILD_DIR LVI_FAKE_PEER
set -uo pipefail
src="$1"
build="$2"
fake="$3"
[ "$(id -u)" -eq 0 ] || { echo "SKIP: needs root"; exit 77; }
command -v xvfb-run >/dev/null || { echo "SKIP: xvfb-run not installed (tools/install-deps.sh)"; exit 77; }
command -v java >/dev/null || { echo "SKIP: java not installed"; exit 77; }
[ -f "$build/lcmtypes/lvi_lcmtypes.jar" ] || { echo "SKIP: no types jar in $build/lcmtypes"; exit 77; }
out="$(mktemp)"
trap 'rm -f "$out"' EXIT

url='udpm://239.255.76.67:7667?ttl=0'
# shellcheck disable=SC2016
"$src/tools/netns.sh" run -- bash -c '
  "$1" --role plant --lcm-url "$4" >/dev/null & p=$!
  "$1" --role controller --ticks 100000000 --lcm-url "$4" >/dev/null & c=$!
  timeout 12 xvfb-run -a "$2/tools/spy.sh" --build "$3" --lcm-url "$4" >"$5" 2>&1
  kill $p $c; wait' _ "$fake" "$src" "$build" "$url" "$out"
cat "$out"
grep -q "Found 4 LCM types" "$out" || { echo "FAIL: lcm-spy did not report the 4 lvi types"; exit 1; }
if grep -q "Exception" "$out"; then echo "FAIL: lcm-spy raised an exception"; exit 1; fi
echo "ok: lcm-spy loaded the lvi types"
