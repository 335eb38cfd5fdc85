#!/usr/bin/env python3
"""Writes docs/RESULTS.md from one full run of the reproduction (tools/reproduce.sh).

  make_results.py --runs DIR --scenarios paper,tool,limits --figures docs/figures --out docs/RESULTS.md

DIR/<scenario>/<scheme>/{summary.json,ticks.csv} come from lvi_sim --all-schemes --out. Every
number and every verdict ("holds" / "does not hold") in the output is computed here from those
files; nothing is typed in by hand. Any error: one line on stderr, exit status 2.
"""
import argparse
import math
import os
import sys

import numpy as np

import lvictl.results as L

PAPER_FAIL_TIME_S = 6.2      # paper, Remark 1: the conventional MTN fails at t = 6.2 s
PAPER_EE_ERROR_M = 1e-4      # paper, Remark 3
PAPER_ETA_P, PAPER_MU_P, PAPER_MU_V = 0.9, 20.0, 20.0
PUMA_Q0 = (0.0, math.pi / 4, -5 * math.pi / 6, 0.0, 0.0, 0.0)  # docs/PUMA560.md
FAIL_TIME_WINDOW_S = 1.0     # |t - 6.2| <= 1 s counts as "at the paper's time"
SMOOTH_SCHEMES = ["mvn", "mke", "man"]   # paper, Remark 2: smoother ...
ROUGH_SCHEMES = ["mtn", "iwt"]           # ... than these, over long movements
NAME = {"mtn": "MTN", "iwt": "IWT", "man": "MAN", "mke": "MKE", "mvn": "MVN",
        "conventional_mtn": "conv. MTN", "pinv_man": "pinv MAN", "pinv_mvn": "pinv MVN"}


def g(x, digits=3):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if x == 0:
        return "0"
    if abs(x) >= 1e5 or abs(x) < 1e-3:
        return f"{x:.{digits - 1}e}"
    return f"{x:.{digits}g}"


def t_or_dash(t):
    return "–" if t is None else f"{t:.3f}"


def viol_str(v):
    return "/".join(str(v[k]["count"]) for k in ("position", "velocity", "acceleration", "torque"))


def first_violation(v):
    times = [(d["first_time_s"], k) for k, d in v.items() if d["first_time_s"] is not None]
    return min(times) if times else None


def urdf_violations(summary):
    """The summary's counts (RunMetrics, against the URDF limits) in the shape of Run.violations."""
    out = {}
    det = summary.get("limit_details", {})
    for k in ("position", "velocity", "acceleration", "torque"):
        firsts = [d["first_time_s"] for d in det.get(k, []) if d.get("first_time_s") is not None]
        out[k] = {"count": int(summary["limit_violations"][k]), "first_time_s": min(firsts) if firsts else None}
    return out


class Analysis:
    """Every measured quantity of one scenario, by scheme."""

    def __init__(self, name, scenario, runs):
        self.name, self.sc, self.runs = name, scenario, runs
        self.lim = scenario["limits_effective"]
        self.overridden = scenario["limits_overridden"]
        self.eta_p = float(scenario.get("bounds", {}).get("eta_p", PAPER_ETA_P))
        self.m = {}
        for s, r in runs.items():
            tv, sq = r.smoothness()
            self.m[s] = {
                "completed": bool(r.summary.get("completed")),
                "diverged": bool(r.summary.get("diverged")),
                "divergence_time_s": r.summary.get("divergence_time_s"),
                "divergence_reason": r.summary.get("divergence_reason"),
                "ee_max": float(r.summary["ee_error_max_m"]),
                "ee_rms": float(r.summary["ee_error_rms_m"]),
                "viol_urdf": urdf_violations(r.summary),
                "viol_scen": r.violations(self.lim),
                "max_tau": r.max_abs_tau(),
                "tau_energy": r.tau_energy(),
                "tv": tv, "sq": sq,
                "timing": r.solve_percentiles() if r.is_qp else None,
                "activity": r.bound_activity(self.lim, self.eta_p),
                "worst": r.worst_ratio(self.lim),
                "fallbacks": int(r.summary.get("messages", {}).get("fallback_ticks", 0)),
                "statuses": r.summary.get("solver_status_counts", {}),
                "first_infeasible_s": next((float(t) for t, st in zip(r.t, r.status) if st == "infeasible"), None),
            }

    def keeps_limits(self, s):
        m = self.m[s]
        n = sum(v["count"] for v in m["viol_urdf"].values())
        if self.overridden:
            n += sum(v["count"] for v in m["viol_scen"].values())
        return n == 0


def leading_comment(path):
    """The comment lines at the top of a scenario file (its documented purpose), without '# '."""
    lines = []
    with open(path) as f:
        for ln in f:
            if not ln.startswith("#"):
                break
            lines.append(ln[1:].strip())
    return lines


def scenario_section(a, figures_rel):
    sc, out = a.sc, []
    n = len(a.lim["q_min"])
    out.append(f"## Scenario `{a.name}`\n")
    q0 = ", ".join(f"{x:.4f}" for x in sc.get("q0", []))
    b = sc.get("bounds", {})
    out.append(f"End-effector frame `{sc.get('frame')}`, q0 = ({q0}) rad, line Δ = {sc.get('line', {}).get('delta')} m "
               f"in T = {g(float(sc.get('duration')))} s, then {g(float(sc.get('hold', 0)))} s hold; "
               f"{g(float(sc.get('rate_hz', 1000)))} Hz; η_p = {g(b.get('eta_p', PAPER_ETA_P))}, "
               f"μ_p = {g(b.get('mu_p', PAPER_MU_P))}, μ_v = {g(b.get('mu_v', PAPER_MU_V))}, "
               f"joint-limit conversion {b.get('joint_limit_conversion', 'paper')}. "
               f"Source: `scenarios/{a.name}.toml`.\n")
    intro = leading_comment(sc["source_path"])
    if intro:
        out.append("From the scenario file's header:\n\n" + "\n".join(f"> {ln}" for ln in intro) + "\n")
    if a.overridden:
        rows = ["| limit | " + " | ".join(f"joint {i + 1}" for i in range(n)) + " |",
                "|---|" + "---|" * n]
        for key, unit in (("qd_max", "rad/s"), ("qdd_max", "rad/s²"), ("tau_max", "N·m")):
            u, e = a.sc["urdf_limits"][key], a.lim[key]
            rows.append(f"| {key} ({unit}): scenario (URDF) | " +
                        " | ".join(f"{g(e[i])} ({g(u[i])})" for i in range(n)) + " |")
        out.append("Tightened limits of this scenario (the QP's bounds use them; the plant and the "
                   "summary's violation counts use the URDF's):\n\n" + "\n".join(rows) + "\n")
    head = ["scheme", "done", "diverged at (s)", "EE err max (m)", "EE err RMS (m)",
            "violations URDF p/v/a/τ (ticks)"]
    if a.overridden:
        head.append("violations scenario p/v/a/τ (ticks)")
    head += ["max abs τ per joint (N·m)", "∫τᵀτ dt (N²m²s)", "TV(τ) (N·m)", "∫abs(τ̇)² dt (N²m²/s)",
             "solve p50 / p99 (µs)", "iterations p50 / p99 / max"]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in L.ALL_SCHEMES:
        if s not in a.m:
            continue
        m = a.m[s]
        tm = m["timing"]
        cells = [NAME[s] + (" (QP)" if s in L.QP_SCHEMES else ""),
                 "yes" if m["completed"] else "no",
                 t_or_dash(m["divergence_time_s"]),
                 g(m["ee_max"]), g(m["ee_rms"]), viol_str(m["viol_urdf"])]
        if a.overridden:
            cells.append(viol_str(m["viol_scen"]))
        cells += [", ".join(f"{x:.3g}" for x in m["max_tau"]), g(m["tau_energy"]), g(m["tv"]), g(m["sq"]),
                  f"{tm['solve_p50_us']:.2f} / {tm['solve_p99_us']:.2f}" if tm else "– (no QP)",
                  f"{g(tm['iter_p50'])} / {g(tm['iter_p99'])} / {g(tm['iter_max'])}" if tm else "–"]
        rows.append("| " + " | ".join(cells) + " |")
    out.append("\n".join(rows) + "\n")
    notes = []
    for s in L.ALL_SCHEMES:
        if s in a.m and a.m[s]["diverged"]:
            notes.append(f"{NAME[s]}: diverged at t = {a.m[s]['divergence_time_s']:.3f} s "
                         f"({a.m[s]['divergence_reason']}).")
        if s in a.m and a.m[s]["fallbacks"]:
            notes.append(f"{NAME[s]}: {a.m[s]['fallbacks']} fallback ticks; solver statuses {a.m[s]['statuses']}.")
    # A QP scheme and its conventional counterpart with the same torques (to 1e-6 relative in
    # the torque integral) means the bounds never changed the solution on this scenario.
    for qp, conv in (("man", "pinv_man"), ("mvn", "pinv_mvn"), ("mtn", "conventional_mtn")):
        if qp in a.m and conv in a.m:
            e1, e2 = a.m[qp]["tau_energy"], a.m[conv]["tau_energy"]
            if abs(e1 - e2) <= 1e-6 * max(abs(e1), abs(e2), 1e-300):
                notes.append(f"{NAME[qp]} (QP) and {NAME[conv]} give the same torques (∫τᵀτ dt equal to 1e-6): "
                             "the QP's bounds never changed the solution here.")
    if notes:
        out.append("Notes from the summaries: " + " ".join(notes) + "\n")
    figs = [f for f in sorted(os.listdir(figures_rel[0])) if f.endswith(f"_{a.name}.png")]
    order = ["fig3", "fig4", "fig5", "ee_error", "solver", "limits_use"]
    figs.sort(key=lambda f: next((i for i, p in enumerate(order) if f.startswith(p)), 99))
    for f in figs:
        out.append(f"![{f[:-4]}]({figures_rel[1]}/{f})\n")
    return "\n".join(out)


def verdict(ok):
    return "**holds**" if ok else "**does not hold**"


def claims_section(an):
    out = ["## The paper's claims, as measured\n",
           "Each verdict below is computed by `tools/results/make_results.py` from the measured numbers in the per-scenario tables further down; a verdict is per scenario, then over all of them.\n"]
    # 1. conventional MTN fails at ~6.2 s.
    out.append(f"### 1. The conventional MTN fails (paper: at t ≈ {PAPER_FAIL_TIME_S} s)\n")
    items = []
    paper_ok = None
    for name, a in an.items():
        if "conventional_mtn" not in a.m:
            continue
        m = a.m["conventional_mtn"]
        fv = first_violation(m["viol_urdf"])
        fv_s = f"first URDF-limit violation ({fv[1]}) at t = {fv[0]:.3f} s" if fv else "no URDF-limit violation"
        if m["diverged"]:
            t = float(m["divergence_time_s"])
            near = abs(t - PAPER_FAIL_TIME_S) <= FAIL_TIME_WINDOW_S
            v = ("fails, at the paper's time" if near else
                 f"fails, but at t = {t:.3f} s, not within {FAIL_TIME_WINDOW_S:g} s of {PAPER_FAIL_TIME_S} s")
            ok = True
        else:
            v, ok = f"does not diverge within the {a.runs['conventional_mtn'].t[-1]:.1f} s run", False
        if name == "paper":
            paper_ok = ok
        items.append(f"- `{name}`: {v}; {fv_s}; EE error max {g(m['ee_max'])} m. Verdict: {verdict(ok)}.")
    out.append("\n".join(items) + "\n")
    if paper_ok is not None:
        shown = [n for n, a in an.items() if n != "paper" and "conventional_mtn" in a.m
                 and a.m["conventional_mtn"]["diverged"]]
        out.append(f"On the paper scenario itself the claim {verdict(paper_ok)}"
                   + ("" if paper_ok else
                      (f"; the instability is shown on the variant(s) {', '.join(f'`{n}`' for n in shown)} (above)"
                       if shown else "; no scenario here shows the instability")) + ".\n")
    # The paper's remedy: the QP MTN itself should not fail where the conventional one does.
    rem = []
    for name, a in an.items():
        if "mtn" in a.m and "conventional_mtn" in a.m and a.m["conventional_mtn"]["diverged"]:
            m = a.m["mtn"]
            rem.append(f"`{name}`: QP MTN " + (f"also diverges, at t = {m['divergence_time_s']:.3f} s ({m['divergence_reason']})"
                                              if m["diverged"] else "does not diverge") +
                       f". Verdict (QP MTN is a remedy): {verdict(not m['diverged'] and a.keeps_limits('mtn'))}.")
    if rem:
        out.append("Where the conventional MTN fails, the paper's QP MTN should not: " + " ".join(rem) + "\n")
    # 2. QP schemes keep every limit.
    out.append("### 2. The QP schemes keep every joint limit\n")
    items, all_ok, main_ok = [], True, True
    for name, a in an.items():
        bad = [s for s in L.QP_SCHEMES if s in a.m and not a.keeps_limits(s)]
        good = [s for s in L.QP_SCHEMES if s in a.m and a.keeps_limits(s)]
        all_ok = all_ok and not bad
        if not name.endswith("_exact"):
            main_ok = main_ok and not bad
        detail = "; ".join(
            f"{NAME[s]} URDF {viol_str(a.m[s]['viol_urdf'])}" +
            (f", scenario {viol_str(a.m[s]['viol_scen'])}" if a.overridden else "") +
            (f", first at t = {first_violation(a.m[s]['viol_urdf'])[0]:.3f} s"
             if first_violation(a.m[s]["viol_urdf"]) else "") for s in bad)
        which = "URDF and scenario" if a.overridden else "URDF"
        items.append(f"- `{name}` ({which} limits, p/v/a/τ ticks): keep them: "
                     f"{', '.join(NAME[s] for s in good) or 'none'}; break them: {', '.join(NAME[s] for s in bad) or 'none'}"
                     + (f" ({detail})" if detail else "") + f". Verdict: {verdict(not bad)}.")
    out.append("\n".join(items) + "\n")
    out.append(f"Over all scenarios the claim {verdict(all_ok)}; over the scenarios with the documented "
               f"departures applied (all but the `*_exact` ones, which keep the paper's equations exactly) "
               f"it {verdict(main_ok)}.\n")
    # 2b. limits scenario: conventional break, QP keep; bounds active.
    for name, a in an.items():
        if not a.overridden:
            continue
        out.append(f"### 2b. Scenario `{name}`: the conventional schemes break the tightened limits, the QP schemes keep them\n")
        conv = [s for s in L.CONVENTIONAL_SCHEMES if s in a.m]
        broke = [s for s in conv if not a.keeps_limits(s)]
        qp_keep = [s for s in L.QP_SCHEMES if s in a.m and a.keeps_limits(s)]
        act = {s: a.m[s]["activity"]["any"] for s in L.QP_SCHEMES if s in a.m}
        worst = {s: a.m[s]["worst"] for s in a.m}
        out.append("- Conventional schemes that break a limit: " + (", ".join(
            f"{NAME[s]} (scenario {viol_str(a.m[s]['viol_scen'])}, URDF {viol_str(a.m[s]['viol_urdf'])})" for s in broke) or "none")
            + "; that keep them: " + (", ".join(NAME[s] for s in conv if s not in broke) or "none") + ".")
        out.append("- Largest use of the scenario's limits, max over time and joints of |value|/limit (v / a / τ): " +
                   "; ".join(f"{NAME[s]} {worst[s]['velocity']:.3f} / {worst[s]['acceleration']:.3g} / {worst[s]['torque']:.3f}"
                             for s in L.ALL_SCHEMES if s in worst) + ".")
        out.append("- Share of the task during which a QP scheme has some joint at ≥ 95 % of its velocity or "
                   f"acceleration limit or inside the critical zone of eq. (9) (η_p = {g(a.eta_p)}): " +
                   ", ".join(f"{NAME[s]} {100 * v:.1f} %" for s, v in act.items()) + ".")
        qp_all = [s for s in L.QP_SCHEMES if s in a.m]
        done = [s for s in qp_all if a.m[s]["completed"] and a.m[s]["ee_max"] <= PAPER_EE_ERROR_M]
        out.append("- QP schemes that finish the task (completed, EE error ≤ "
                   f"{PAPER_EE_ERROR_M:g} m): {', '.join(NAME[s] for s in done) or 'none'}"
                   + ("; that do not: " + ", ".join(
                       f"{NAME[s]} (" + (f"QP infeasible from t = {a.m[s]['first_infeasible_s']:.3f} s, "
                                         if a.m[s]["first_infeasible_s"] is not None else "")
                       + f"{a.m[s]['fallbacks']} fallback ticks, EE error max {g(a.m[s]['ee_max'])} m)"
                       for s in qp_all if s not in done) if len(done) != len(qp_all) else "") + ".")
        qp_break = [s for s in qp_all if s not in qp_keep]
        active = [s for s in qp_all if act[s] >= 0.2]
        out.append(f"- Verdict, the conventional schemes break the limits: {verdict(bool(conv) and len(broke) == len(conv))}"
                   + (f" (not: {', '.join(NAME[s] for s in conv if s not in broke)})" if len(broke) != len(conv) else "")
                   + f". The QP schemes keep them: {verdict(not qp_break)}"
                   + (f" (not: {', '.join(NAME[s] for s in qp_break)})" if qp_break else "")
                   + ". Bounds active for a sizable part of the task (≥ 20 %): "
                   + (f"for {', '.join(NAME[s] for s in active)}" if active else "for none")
                   + (f"; not for {', '.join(f'{NAME[s]} ({100 * act[s]:.1f} %)' for s in qp_all if s not in active)}"
                      if len(active) != len(qp_all) else "") + ".\n")
    # 3. EE error <= 1e-4 m.
    out.append(f"### 3. The end-effector error stays at or below {PAPER_EE_ERROR_M:g} m (QP schemes)\n")
    items, all_ok, main_ok = [], True, True
    for name, a in an.items():
        vals = {s: a.m[s]["ee_max"] for s in L.QP_SCHEMES if s in a.m}
        bad = [s for s, v in vals.items() if not v <= PAPER_EE_ERROR_M]
        all_ok = all_ok and not bad
        if not name.endswith("_exact"):
            main_ok = main_ok and not bad
        items.append(f"- `{name}`: max error " + ", ".join(f"{NAME[s]} {g(v)} m" for s, v in vals.items()) +
                     f". Verdict: {verdict(not bad)}" + (f" (above: {', '.join(NAME[s] for s in bad)})" if bad else "") + ".")
    out.append("\n".join(items) + "\n")
    out.append(f"Over all scenarios the claim {verdict(all_ok)}; over the scenarios with the documented "
               f"departures applied (all but the `*_exact` ones) it {verdict(main_ok)}.\n")
    # 4. smoothness.
    out.append("### 4. MVN, MKE and MAN give smoother torques than MTN and IWT\n")
    out.append("Smoothness measures over the task [0, T] from the commanded torques at every tick: the total "
               "variation TV(τ) = Σ_k Σ_i |τ_i(k+1) − τ_i(k)| and ∫|τ̇|² dt with τ̇ by forward differences. "
               "The claim holds on a scenario when every one of MVN, MKE, MAN has a smaller value than every one "
               "of MTN, IWT for both measures; runs that diverged are reported but make the comparison unfair "
               "(their torques are those of the fallback or the hard stop).\n")
    items, verdicts = [], []
    for name, a in an.items():
        present = [s for s in SMOOTH_SCHEMES + ROUGH_SCHEMES if s in a.m]
        if len(present) < 5:
            continue
        tv = {s: a.m[s]["tv"] for s in present}
        sq = {s: a.m[s]["sq"] for s in present}
        ok_tv = max(tv[s] for s in SMOOTH_SCHEMES) < min(tv[s] for s in ROUGH_SCHEMES)
        ok_sq = max(sq[s] for s in SMOOTH_SCHEMES) < min(sq[s] for s in ROUGH_SCHEMES)
        div = [s for s in present if a.m[s]["diverged"]]
        viol = [s for s in present if not a.keeps_limits(s)]
        smooth_max = max(tv[s] for s in SMOOTH_SCHEMES)
        ratio_tv = min(tv[s] for s in ROUGH_SCHEMES) / smooth_max if smooth_max > 0 else math.inf
        items.append(f"- `{name}`: TV(τ) " + ", ".join(f"{NAME[s]} {g(tv[s])}" for s in present) +
                     " N·m; ∫|τ̇|² dt " + ", ".join(f"{NAME[s]} {g(sq[s])}" for s in present) +
                     f" N²m²/s. min(MTN, IWT) / max(MVN, MKE, MAN) of TV = {ratio_tv:.3g}. "
                     f"Verdict: {verdict(ok_tv and ok_sq)}" +
                     (f" (diverged: {', '.join(NAME[s] for s in div)})" if div else "") +
                     (f" (limit violations: {', '.join(NAME[s] for s in viol)})" if viol else "") + ".")
        verdicts.append((name, ok_tv and ok_sq, not div and not viol))
    out.append("\n".join(items) + "\n")
    clean = [v for v in verdicts if v[2]]
    if clean:
        out.append("Among scenarios where all five QP schemes ran without divergence or limit violation ("
                   + ", ".join(f"`{v[0]}`" for v in clean) + ") the claim "
                   + verdict(all(v[1] for v in clean)) + ".\n")
    else:
        out.append("No scenario had all five QP schemes run without divergence or limit violation, so the "
                   "comparison is only between runs that differ in more than smoothness.\n")
    return "\n".join(out)


def timing_section(timing_dir):
    """Solve time over repeated runs: files <scenario>.<k>.jsonl of lvi_sim --all-schemes --json."""
    import glob
    import json
    files = sorted(glob.glob(os.path.join(timing_dir, "*.jsonl")))
    if not files:
        return ""
    per = {}
    for f in files:
        scen = os.path.basename(f).split(".")[0]
        with open(f) as fh:
            for line in fh:
                if not line.strip():
                    continue
                j = json.loads(line)
                sv = j.get("timing_us", {}).get("solve", {})
                if j.get("scheme") in L.QP_SCHEMES and "p50" in sv:
                    per.setdefault((scen, j["scheme"]), []).append((float(sv["p50"]), float(sv["p99"]), float(sv["max"])))
    if not per:
        return ""
    out = ["## Solve time over repeated runs\n",
           "Wall-clock time of the solver per tick (control_status_t.solve_us) from separate lvi_sim runs of the "
           "same scenario on this shared 2-core machine: the median over runs of each run's p50 and p99, with the "
           "range over runs in brackets. A benchmark proper is bench/qp.\n",
           "| scenario | scheme | runs | solve p50 (µs): median [min, max] | solve p99 (µs): median [min, max] | max (µs): median |",
           "|---|---|---|---|---|---|"]
    for (scen, s), v in sorted(per.items(), key=lambda kv: (kv[0][0], L.QP_SCHEMES.index(kv[0][1]))):
        a = np.array(v)
        out.append(f"| {scen} | {NAME[s]} | {len(v)} | {np.median(a[:, 0]):.2f} [{a[:, 0].min():.2f}, {a[:, 0].max():.2f}] | "
                   f"{np.median(a[:, 1]):.2f} [{a[:, 1].min():.2f}, {a[:, 1].max():.2f}] | {np.median(a[:, 2]):.0f} |")
    return "\n".join(out) + "\n"


def differences_section(an):
    out = ["## Where we differ from the paper, and why\n"]
    items = ["- The paper does not publish its start configuration or its joint velocity, acceleration and "
             "torque limits. We use q0 and the line of docs/PUMA560.md (a feasible version of the task) "
             "and the limits in models/puma560/puma560.urdf (position: published PUMA560 ranges; velocity, "
             "acceleration, effort: the project's choice, documented in the URDF)."]
    for name, a in an.items():
        b = a.sc.get("bounds", {})
        if float(b.get("eta_p", PAPER_ETA_P)) != PAPER_ETA_P:
            items.append(f"- `{name}` uses η_p = {g(float(b['eta_p']))} instead of the paper's {PAPER_ETA_P}: "
                         "see the comments in scenarios/" + name + ".toml for why.")
        conv = b.get("joint_limit_conversion", "paper")
        if conv != "paper":
            items.append(f"- `{name}` converts the joint position limits with joint_limit_conversion = \"{conv}\" "
                         "instead of the paper's eqs. (9)/(14)/(22) as written; see scenarios/" + name + ".toml for why.")
        q0 = [float(x) for x in a.sc.get("q0", [])]
        if q0 and (len(q0) != len(PUMA_Q0) or max(abs(x - y) for x, y in zip(q0, PUMA_Q0)) > 1e-12):
            items.append(f"- `{name}` starts from q0 = (" + ", ".join(f"{x:.4f}" for x in q0) +
                         ") rad instead of docs/PUMA560.md's (0, π/4, −5π/6, 0, 0, 0); see scenarios/" + name + ".toml for why.")
        if float(b.get("mu_p", PAPER_MU_P)) != PAPER_MU_P or float(b.get("mu_v", PAPER_MU_V)) != PAPER_MU_V:
            items.append(f"- `{name}` uses μ_p = {g(float(b.get('mu_p', PAPER_MU_P)))}, μ_v = {g(float(b.get('mu_v', PAPER_MU_V)))}.")
        lam = float(a.sc.get("gains", {}).get("self_motion_damping", 0.0))
        if lam != 0.0:
            items.append(f"- `{name}` adds self-motion damping λ = {g(lam)} 1/s to the QP MTN, IWT and MAN "
                         "(objective: the scheme's W-norm of θ̈ + λθ̇, i.e. b += λ W θ̇; not in the paper; the "
                         "conventional schemes stay undamped); see scenarios/" + name + ".toml for why.")
    # (per-scenario items above; the gains, grouped, below)
    by_gains = {}
    for name, a in an.items():
        gains = a.sc.get("gains", {})
        nz = tuple((k, float(v)) for k, v in gains.items()
                   if k not in ("hold_kd", "self_motion_damping") and float(v) != 0.0)
        if nz:
            by_gains.setdefault(nz, []).append(name)
    for nz, names in by_gains.items():
        items.append("- " + ", ".join(f"`{n}`" for n in names) + " close the loop with feedback gains " +
                     ", ".join(f"{k} = {g(v)}" for k, v in nz) +
                     " (the paper's equations are open-loop; the Bullet plant is not the controller's model exactly).")
    items.append("- The plant is a Bullet multibody simulation with the PUMA560's rotor inertia (J_m G²) on the "
                 "joint diagonal, stepped in lockstep at the control rate; the paper does not say how its arm was simulated.")
    items.append("- The QP is solved by the default method ([solver] method = \"active_set\"): a primal-dual "
                 "active-set method on the LVI's projection equation with Cholesky KKT solves, not the paper's "
                 "inversion-free solver; iterations and solve times in the tables are of that method. The "
                 "paper's discrete iteration and its network (30) are compared in \"Solver methods in closed loop\".")
    items.append("- Solve times in the scenario tables are wall-clock measurements from the one run per scheme "
                 "that produced the figures, on a shared 2-core machine (the repeated-runs section, when present, "
                 "gives medians over several runs); they are indicative, not a benchmark (bench/qp is).")
    out.append("\n".join(items) + "\n")
    return "\n".join(out)


class OneLineParser(argparse.ArgumentParser):
    """Usage errors as one line on stderr, exit status 2 (the project's CLI convention)."""

    def error(self, message):
        self.exit(2, f"%s: %s (see --help)\n" % ("make_results", message))


def main():
    ap = OneLineParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", required=True)
    ap.add_argument("--scenarios", default="paper,tool,limits")
    ap.add_argument("--scenario-dir", default=None)
    ap.add_argument("--figures", required=True, help="folder with the PNG files")
    ap.add_argument("--out", required=True, help="the Markdown file to write")
    ap.add_argument("--commit", default="", help="git commit the run was built from (printed)")
    ap.add_argument("--command", default="tools/reproduce.sh")
    ap.add_argument("--timing", default=None, help="folder of <scenario>.<k>.jsonl from repeated runs")
    a = ap.parse_args()
    repo = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
    sdir = a.scenario_dir or os.path.join(repo, "scenarios")
    an = {}
    for name in [x for x in a.scenarios.split(",") if x]:
        sc = L.load_scenario(os.path.join(sdir, f"{name}.toml"), repo)
        an[name] = Analysis(name, sc, L.load_runs(a.runs, name, sc))
    fig_rel = os.path.relpath(os.path.abspath(a.figures), os.path.dirname(os.path.abspath(a.out)))
    doc = ["# Results: reproducing Zhang, Ge & Lee (2004) on lvictl\n",
           f"Generated by `{a.command}` (tools/results/make_results.py" + (f", commit {a.commit}" if a.commit else "") +
           "). Do not edit by hand: rerun the command.\n",
           "Every scheme of the paper (QP: MTN, IWT, MAN at acceleration level, MKE, MVN at velocity level) and "
           "the conventional ones (pseudoinverse MTN, MAN, MVN without limits) run on each scenario through "
           "`lvi_sim` (controller core and Bullet plant in lockstep, direct transport). Violation counts are ticks "
           "with at least one joint beyond a limit (position / velocity / acceleration / torque, slack 1e-9); "
           "accelerations are finite differences of the measured velocities. EE error is |r_d − r| of the plant's "
           "end-effector position over the whole run (task and hold).\n"]
    doc.append(claims_section(an))
    for name, x in an.items():
        doc.append(scenario_section(x, (a.figures, fig_rel)))
    if a.timing:
        doc.append(timing_section(a.timing))
    # Hand-written sections, kept across regenerations: solver methods (bench/qp/
    # closed_loop_methods.py measures it) and the reach/singular scenarios (docs/results/soft_task.md).
    # Issue 14's rows scenarios (torque rows, obstacle): hand-written as well.
    for extra in ("solver_methods.md", "soft_task.md", "puma_torque.md", "panda_obstacle.md", "panda.md", "ur5.md", "paths_targets.md"):
        path = os.path.join(repo, "docs", "results", extra)
        if os.path.exists(path):
            with open(path) as f:
                doc.append(f.read())
    doc.append(differences_section(an))
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out, "w") as f:
        f.write("\n".join(doc))
    print(f"make_results: wrote {a.out}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Exception as e:
        print(f"make_results: {type(e).__name__}: {' '.join(str(e).split())}", file=sys.stderr)
        sys.exit(2)
