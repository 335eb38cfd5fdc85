#!/usr/bin/env python3
"""Assertions of tests/fault/wire_attack_test.sh (docs/SECURITY.md, "Transport-level defences").

  check_wire_attack.py realtime BASE NAMES   BASE/clean1, BASE/clean2, BASE/attack (fault_run.sh)
  check_wire_attack.py unicast DIR VETH_RX   DIR: plant.out, log/summary.json; VETH_RX: packets
                                             the veth counted in the plant's namespace

Every figure is printed with its bound; exit 1 when any check fails.
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_fault import last_json_line  # noqa: E402

failures = []


def check(name, value, ok, bound):
    print(f"  {'ok  ' if ok else 'FAIL'} {name} = {value} (bound {bound})")
    if not ok:
        failures.append(name)


def run_figures(d):
    plant = last_json_line(os.path.join(d, "plant.out")) or {}
    ctrl = last_json_line(os.path.join(d, "controller.out")) or {}
    with open(os.path.join(d, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(d, "fault.json")) as f:
        fault = json.load(f)
    log = os.path.join(d, "events.lcmlog")
    return {
        "late_cycles": plant.get("late_cycles", -1),
        "plant_cpu_s": plant.get("cpu_seconds", -1.0),
        "plant_state_late_p99_us": (plant.get("state_late_us") or {}).get("p99", -1.0),
        "watchdog_trips": plant.get("watchdog_trips", -1),
        "deadline_misses": ctrl.get("deadline_misses", -1),
        "plant_missing_events": ctrl.get("plant_missing_events", -1),
        "exit": ctrl.get("exit", "?"),
        "completed": summary.get("completed", False),
        "ee_error_max_m": summary.get("ee_error_max_m"),
        "log_bytes": os.path.getsize(log) if os.path.exists(log) else -1,
        "plant_transport": plant.get("transport"),
        "ctrl_transport": ctrl.get("transport"),
        "logger_transport": summary.get("transport"),
        "fault": fault,
    }


def realtime(base, names):
    clean = [run_figures(os.path.join(base, f"clean{i}")) for i in (1, 2)]
    att = run_figures(os.path.join(base, "attack"))
    print("wire attack, real time: clean runs", [(c["late_cycles"], c["deadline_misses"]) for c in clean],
          "(late cycles, deadline misses)")
    for c in clean:
        check("clean run completed", c["completed"], c["completed"] is True, True)
    # What the flood costs the plant, measured where scheduling noise cannot reach it: the CPU
    # time of the plant's loop thread (not advanced while the thread waits for a CPU) per
    # datagram the attack added to its socket, against the clean runs. The defences reject a
    # datagram in about 1-3 us; the unprotected path hashed 200 MB reassemblies (0.4-0.6 s each).
    extra = att["plant_transport"] and att["plant_transport"].get("datagrams", 0) - max(
        (c["plant_transport"] or {}).get("datagrams", 0) for c in clean)
    extra = max(1, extra or 0)
    cost_us = 1e6 * (att["plant_cpu_s"] - max(c["plant_cpu_s"] for c in clean)) / extra
    check("plant CPU per attack datagram (us)", round(cost_us, 2), cost_us <= 10.0,
          f"<= 10 us ({extra} datagrams more than the clean runs)")
    # The flood does not delay the plant's cycles: the p99 of its state publication lateness
    # (drain of the socket + step + publish, over ~6 900 cycles) within twice the clean runs'.
    p99 = att["plant_state_late_p99_us"]
    p99_bound = 2 * max(c["plant_state_late_p99_us"] for c in clean)
    check("attack plant state lateness p99 (us)", p99, 0 <= p99 <= p99_bound, f"<= {p99_bound} (2 x max clean)")
    # Late cycles are whole periods lost, and on this 2-core machine they come from a few
    # multi-ms stalls of the host that the clean runs have too (wake-up late by up to 9 ms:
    # 0-8 periods lost per clean run; docs/SECURITY.md): a count that no two clean runs bound.
    # Here it guards against a sustained loss of rate: at most 1 % of the attack's 3 000
    # periods (the unprotected path lost 10 002).
    check("attack late_cycles", att["late_cycles"], 0 <= att["late_cycles"] <= 30,
          "<= 30 (1 % of the attack window; the per-cycle claims are the two checks above)")
    noise = 2 * max(c["deadline_misses"] for c in clean) + 10
    check("attack deadline_misses", att["deadline_misses"], 0 <= att["deadline_misses"] <= noise,
          f"<= {noise} (2 x max clean + 10)")
    # The plant trips its watchdog once at the end of every run (the controller has finished and
    # the plant is stopped some 100 ms later): none beyond the clean runs' count.
    trips = max(c["watchdog_trips"] for c in clean)
    check("attack watchdog_trips", att["watchdog_trips"], 0 <= att["watchdog_trips"] <= min(trips, 1),
          f"<= {min(trips, 1)} (the clean runs' end-of-run trip)")
    check("attack plant_missing_events", att["plant_missing_events"], att["plant_missing_events"] == 0, 0)
    check("attack controller exit", att["exit"], att["exit"] == "completed", "completed")
    check("attack logger completed", att["completed"], att["completed"] is True, True)
    ee = att["ee_error_max_m"]
    check("attack ee_error_max_m", ee, ee is not None and ee <= 1e-4, "<= 1e-4")
    check("attack event log bytes", att["log_bytes"], 0 < att["log_bytes"] < 50e6, "< 50 MB")
    # Memory: resident set before and after the names attacker ran.
    nm = run_figures(os.path.join(base, "names"))
    rss = nm["fault"].get("rss_kb", {})
    sent = {}
    for a in (att["fault"].get("attacks", []) or []) + (nm["fault"].get("attacks", []) or []):
        for k, v in ((a or {}).get("wire_attack", {}).get("sent", {}) or {}).items():
            sent[k] = sent.get(k, 0) + v
    distinct = min(sent.get("names", 0), names)
    bound_kb = max(1024, 5120 * distinct / 1e6)
    # The sender is paced by the machine (53 000 to 95 000 of 200 000 sent in its window here): a
    # tenth of the request is still enough for the bound to tell (LCM's own receive path kept
    # ~150 bytes per name: 20 000 names = 3 MB > the 1 MB floor).
    check("names sent (distinct)", distinct, distinct >= names // 10, f">= {names // 10}")
    for p in ("plant", "controller", "logger"):
        b, a = rss.get("before", {}).get(p, 0), rss.get("after", {}).get(p, 0)
        check(f"{p} RSS growth kB", a - b, b > 0 and a > 0 and a - b < bound_kb,
              f"< {bound_kb:.0f} kB (5 MB per million names)")
    # The attack arrived and was refused at the transport.
    pt, ct, lt = att["plant_transport"] or {}, att["ctrl_transport"] or {}, att["logger_transport"] or {}
    check("plant fragments refused", pt.get("fragments_refused"), (pt.get("fragments_refused") or 0) > 0, "> 0")
    check("controller fragments refused", ct.get("fragments_refused"), (ct.get("fragments_refused") or 0) > 0, "> 0")
    check("controller 65 KB datagrams truncated", ct.get("truncated"), (ct.get("truncated") or 0) > 0, "> 0")
    check("logger fragments refused", lt.get("fragments_refused"), (lt.get("fragments_refused") or 0) > 0, "> 0")
    print("  sent:", sent)


def unicast(d, veth_rx):
    plant = last_json_line(os.path.join(d, "plant.out")) or {}
    with open(os.path.join(d, "log", "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(d, "attack.out")) as f:
        attack = json.loads(f.read().strip().splitlines()[-1])["wire_attack"]
    sent = sum(attack.get("sent", {}).values())
    print("wire attack, unicast over a veth: sent", attack.get("sent"), "veth rx packets", veth_rx)
    check("datagrams sent", sent, sent > 100, "> 100")
    check("veth received them", veth_rx, veth_rx >= sent, f">= {sent}")
    check("plant command messages read", plant.get("received"), plant.get("received") == 0, 0)
    check("plant unauthenticated", plant.get("unauthenticated"), plant.get("unauthenticated") == 0, 0)
    pt = plant.get("transport") or {}
    check("plant datagrams read", pt.get("datagrams"), pt.get("datagrams") is not None and
          pt.get("datagrams") == pt.get("delivered", -1) + pt.get("other_channel", -1), "only its own states, looped back")
    check("plant fragments seen", pt.get("fragments_refused"), pt.get("fragments_refused") == 0, 0)
    lt = summary.get("transport") or {}
    check("logger fragments seen", lt.get("fragments_refused"), lt.get("fragments_refused") == 0, 0)
    check("logger junk read (LVI_COMMAND)", summary.get("channels", {}).get("LVI_COMMAND", {}).get("received"),
          summary.get("channels", {}).get("LVI_COMMAND", {}).get("received") == 0, 0)
    check("logger unauthenticated", summary.get("unauthenticated_messages"),
          summary.get("unauthenticated_messages") == 0, 0)


if __name__ == "__main__":
    if sys.argv[1] == "realtime":
        realtime(sys.argv[2], int(sys.argv[3]))
    else:
        unicast(sys.argv[2], int(sys.argv[3]))
    if failures:
        print("FAILED:", ", ".join(failures))
        sys.exit(1)
    print("all checks passed")
