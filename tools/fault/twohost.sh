#!/usr/bin/env bash
# Controller and plant on separate "hosts": two network namespaces joined by a veth pair, made
# (and deleted, also on failure or Ctrl-C) by this script. The controller runs in one, the plant
# and the logger in the other; LCM udpm multicast crosses the veth with ttl=1. Nothing else is
# connected to either namespace, so no packet can leave them.
#
#   host "ctl":   lo, vethC 10.213.7.1/30, route 224.0.0.0/4 dev vethC -> lvi_controller
#   host "plant": lo, vethP 10.213.7.2/30, route 224.0.0.0/4 dev vethP -> lvi_plant, lvi_logger
#
# Usage: tools/fault/twohost.sh [--build DIR] [--out DIR] [--mode realtime|lockstep]
#                               [--scenario FILE] [--check] [--timeout S]
#   --check   assert the run: completed, not diverged, EE error <= 1e-3 m, no limit violation,
#             commands crossed (the plant accepted commands of exactly one session)
# Needs root. Exit status: 0 ok, 1 failure, 2 bad usage, 77 not root (skipped).
set -uo pipefail
umask 077  # the run folder, the key and the logs are private
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${LVI_BUILD_DIR:-$root/build}"; out=""; mode=realtime; scenario="$root/scenarios/paper.toml"
check=0; timeout_s=60
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) sed -n '2,16p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --build) build="${2:?--build needs a value}"; shift 2 ;;
    --out) out="${2:?--out needs a value}"; shift 2 ;;
    --mode) mode="${2:?--mode needs a value}"; shift 2 ;;
    --scenario) scenario="${2:?--scenario needs a value}"; shift 2 ;;
    --timeout) timeout_s="${2:?--timeout needs a value}"; shift 2 ;;
    --check) check=1; shift ;;
    *) echo "twohost.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
case "$mode" in realtime|lockstep) ;; *) echo "twohost.sh: --mode: expected realtime or lockstep, got '$mode'" >&2; exit 2 ;; esac
[ -f "$scenario" ] || { echo "twohost.sh: --scenario: no such file '$scenario'" >&2; exit 2; }
if [ "$(id -u)" -ne 0 ]; then echo "twohost.sh: needs root (network namespaces); skipped"; exit 77; fi
for b in plant/lvi_plant controller/main/lvi_controller tools/logger/lvi_logger tools/fault/lvi_fault tools/keygen/lvi_keygen; do
  [ -x "$build/$b" ] || { echo "twohost.sh: missing $build/$b (build first)" >&2; exit 2; }
done
[ -n "$out" ] || out="$build/runs/twohost-$(date -u +%Y%m%dT%H%M%SZ)"
mkdir -p "$out"; rm -f "$out"/summary.json "$out"/*.out "$out"/*.err "$out/lvi.key"
# One fresh key for this run, for both hosts (on real hosts: made for the run, copied to each
# with mode 0600, deleted after it); deleted when this script ends.
"$build/tools/keygen/lvi_keygen" "$out/lvi.key" 2>/dev/null || { echo "twohost.sh: cannot make a key in $out" >&2; exit 2; }
key=(--key-file "$out/lvi.key")

tag="$$$RANDOM"; tag="${tag: -6}"
nsc="lvi-ctl-$tag"; nsp="lvi-plant-$tag"; vc="lvC$tag"; vp="lvP$tag"
url="udpm://239.255.76.67:7667?ttl=1"
pids=()
cleanup() {
  trap - EXIT INT TERM
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
  sleep 0.3
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null; done
  wait 2>/dev/null
  for n in "$nsc" "$nsp"; do
    for p in $(ip netns pids "$n" 2>/dev/null); do kill -KILL "$p" 2>/dev/null; done
    ip netns delete "$n" 2>/dev/null
  done
  ip link delete "$vc" 2>/dev/null || true
  rm -f "$out/lvi.key"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

set -e
ip netns add "$nsc"
ip netns add "$nsp"
ip link add "$vc" type veth peer name "$vp"
ip link set "$vc" netns "$nsc"
ip link set "$vp" netns "$nsp"
for side in "$nsc:$vc:10.213.7.1" "$nsp:$vp:10.213.7.2"; do
  IFS=: read -r n dev addr <<<"$side"
  ip -n "$n" link set lo up
  ip -n "$n" addr add "$addr/30" dev "$dev"
  ip -n "$n" link set "$dev" multicast on
  ip -n "$n" link set "$dev" up
  ip -n "$n" route add 224.0.0.0/4 dev "$dev"
done
set +e
echo "twohost.sh: namespaces $nsc (controller) and $nsp (plant, logger), veth $vc <-> $vp, LCM $url"
ip -n "$nsc" -brief addr >"$out/net_ctl.txt"; ip -n "$nsp" -brief addr >"$out/net_plant.txt"
ip -n "$nsc" route >>"$out/net_ctl.txt"; ip -n "$nsp" route >>"$out/net_plant.txt"

# shellcheck source=tools/scenario_settings.sh
source "$root/tools/scenario_settings.sh"
lvi_scenario_load "$build/tools/lvi_sim/lvi_sim" "$scenario" || exit 2
q0="$(lvi_scenario_get q0)"; dur="$(lvi_scenario_get duration)"
# SCHED_FIFO priority 20 when allowed, as in tools/fault/fault_run.sh.
rt=(); if chrt -f 20 true 2>/dev/null; then rt=(chrt -f 20); fi

ip netns exec "$nsp" "${rt[@]}" "$build/tools/logger/lvi_logger" --lcm-url "$url" --out "$out" --scenario twohost \
  --mode "$mode" --idle-timeout 2.0 --progress 0 ${dur:+--task-duration "$dur"} "${key[@]}" >"$out/logger.out" 2>"$out/logger.err" &
pids+=($!); lpid=$!
for _ in $(seq 50); do grep -q listening "$out/logger.out" "$out/logger.err" 2>/dev/null && break; sleep 0.1; done
ip netns exec "$nsp" "${rt[@]}" "$build/plant/lvi_plant" --mode "$mode" --lcm-url "$url" ${q0:+--q0 "$q0"} "${key[@]}" \
  >"$out/plant.out" 2>"$out/plant.err" &
pids+=($!); ppid_=$!
sleep 0.3
ip netns exec "$nsc" "${rt[@]}" "$build/controller/main/lvi_controller" --scenario "$scenario" --mode "$mode" \
  --lcm-url "$url" --quiet "${key[@]}" >"$out/controller.out" 2>"$out/controller.err" &
pids+=($!); cpid=$!
i=0
while kill -0 "$cpid" 2>/dev/null && [ $i -lt $((timeout_s * 10)) ]; do sleep 0.1; i=$((i + 1)); done
crc=0; if kill -0 "$cpid" 2>/dev/null; then crc=timeout; else wait "$cpid" || crc=$?; fi
kill -TERM "$ppid_" 2>/dev/null; wait "$ppid_" 2>/dev/null
for _ in $(seq 50); do kill -0 "$lpid" 2>/dev/null || break; sleep 0.1; done
kill -TERM "$lpid" 2>/dev/null; wait "$lpid" 2>/dev/null
echo "twohost.sh: controller exit $crc; outputs in $out"
[ "$check" -eq 1 ] || exit 0

python3 - "$out" "$crc" <<'EOF'
import json, sys
out, crc = sys.argv[1], sys.argv[2]
s = json.load(open(f"{out}/summary.json"))
plant = [json.loads(l) for l in open(f"{out}/plant.out") if l.startswith("{")][-1]
checks = [
    ("controller exit", crc, crc == "0"),
    ("completed", s["completed"], s["completed"] is True),
    ("diverged", s["diverged"], s["diverged"] is False),
    ("ee_error_max_m", s["ee_error_max_m"], s["ee_error_max_m"] <= 1e-3),
    ("limit violations", s["limit_violations"], all(v == 0 for v in s["limit_violations"].values())),
    ("plant accepted commands", plant["accepted"], plant["accepted"] > 1000),
    ("plant sessions", plant["sessions"], plant["sessions"] == 1),
]
print(f"solver_status_counts {json.dumps(s['solver_status_counts'])}, messages_lost {s['messages_lost']}, deadline_misses {s['deadline_misses']}, "
      f"latency_us {json.dumps(s['timing_us']['latency'])}")
bad = [c for c in checks if not c[2]]
for name, v, ok in checks:
    print(f"{name}: {v} {'ok' if ok else 'FAILED'}")
sys.exit(1 if bad else 0)
EOF
