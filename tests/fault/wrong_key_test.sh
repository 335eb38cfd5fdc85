#!/usr/bin/env bash
# A controller given another key than the plant's: lvi_controller sees states whose MAC does
# not verify and none that does, and exits 2 with one line that says so; the plant applies
# nothing (it stays waiting); a logger with the wrong key records the traffic but counts every
# message as unauthenticated. Runs in a network namespace it creates and deletes (needs root).
# Usage: wrong_key_test.sh BUILD_DIR
set -uo pipefail
build="$1"
lvi_test_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
root="$lvi_test_root"
# shellcheck source=tests/fault/netns_test_lib.sh
source "$root/tests/fault/netns_test_lib.sh"
"$build/tools/keygen/lvi_keygen" "$tmp/a.key" 2>/dev/null
"$build/tools/keygen/lvi_keygen" "$tmp/b.key" 2>/dev/null
ip netns exec "$ns" "$build/plant/lvi_plant" --mode realtime --lcm-url "$url" --key-file "$tmp/a.key" \
  --duration 4 >"$tmp/plant.out" 2>"$tmp/plant.err" &
pids+=($!)
ip netns exec "$ns" "$build/tools/logger/lvi_logger" --lcm-url "$url" --key-file "$tmp/b.key" --quiet \
  --duration 2 --summary "$tmp/summary.json" >/dev/null 2>"$tmp/logger.err" &
pids+=($!); lpid=$!
sleep 0.3
rc=0
ip netns exec "$ns" "$build/controller/main/lvi_controller" --mode realtime --lcm-url "$url" \
  --key-file "$tmp/b.key" --startup-timeout 1 --quiet >"$tmp/ctl.out" 2>"$tmp/ctl.err" || rc=$?
wait "$lpid" 2>/dev/null
fails=0
check() { if eval "$2"; then echo "ok: $1"; else echo "FAIL: $1"; fails=$((fails + 1)); fi; }
check "controller exit 2 (rc=$rc)" '[ "$rc" -eq 2 ]'
check "one stderr line: $(head -c 300 "$tmp/ctl.err")" '[ "$(wc -l <"$tmp/ctl.err")" -eq 1 ]'
check "it names the key" 'grep -q "wrong --key-file" "$tmp/ctl.err"'
python3 - "$tmp/summary.json" <<'PY' || fails=$((fails + 1))
import json, sys
s = json.load(open(sys.argv[1]))
ok = s["unauthenticated_by_reason"]["bad_mac"] > 100 and s["messages"]["states_received"] == 0 \
     and s["channels"]["LVI_STATE"]["unauthenticated"] == s["channels"]["LVI_STATE"]["received"]
print(("ok" if ok else "FAIL") + ": logger with the wrong key: unauthenticated", s["unauthenticated_by_reason"],
      "states received", s["messages"]["states_received"])
sys.exit(0 if ok else 1)
PY
[ "$fails" -eq 0 ]
