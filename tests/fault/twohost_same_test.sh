#!/usr/bin/env bash
# Two hosts give the same run as one host: the paper's task in lockstep (deterministic) through
# tools/fault/twohost.sh (controller and plant in two namespaces joined by a veth, ttl=1) and
# through tools/launch.sh --netns (one namespace); the logger's EE error max/RMS, torque maxima
# and tick count must be bit-identical. Usage: twohost_same_test.sh BUILD_DIR [SCENARIO]
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="$1"; scenario="${2:-$root/scenarios/paper.toml}"
if [ "$(id -u)" -ne 0 ]; then echo "twohost_same_test.sh: needs root; skipped"; exit 77; fi
out="$build/fault/twohost_same"
rm -rf "$out"; mkdir -p "$out"
"$root/tools/fault/twohost.sh" --build "$build" --out "$out/two" --mode lockstep --scenario "$scenario" --check || exit 1
"$root/tools/launch.sh" --netns --build "$build" --mode lockstep --scenario "$scenario" --out "$out/one" --quiet \
  >"$out/one.log" 2>&1 || { echo "launch.sh failed"; tail -5 "$out/one.log"; exit 1; }
python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
a = json.load(open(f"{out}/two/summary.json")); b = json.load(open(f"{out}/one/summary.json"))
bad = 0
for k in ["ee_error_max_m", "ee_error_rms_m", "max_abs_torque_nm", "ticks", "completed", "limit_violations"]:
    same = a[k] == b[k]
    bad += not same
    print(f"{k}: two hosts {a[k]!r}, one host {b[k]!r} {'same' if same else 'DIFFERENT'}")
sys.exit(1 if bad else 0)
PY
