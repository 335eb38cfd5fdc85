#!/usr/bin/env bash
# ctest: wire_attack_test.sh realtime|unicast BUILD_DIR [--full]. Keyless attacks at the transport
# (docs/SECURITY.md, "Transport-level defences"); exit 77 (skipped) without root.
#
# realtime: two clean real-time runs of tests/fault/short_paper.toml (tools/fault/fault_run.sh
#   --fault none) define the run-to-run noise; then one run under three attackers at once
#   (lvi_fault wire-attack, from 1 s for 3 s): LC03 fragment pairs claiming 200 MB at 200/s on
#   the command channel and at 10 000/s on the state channel, alternating with 65 KB datagrams
#   there (10 000/s), and 100-byte junk at 10 000/s on the command channel; then one run under
#   200 000 distinct channel names (--full: one million) in 3 s. check_wire_attack.py asserts:
#   the plant's loop CPU time per datagram the attack added <= 10 us (against the clean runs:
#   the rejection cost, which preemption cannot inflate), the p99 of the plant's state
#   lateness within 2 x the clean runs', plant late cycles <= 30 (1 % of the attack window: no
#   sustained loss of rate; host stalls of several ms cost clean runs 0-17 periods),
#   controller deadline misses within the clean runs' noise (at most 2 x the larger clean
#   value + 10), no watchdog trip, no plant-missing event, the run completed,
#   EE error <= 1e-4 m, event log < 50 MB; in the names run the resident set of the plant, the
#   controller and the logger grown by < 5 MB per million names (at least 1 MB allowed); and
#   that the attacks arrived and were refused (the transports' fragment and truncation
#   counters), so a quiet result is not an attack that never arrived.
# unicast: two namespaces joined by a veth pair; lvi_plant and lvi_logger run in one (ttl=0),
#   lvi_fault wire-attack sends junk and fragment pairs as unicast to that namespace's veth
#   address on the LCM port from the other. Asserts: neither process read a single datagram.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
what="$1"; build="$2"; full="${3:-}"
if [ "$(id -u)" -ne 0 ]; then echo "wire_attack_test.sh: needs root (network namespaces); skipped"; exit 77; fi
short="$here/short_paper.toml"

case "$what" in
  realtime)
    names=200000; [ "$full" = --full ] && names=1000000
    base="$build/fault/wire_attack"
    for i in 1 2; do
      "$root/tools/fault/fault_run.sh" --fault none --out "$base/clean$i" --build "$build" --scenario "$short" || exit 1
    done
    "$root/tools/fault/fault_run.sh" --fault wire-attack --out "$base/attack" --build "$build" --scenario "$short" \
      --hostile-start 1 --hostile-duration 3 \
      --wire-attack fragments:LVI_COMMAND:200 --wire-attack fragments,big:LVI_STATE:20000 \
      --wire-attack junk:LVI_COMMAND:10000 || exit 1
    # The names: a run of their own (tens of thousands of datagrams a second are a flood of
    # their own; this run measures memory only).
    "$root/tools/fault/fault_run.sh" --fault wire-attack --out "$base/names" --build "$build" --scenario "$short" \
      --hostile-start 1 --hostile-duration 3 --wire-attack "names:LVI_JUNK:$((names / 3 + 1))" || exit 1
    python3 "$here/check_wire_attack.py" realtime "$base" "$names" ;;
  unicast)
    # shellcheck source=tools/netns.sh
    source "$root/tools/netns.sh"
    tmp="$(mktemp -d)"
    a="$(lvi_netns_unique_name)"; b="${a}b"
    va="lviwa$$"; vb="lviwb$$"
    pids=()
    cleanup() {
      for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
      wait 2>/dev/null
      lvi_netns_delete "$a"; lvi_netns_delete "$b"
      [ -n "${KEEP:-}" ] || rm -rf "$tmp"
    }
    trap cleanup EXIT
    lvi_netns_create "$a" || exit 1
    ip netns add "$b" || exit 1
    ip link add "$va" type veth peer name "$vb" || exit 1
    ip link set "$va" netns "$a" && ip link set "$vb" netns "$b" || exit 1
    ip -n "$a" addr add 10.213.9.1/30 dev "$va" && ip -n "$a" link set "$va" up || exit 1
    ip -n "$b" link set lo up && ip -n "$b" addr add 10.213.9.2/30 dev "$vb" && ip -n "$b" link set "$vb" up || exit 1
    url="udpm://239.255.76.67:7667?ttl=0"
    "$build/tools/keygen/lvi_keygen" "$tmp/lvi.key" || exit 1
    ip netns exec "$a" "$build/tools/logger/lvi_logger" --lcm-url "$url" --key-file "$tmp/lvi.key" --out "$tmp/log" \
      --idle-timeout 0 --progress 0 --quiet >"$tmp/logger.out" 2>"$tmp/logger.err" &
    pids+=($!)
    ip netns exec "$a" "$build/plant/lvi_plant" --mode realtime --lcm-url "$url" --key-file "$tmp/lvi.key" \
      >"$tmp/plant.out" 2>"$tmp/plant.err" &
    pids+=($!)
    sleep 0.5
    # The datagrams do reach namespace a: the kernel counts them on its end of the veth.
    rx0="$(ip netns exec "$a" cat "/sys/class/net/$va/statistics/rx_packets")"
    ip netns exec "$b" "$build/tools/fault/lvi_fault" wire-attack --lcm-url "$url" --to 10.213.9.1 \
      --attack junk,fragments --rate 2000 --duration 1 >"$tmp/attack.out" 2>"$tmp/attack.err" || { cat "$tmp/attack.err"; exit 1; }
    rx1="$(ip netns exec "$a" cat "/sys/class/net/$va/statistics/rx_packets")"
    sleep 0.3
    for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
    wait 2>/dev/null
    pids=()
    python3 "$here/check_wire_attack.py" unicast "$tmp" "$((rx1 - rx0))" ;;
  *) echo "wire_attack_test.sh: realtime | unicast" >&2; exit 2 ;;
esac
