#!/usr/bin/env python3
"""Closed-loop comparison of the solver methods ([solver] method) with lvi_sim (Bullet plant,
direct transport): per scheme and scenario, iterations and solve time per tick (median, p99,
max over the ticks of a run, read from the run's ticks.csv), the end-effector error and the
limit violations (the run's summary). Each configuration runs --repeats times, the methods
interleaved, and the table gives the median over the runs of each statistic plus the ratio of
the median solve times (method / active_set) within each run group, and the ticks' solver statuses
(summed over the runs; task_relaxed = the method's tick was unusable and the soft task relaxed it),
and "capped" = the ticks whose projection solve reached its per-tick budget (--budget,
SoftTaskSettings::projection_max_iterations) or stopped by its stall rule
(SoftTaskSettings::projection_stall_window): status capped_exact (then solved by the active-set
method) plus capped_relaxed (then found infeasible and relaxed). --legacy-capped, for builds
before capped_relaxed existed: also the task_relaxed ticks with iterations >= the budget.

Usage (from the repository root, after building lvi_sim):
  bench/qp/closed_loop_methods.py --sim build/tools/lvi_sim/lvi_sim --repeats 3 \
      --methods active_set projection --scenarios paper tool
  bench/qp/closed_loop_methods.py --sim build/tools/lvi_sim/lvi_sim --repeats 1 \
      --methods network --scenarios paper --solver 'gamma = 1e5' --solver 'network_scaling = true'
Extra [solver] lines (--solver) apply to every method but active_set.
"""
import argparse
import csv
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

SCHEMES = ["mtn", "iwt", "man", "mke", "mvn"]


def pct(values, p):
    v = sorted(values)
    if not v:
        return float("nan")
    k = max(0, min(len(v) - 1, int(round(p / 100.0 * len(v) + 0.5)) - 1))  # nearest rank
    return v[k]


def run(sim, scenario_path, scheme, out_dir, timeout, budget, legacy=False):
    cmd = [sim, "--scenario", scenario_path, "--scheme", scheme, "--json", "--quiet",
           "--out", out_dir, "--no-event-log"]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None
    if p.returncode == 2:
        sys.exit("lvi_sim failed: " + p.stderr.strip())
    with open(os.path.join(out_dir, "summary.json")) as f:
        summary = json.load(f)
    iters, solve, capped = [], [], 0
    with open(os.path.join(out_dir, "ticks.csv")) as f:
        for row in csv.DictReader(f):
            iters.append(float(row["iterations"]))
            solve.append(float(row["solve_us"]))
            st = row["solver_status"]
            capped += st in ("capped_exact", "capped_relaxed") or (
                legacy and st == "task_relaxed" and iters[-1] >= budget)
    lv = summary["limit_violations"]
    return {
        "completed": summary["completed"],
        "ee_max": summary["ee_error_max_m"],
        "violations": lv["position"] + lv["velocity"] + lv["acceleration"] + lv["torque"],
        "fallbacks": summary["messages"]["fallback_ticks"],
        "status": summary["solver_status_counts"],
        "capped": capped,
        "it": (statistics.median(iters), pct(iters, 99), max(iters)),
        "us": (statistics.median(solve), pct(solve, 99), max(solve)),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sim", required=True)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--methods", nargs="+", default=["active_set", "projection"])
    ap.add_argument("--scenarios", nargs="+", default=["paper", "tool"])
    ap.add_argument("--schemes", nargs="+", default=SCHEMES)
    ap.add_argument("--solver", action="append", default=[], help="extra [solver] line")
    ap.add_argument("--timeout", type=float, default=600.0, help="s per run")
    ap.add_argument("--budget", type=int, default=100,
                    help="the projection's per-tick iteration budget (for the capped count)")
    ap.add_argument("--legacy-capped", action="store_true",
                    help="builds before status capped_relaxed (main 8684fbc and older): count "
                         "the task_relaxed ticks with iterations >= --budget as capped too")
    ap.add_argument("--json", help="write every run's numbers here")
    ap.add_argument("--keep", action="store_true", help="keep the runs' folders (printed)")
    a = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    tmp = tempfile.mkdtemp(prefix="lvi_methods_")
    results = {}
    for sc in a.scenarios:
        base = open(os.path.join(root, "scenarios", sc + ".toml")).read()
        paths = {}
        for m in a.methods:
            extra = "" if m == "active_set" else "".join(l + "\n" for l in a.solver)
            path = os.path.join(tmp, f"{sc}_{m}.toml")
            with open(path, "w") as f:
                f.write(base + f'\n[solver]\nmethod = "{m}"\n' + extra)
            paths[m] = path
        for scheme in a.schemes:
            for r in range(a.repeats):
                for m in a.methods:
                    out = os.path.join(tmp, f"{sc}_{m}_{scheme}_{r}")
                    res = run(a.sim, paths[m], scheme, out, a.timeout,
                              a.budget if m == "projection" else float("inf"), a.legacy_capped)
                    results.setdefault((sc, scheme, m), []).append(res)
    print("| scenario | scheme | method | completed | EE max (m) | violations | fallbacks | "
          "iterations median / p99 / max | solve us median / p99 / max | median ratio to active_set | "
          "tick statuses | capped |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (sc, scheme, m), runs in results.items():
        ok = [x for x in runs if x is not None]
        if not ok:
            print(f"| {sc} | {scheme} | {m} | timeout ({a.timeout:.0f} s) | | | | | | | | |")
            continue
        med = lambda key, i: statistics.median(x[key][i] for x in ok)
        ratio = ""
        base = results.get((sc, scheme, "active_set"))
        if m != "active_set" and base:
            rs = [x["us"][0] / b["us"][0] for x, b in zip(runs, base) if x and b and b["us"][0] > 0]
            ratio = f"{statistics.median(rs):.1f}" if rs else ""
        comp = "/".join("yes" if x["completed"] else "no" for x in ok)
        counts = {}
        for x in ok:
            for k, v in x["status"].items():
                counts[k] = counts.get(k, 0) + v
        statuses = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
        print(f"| {sc} | {scheme} | {m} | {comp} | {max(x['ee_max'] for x in ok):.2g} | "
              f"{max(x['violations'] for x in ok)} | {max(x['fallbacks'] for x in ok)} | "
              f"{med('it', 0):.0f} / {med('it', 1):.0f} / {med('it', 2):.0f} | "
              f"{med('us', 0):.1f} / {med('us', 1):.1f} / {med('us', 2):.0f} | {ratio} | {statuses} | {sum(x['capped'] for x in ok)} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"|".join(k): v for k, v in results.items()}, f, indent=1)
    if a.keep:
        print(f"runs kept in {tmp}", file=sys.stderr)
    else:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
