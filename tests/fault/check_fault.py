#!/usr/bin/env python3
"""Assertions of the scripted fault tests on the outputs of tools/fault/fault_run.sh.

Usage: check_fault.py FAULT OUT_DIR [--drop P]
Reads OUT_DIR/fault.json, analyze.json (lvi_fault analyze of the logger's event log),
summary.json (the logger's), plant.out (the plant's counters, last JSON line) and
controller*.out (the controller's summary). Prints every figure it checks, one per line, and
exits 1 on the first failed bound (after printing all of them). The bounds are the ones stated
in docs/RELIABILITY.md.
"""
import json
import os
import sys
import tomllib

# Stated bounds (docs/RELIABILITY.md).
WATCHDOG_MS = 20.0 + 1.0 + 0.5        # 20 ms watchdog + one 1 ms plant step (+ rounding)
TAKEOVER_JUMP_NM = 10.0               # restarted controller's first torque vs the hold torque
END_POINT_M = 1e-3                    # restarted task ends at the original end point
# The resumed line starts at fk(q) of the state --resume waited for; the first resumed tick comes
# 1-6 plant steps later and the arm still creeps in safe mode (damping decays the velocity it had
# at the kill: ~0.01-0.02 rad/s left after 1 s), so its measured EE position is 1e-5-1e-4 m away.
RESUME_START_M = 1e-3
PLANT_SILENCE_STOP_MS = 150.0         # controller stops commanding after the last state
PLANT_SILENCE_EXIT_S = 1.6            # state timeout 0.1 s + grace 1.0 s + process exit
EE_ERROR_DROP_M = 1e-3                # EE error bound with 1 % / 5 % loss
EE_ERROR_IMPOSTOR_M = 1e-3            # EE error bound with an impostor on the channel
EE_ERROR_HOSTILE_M = 1e-4             # hostile traffic without the key: the paper's bound
# Replays (docs/SECURITY.md, "Sessions and freshness"): a recorder without the key replays genuine
# states. Lost messages on this host's loopback without any replay are 0-4 in a run; one replayed
# seq-0 state counted as a plant restart adds the run's whole seq count (>= 1000) to the loss.
REPLAY_LOST_MAX = 20

failures = []


def check(name, value, ok, bound):
    print(f"{name}: {value} (bound {bound}) {'ok' if ok else 'FAILED'}")
    if not ok:
        failures.append(name)


def dist(a, b):
    return sum((x - y) ** 2 for x, y in zip(a, b)) ** 0.5


def load(path):
    with open(path) as f:
        return json.load(f)


def last_json_line(path):
    if not os.path.exists(path):
        return None
    obj = None
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line.startswith("{"):
                try:
                    obj = json.loads(line)
                except ValueError:
                    pass
    return obj


def main():
    if len(sys.argv) < 3:
        print("usage: check_fault.py FAULT OUT_DIR [--drop P]", file=sys.stderr)
        return 2
    fault, out = sys.argv[1], sys.argv[2]
    facts = load(os.path.join(out, "fault.json"))
    an = load(os.path.join(out, "analyze.json"))
    summ = load(os.path.join(out, "summary.json"))
    plant = last_json_line(os.path.join(out, "plant.out"))
    ctrl = last_json_line(os.path.join(out, "controller.out"))
    print(json.dumps(facts))
    lim = summ["limit_violations"]

    if fault == "kill-controller":
        tr = an["safe_transitions"]
        check("safe_transitions", len(tr), len(tr) >= 1, ">= 1")
        if tr:
            check("safe_after_last_applied_command_ms (plant time)", tr[0]["since_last_applied_command_ms"],
                  tr[0]["since_last_applied_command_ms"] <= WATCHDOG_MS, f"<= {WATCHDOG_MS}")
            print(f"safe_after_last_command_received_ms (wall): {tr[0]['since_last_command_received_ms']:.2f}")
        check("position_limit_max_excess_rad", an["position_limit_max_excess_rad"],
              an["position_limit_max_excess_rad"] <= 1e-9, "<= 1e-9")
        check("logger position violations", lim["position"], lim["position"] == 0, "== 0")
        check("plant watchdog_trips", plant["watchdog_trips"], plant["watchdog_trips"] >= 1, ">= 1")
        # The logger's summary reports the plant's own count from its states (joint_state_t).
        lw = summ.get("plant_watchdog_trips")
        check("logger plant_watchdog_trips", lw, lw is not None and 1 <= lw <= plant["watchdog_trips"],
              ">= 1 and <= the plant's own count")
        check("plant sessions", plant["sessions"], plant["sessions"] == 2, "== 2")
        tk = an["takeovers"]
        check("takeovers", len(tk), len(tk) == 1, "== 1")
        if tk:
            check("takeover max_abs_jump_nm", tk[0]["max_abs_jump_nm"],
                  tk[0]["max_abs_jump_nm"] <= TAKEOVER_JUMP_NM, f"<= {TAKEOVER_JUMP_NM}")
        check("restarted controller exit", facts.get("controller2_status"),
              facts.get("controller2_status") == "0", '"0" (task finished)')
        # lvi_controller --resume planned the rest of the line (its summary's "resume" object).
        # The original end point is recomputed here without the resume code: the first session's
        # reference at t = 0 (its line start) plus the scenario file's line.delta.
        res = facts.get("resume")
        check("restarted controller's resume plan", bool(res), bool(res), "present in its summary")
        sess = an["sessions"]
        with open(facts["scenario"], "rb") as f:
            scen = tomllib.load(f)
        delta = scen["line"]["delta"]
        start0 = scen["line"].get("start", "fk")
        if start0 == "fk":
            start0 = sess[0].get("first_ee_reference_m") if sess else None
        end = [a + b for a, b in zip(start0, delta)] if start0 else [float("inf")] * 3
        last = an["ee_position_last_m"]
        d = dist(end, last) if last else float("inf")
        check("distance to the original end point_m", d, d <= END_POINT_M, f"<= {END_POINT_M}")
        if res:
            check("resume end vs original end (start0 + delta)_m", dist(res["end"], end),
                  dist(res["end"], end) <= 1e-9, "<= 1e-9")
            length0 = dist(delta, [0.0, 0.0, 0.0])
            expected = max(1.0, scen["duration"] * res["remaining_m"] / length0) if length0 > 0 else 1.0
            check("resume duration_s", res["duration"], abs(res["duration"] - expected) <= 1e-9,
                  f"max(1, T * remaining / L) = {expected:.6f}")
            if len(sess) == 2 and "first_ee_position_m" in sess[1]:
                # The line starts where the arm was held (fk of the q measured before the first tick).
                if "first_state_seq" in sess[1]:
                    print(f"first resumed tick answered state {sess[1]['first_state_seq']}, "
                          f"{sess[1]['first_state_seq'] - res['state_seq']} plant steps after the state "
                          f"--resume planned from")
                ds = dist(res["start"], sess[1]["first_ee_position_m"])
                check("resume start vs EE position at the first resumed tick_m", ds, ds <= RESUME_START_M,
                      f"<= {RESUME_START_M}")
                de = dist(sess[1]["last_ee_reference_m"], res["end"])
                check("resumed session's last reference vs resume end_m", de, de <= 1e-9, "<= 1e-9")
        if len(sess) == 2:
            print(f"second session: max_tau_step_first_100_nm {sess[1]['max_tau_step_first_100_nm']:.3f}, "
                  f"first session max_tau_step_nm {sess[0]['max_tau_step_nm']:.3f}")
    elif fault == "replay-resume":
        # The controller is killed, a recorder replays this run's genuine states (seq 0 and 300,
        # 20 copies per ms) while it restarts with --resume: it must plan from the arm's real state.
        rep = (facts.get("replayer") or {}).get("replay", {})
        ctrl2 = last_json_line(os.path.join(out, "controller2.out")) or {}
        res = facts.get("resume") or {}
        print(f"replayer: {json.dumps(rep)}")
        check("replayed copies sent", rep.get("sent", 0), rep.get("sent", 0) > 1000, "> 1000")
        check("restarted controller exit", facts.get("controller2_status"),
              facts.get("controller2_status") == "0", '"0" (task finished)')
        seq_kill_min = int(900 * float(facts.get("kill_at_s", 2.0)))
        check("state seq --resume planned from", res.get("state_seq"),
              (res.get("state_seq") or -1) >= max(seq_kill_min, rep.get("seq_last", 0) + 1),
              f">= {max(seq_kill_min, rep.get('seq_last', 0) + 1)} (after the kill, not a replayed one)")
        wc = ctrl2.get("rejected", {}).get("wrong_challenge", 0)
        check("replayed states the resumed controller rejected (wrong_challenge)", wc, wc > 0, "> 0")
        check("resumed controller max_ee_error_m", ctrl2.get("max_ee_error"),
              (ctrl2.get("max_ee_error") if ctrl2.get("max_ee_error") is not None else 1e9) <= EE_ERROR_HOSTILE_M,
              f"<= {EE_ERROR_HOSTILE_M}")
        check("limit violations", lim, all(v == 0 for v in lim.values()), "all 0")
        check("logger plant_restarts", summ["messages"]["plant_restarts"], summ["messages"]["plant_restarts"] == 0, "== 0 (one plant run)")
        check("logger messages_lost", summ["messages_lost"], summ["messages_lost"] <= REPLAY_LOST_MAX,
              f"<= {REPLAY_LOST_MAX}")
        check("logger states_out_of_order (the replays)", summ["messages"]["states_out_of_order"],
              summ["messages"]["states_out_of_order"] > 0, "> 0")
    elif fault == "replay-run":
        # A recording of an earlier run with the same key, replayed at a fresh start.
        rep = (facts.get("replayer") or {}).get("replay", {})
        print(f"replayer: {json.dumps(rep)}")
        check("replayed states sent", rep.get("sent", 0), rep.get("sent", 0) > 1000, "> 1000")
        check("controller exit", facts["controller_status"], facts["controller_status"] == "0", '"0"')
        # A replayed state accepted first would lock the controller on the earlier plant run and
        # every genuine state would then be wrong_plant; one accepted later would be wrong_plant.
        check("controller states rejected wrong_plant", ctrl["rejected"]["wrong_plant"],
              ctrl["rejected"]["wrong_plant"] == 0, "== 0 (no replayed state accepted)")
        check("controller states rejected wrong_challenge (the replays)", ctrl["rejected"].get("wrong_challenge", 0),
              ctrl["rejected"].get("wrong_challenge", 0) > 1000, "> 1000")
        check("completed", summ["completed"], summ["completed"] is True, "true")
        check("ee_error_max_m", summ["ee_error_max_m"], summ["ee_error_max_m"] <= EE_ERROR_HOSTILE_M,
              f"<= {EE_ERROR_HOSTILE_M}")
        check("limit violations", lim, all(v == 0 for v in lim.values()), "all 0")
        check("logger plant_restarts", summ["messages"]["plant_restarts"], summ["messages"]["plant_restarts"] == 0, "== 0")
        check("logger states_replayed", summ["messages"].get("states_replayed"), (summ["messages"].get("states_replayed") or 0) > 1000,
              "> 1000 (recognised as an earlier run)")
        check("logger messages_lost", summ["messages_lost"], summ["messages_lost"] <= REPLAY_LOST_MAX,
              f"<= {REPLAY_LOST_MAX}")
    elif fault == "kill-plant":
        check("controller exit status", facts["controller_status"], facts["controller_status"] == "3",
              '"3" (plant missing)')
        check("controller_exit_after_kill_s", facts["controller_exit_after_kill_s"],
              facts["controller_exit_after_kill_s"] <= PLANT_SILENCE_EXIT_S, f"<= {PLANT_SILENCE_EXIT_S}")
        check("commands_after_last_state_ms", an["commands_after_last_state_ms"],
              an["commands_after_last_state_ms"] <= PLANT_SILENCE_STOP_MS, f"<= {PLANT_SILENCE_STOP_MS}")
        check("controller summary exit", ctrl and ctrl["exit"], bool(ctrl) and ctrl["exit"] == "plant_missing",
              "plant_missing")
        err = open(os.path.join(out, "controller.err")).read()
        check("controller reported it on stderr", "plant" in err.lower(), "plant" in err.lower(), "mentions the plant")
    elif fault == "drop":
        relay = last_json_line(os.path.join(out, "relay.out"))
        dropped = sum(v["dropped"] for v in relay["relay"].values())
        lost = summ["messages_lost"]
        print(f"relay: {json.dumps(relay)}")
        check("controller exit", facts["controller_status"], facts["controller_status"] == "0", '"0"')
        check("completed", summ["completed"], summ["completed"] is True, "true")
        check("messages dropped by the relay", dropped, dropped > 0, "> 0")
        check("logger messages_lost vs relay dropped", f"{lost} vs {dropped}",
              dropped - 4 <= lost <= dropped, "dropped-4 <= lost <= dropped")
        check("ee_error_max_m", summ["ee_error_max_m"], summ["ee_error_max_m"] <= EE_ERROR_DROP_M,
              f"<= {EE_ERROR_DROP_M}")
        check("limit violations", lim, all(v == 0 for v in lim.values()), "all 0")
    elif fault == "impostor":
        # A second controller without the key: every one of its commands fails the MAC check,
        # is dropped before any field is read and never reaches the session rules.
        imp = facts["impostor"]["impostor"]
        unauth = plant["unauthenticated_by_reason"]["unsigned"]
        check("impostor commands sent", imp["sent"], imp["sent"] > 0, "> 0")
        check("plant dropped unsigned", f"{unauth} of {imp['sent']}",
              imp["sent"] * 0.98 <= unauth <= imp["sent"], ">= 98 % of sent, <= sent")
        check("plant rejected (authenticated) commands", plant["rejected"], plant["rejected"] == 0, "== 0")
        sessions = {k: v for k, v in an["states_by_active_session"].items() if k != "0"}
        check("sessions ever in force", list(sessions), len(sessions) == 1, "only the genuine one")
        check("plant sessions", plant["sessions"], plant["sessions"] == 1, "== 1")
        # The logger verifies too: the impostor's commands (80 N*m on every joint, over joints
        # 4-6's limits) are counted as unauthenticated and never reach the metrics.
        lu = summ["channels"]["LVI_COMMAND"]["unauthenticated"]
        check("logger unauthenticated commands", f"{lu} of {imp['sent']}",
              imp["sent"] * 0.98 <= lu <= imp["sent"], ">= 98 % of sent, <= sent")
        check("logger foreign_session_commands", summ.get("foreign_session_commands"),
              summ.get("foreign_session_commands") == 0, "== 0 (none authenticated)")
        check("logger torque violations", lim["torque"], lim["torque"] == 0, "== 0 (impostor not applied)")
        check("logger command sessions", summ["messages"]["command_sessions"],
              summ["messages"]["command_sessions"] == 1, "== 1")
        check("ee_error_max_m", summ["ee_error_max_m"], summ["ee_error_max_m"] <= EE_ERROR_IMPOSTOR_M,
              f"<= {EE_ERROR_IMPOSTOR_M}")
        check("controller exit", facts["controller_status"], facts["controller_status"] == "0", '"0"')
    elif fault == "bad-commands":
        inj = last_json_line(os.path.join(out, "injector.out"))
        sent = inj["sent"]
        by = plant["rejected_by_reason"]
        print(f"injector: {json.dumps(inj)}")
        check("plant alive after the bad commands", facts["plant_alive_after"], facts["plant_alive_after"] is True, "true")
        check("plant exit on SIGTERM", facts["plant_status"], facts["plant_status"] == "0", '"0"')
        check("rejected joint_count", by["joint_count"], by["joint_count"] == sent["joint_count"], sent["joint_count"])
        nf = sent["nan"] + sent["inf"]
        check("rejected non_finite", by["non_finite"], by["non_finite"] == nf, nf)
        ws = sent["session_zero"] + sent["foreign_session"]
        check("rejected wrong_session", by["wrong_session"], by["wrong_session"] == ws, ws)
        check("rejected duplicate_seq", by["duplicate_seq"], by["duplicate_seq"] == sent["duplicate_seq"], sent["duplicate_seq"])
        check("rejected stale_seq", by["stale_seq"], by["stale_seq"] == sent["stale_seq"], sent["stale_seq"])
        mal = (sent["truncated"] + sent["fingerprint"] + sent["length_lie"] + sent["garbage"]
               + sent["length_negative"])
        check("malformed", plant["malformed"], plant["malformed"] == mal, mal)
        check("handler_errors", plant["handler_errors"], plant["handler_errors"] == 0, 0)
        check("huge torque: saturated steps", plant["saturated_steps"], plant["saturated_steps"] >= sent["huge"],
              f">= {sent['huge']} (accepted, clamped at the effort limit)")
        check("last state mode", inj["last_state"]["mode"], inj["last_state"]["mode"] == 1, "1 (running)")
        rej = summ.get("rejected", {}).get("command", {})
        print(f"logger command-channel rejections: {json.dumps(rej)}")
        # The logger checks the exact size first; a -1 length of the right size reaches lcm-gen's
        # decoder, which throws: caught and counted as a handler error (the logger keeps running).
        lh = summ.get("logger", {}).get("handler_errors", 0)
        check("logger rejected + handler_errors", f"{rej.get('total', 0)} + {lh}",
              rej.get("total", 0) + lh == mal + sent["joint_count"] + nf,
              f"== {mal + sent['joint_count'] + nf} (decode + size + non-finite)")
    elif fault == "bad-states":
        inj = facts["injector"]
        sent = inj["sent"]
        rj = ctrl["rejected"]
        print(f"controller rejected: {json.dumps(rj)}; states_rejected {ctrl['states_rejected']}")
        check("controller exit", facts["controller_status"], facts["controller_status"] == "0", '"0" (task finished)')
        mal = sent["truncated"] + sent["fingerprint"] + sent["length_lie"] + sent["length_negative"]
        if "states_malformed" in ctrl:
            check("controller states_malformed", ctrl["states_malformed"], ctrl["states_malformed"] == mal, mal)
        check("rejected size", rj["size"], rj["size"] == sent["joint_count"], sent["joint_count"])
        nf = sent["nan"] + sent["inf"]
        check("rejected non_finite", rj["non_finite"], rj["non_finite"] == nf, nf)
        # An exact copy of the newest state is a duplicate, or out of order when the plant's next
        # state overtook it: together they are exact.
        oo = sent["out_of_order"] + sent["negative_seq"]
        check("rejected duplicate + out_of_order", rj["duplicate"] + rj["out_of_order"],
              rj["duplicate"] + rj["out_of_order"] == sent["duplicate"] + oo, sent["duplicate"] + oo)
        check("rejected out_of_order", rj["out_of_order"], rj["out_of_order"] >= oo, f">= {oo}")
        rej = summ.get("rejected", {}).get("state", {})
        print(f"logger state-channel rejections: {json.dumps(rej)}")
        dec = (sent["truncated"] + sent["fingerprint"] + sent["joint_count"] + sent["length_lie"]
               + sent["length_negative"])
        # As for commands: a -1 length in a message of the right size makes lcm-gen's decoder
        # throw inside the logger; caught and counted as a handler error.
        lh = summ.get("logger", {}).get("handler_errors", 0)
        check("logger rejected states (decode+size) + handler_errors",
              f"{rej.get('decode', 0) + rej.get('size', 0)} + {lh}",
              rej.get("decode", 0) + rej.get("size", 0) + lh == dec, dec)
        check("logger rejected non_finite", rej.get("non_finite", 0), rej.get("non_finite", 0) == nf, nf)
    elif fault in ("hostile", "keyless-controller"):
        # Traffic without the key next to a real-time run of the paper's task: the run is as if
        # it were not there (docs/SECURITY.md).
        check("controller exit", facts["controller_status"], facts["controller_status"] == "0", '"0" (task finished)')
        check("completed", summ["completed"], summ["completed"] is True, "true")
        check("ee_error_max_m", summ["ee_error_max_m"], summ["ee_error_max_m"] <= EE_ERROR_HOSTILE_M,
              f"<= {EE_ERROR_HOSTILE_M}")
        check("limit violations", lim, all(v == 0 for v in lim.values()), "all 0")
        # The plant goes safe once when the controller, done, stops commanding; never before.
        early = [t for t in an["safe_transitions"] if t["recv_time_s"] <= an["last_command_recv_s"]]
        check("safe-mode transitions while the controller ran", len(early), len(early) == 0, "== 0")
        check("plant watchdog_trips", plant["watchdog_trips"], plant["watchdog_trips"] <= 1,
              "<= 1 (the one after the last command)")
        check("plant sessions", plant["sessions"], plant["sessions"] == 1, "== 1")
        sessions = {k: v for k, v in an["states_by_active_session"].items() if k != "0"}
        check("sessions ever in force", list(sessions), len(sessions) == 1, "only the genuine one")
        check("plant unauthenticated commands", plant["unauthenticated"], plant["unauthenticated"] > 0, "> 0")
        lost = summ["messages_lost"]
        check("logger messages_lost", lost, 0 <= lost <= 2, "0..2 (authenticated only, no overflow)")
        check("logger unauthenticated messages", summ["unauthenticated_messages"],
              summ["unauthenticated_messages"] > 0, "> 0")
        check("logger command sessions", summ["messages"]["command_sessions"],
              summ["messages"]["command_sessions"] == 1, "== 1")
        if fault == "hostile":
            h = facts["hostile"]["hostile"]
            print(f"hostile: {json.dumps(h)}")
            check("hostile messages sent", h["total"], h["total"] > 1000, "> 1000")
            # Byte-exact replays of genuine commands carry a valid MAC: the seq rules stop them.
            replays = h["sent"].get("cmd_replay_newest", 0) + h["sent"].get("cmd_replay_old", 0)
            by = plant["rejected_by_reason"]
            stopped = by["duplicate_seq"] + by["stale_seq"]
            check("authenticated command replays rejected by seq", f"{stopped} of {replays}",
                  replays > 0 and stopped >= 0.98 * replays and plant["rejected"] == stopped,
                  ">= 98 % of replays; nothing else rejected")
            check("controller dropped unauthenticated states", ctrl["states_unauthenticated"],
                  ctrl["states_unauthenticated"] > 0, "> 0")
            sr = h["sent"].get("state_replay", 0)
            cr = ctrl["rejected"]["duplicate"] + ctrl["rejected"]["out_of_order"]
            check("controller rejected replayed states by seq", f"{cr} of {sr}",
                  sr > 0 and cr >= 0.98 * sr, ">= 98 % of replays")
        else:
            keyless = last_json_line(os.path.join(out, "keyless.out"))
            print(f"keyless controller: status {facts.get('keyless_status')}, summary {json.dumps(keyless)[:300]}")
            check("plant dropped unsigned commands", plant["unauthenticated_by_reason"]["unsigned"],
                  plant["unauthenticated_by_reason"]["unsigned"] > 100, "> 100")
            check("plant rejected (authenticated) commands", plant["rejected"], plant["rejected"] == 0, "== 0")
    elif fault == "past-limit":
        check("controller exit", facts["controller_status"], facts["controller_status"] in ("0",), '"0" (ran to the end)')
        check("controller fallbacks or unsolved", (ctrl["fallbacks"], ctrl["solver_not_solved"]),
              ctrl["fallbacks"] > 0 or ctrl["solver_not_solved"] > 0, "> 0")
        check("torque violations", lim["torque"], lim["torque"] == 0, "== 0 (clamped)")
        # Every infeasible tick is relaxed (soft task: the box is kept, the task gives way, with
        # the damped position bounds in relaxed ticks); no hold. The arm must not go further past
        # the limit, nor move fast.
        check("position_limit_max_excess_rad", an["position_limit_max_excess_rad"],
              an["position_limit_max_excess_rad"] <= 0.0735, "<= 0.0735 (start: 0.0730)")
        check("velocity violations", lim["velocity"], lim["velocity"] == 0, "== 0")
        check("infeasible ticks relaxed, no fallback", ctrl["fallbacks"], ctrl["fallbacks"] == 0, "== 0")
        print(f"ee_error_max_m {summ['ee_error_max_m']:.4f} (the reference moves on, the arm holds); "
              f"diverged {summ['diverged']} ({summ.get('divergence_reason')})")
    else:
        print(f"unknown fault {fault}", file=sys.stderr)
        return 2
    if failures:
        print(f"check_fault.py: {fault}: FAILED: {', '.join(failures)}")
        return 1
    print(f"check_fault.py: {fault}: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
