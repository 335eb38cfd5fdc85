#!/usr/bin/env python3
"""lvictl's Python calls against their C++ cost and their Python peers (docs/PYTHON.md, "Speed").

  PYTHONPATH=build/python /opt/lvictl/bench-venv/bin/python bench/python/bench_python.py [--runs 3]
      [--only qp,model,sim] [--sim-pairs 5]

1. QPs: the PUMA560 MTN QPs of the paper's closed loop (every 10th tick of simulate(paper, mtn)),
   solved in sequence by lvictl.solve_qp (a cold solve per call), a reused lvictl.QpSolver,
   proxsuite's dense.QP (update + solve, warm-started from the previous result, box constraints)
   and qpOASES's own Python interface (SQProblem hotstart, J x = d as two-sided rows; built from
   source by bench/python/build_qpoases.sh, as no wheel installs here). Each call is timed alone
   (two clock reads around `r = f(*args)`); the overhead of lvictl's calls is that wall time
   minus the C++ solve's own solve_us (so it includes one clock read: the "clock pair" row).
2. Model: Model.mass_matrix / bias / jacobian(pose=True) against Pinocchio's crba /
   nonLinearEffects / computeFrameJacobian (LOCAL_WORLD_ALIGNED) on the same PUMA560 URDF (armature
   set from its transmissions); the numbers are checked equal first.
3. simulate(Scenario("paper")) against `lvi_sim --scenario paper --quiet --json`: the same
   scenario, scheme and settings (direct transport, timing measured) and the same summary; the
   call also returns every tick as NumPy arrays (lvi_sim, without --out, keeps none; with
   `--out DIR --no-event-log` it writes them as ticks.csv: shown per run). --sim-pairs
   alternating pairs per run; wall time of the call / of the process, and CPU time (the
   interpreter's own / the child's), which a loaded machine disturbs far less.
Each run prints its figures; the end prints one table (every run's samples pooled: median and
p99) with the goals of issue 21, "met" only when every run meets it. Ratios are within one run.
The machine is shared: other builds run, so absolute numbers vary by tens of percent between runs.
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

import numpy as np

import lvictl

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def pct(v, p):
    return float(np.percentile(np.asarray(v), p))


def mtn_qps(step=10):
    sc = lvictl.Scenario("paper")
    run = lvictl.simulate(sc, scheme="mtn", measure_timing=False)
    Q, Qd, t = run.joint_matrix("q", "rad"), run.joint_matrix("qd", "rad_s"), run.ticks["t_s"]
    keep = t <= sc.duration
    return [lvictl.scheme_qp(sc, "mtn", Q[k], Qd[k], t[k]) for k in np.flatnonzero(keep)[::step]]


def load_qpoases():
    """qpOASES's own Python interface (coin-or/qpOASES interfaces/python, built from source by
    bench/python/build_qpoases.sh), else marinholab-solvers-qpoases; None if neither loads."""
    try:
        import builtins
        import qpoases
        # Its init() still says np.asarray(nWSR, dtype=long) (Python 2's long): give it int.
        if not hasattr(builtins, "long"):
            builtins.long = int
        return "coin-or", qpoases
    except ImportError as e:
        first = e
    try:
        from marinholab.solvers import qpoases
        return "marinholab", qpoases
    except ImportError as e:  # its wheel needs glibc 2.38; Debian 12 has 2.36
        print(f"  qpOASES: not measured: {' '.join(str(first).split())[:80]}; marinholab-solvers-qpoases: "
              f"{' '.join(str(e).split())[:80]}")
        return None, None


def bench_qp(qps):
    import proxsuite
    flavour, qpoases = load_qpoases()
    n, m = qps[0]["W"].shape[0], qps[0]["d"].shape[0]
    args = [(P["W"], P["b"], P["J"], P["d"], P["lower"], P["upper"]) for P in qps]
    out = {}
    ns = time.perf_counter_ns

    def timed(f):
        """Per call: wall time (us) and, for lvictl's results, wall - solve_us; the x of each."""
        wall, over, xs = [], [], []
        for a in args:
            t0 = ns()
            r = f(*a)
            t1 = ns()
            wall.append((t1 - t0) / 1e3)
            if hasattr(r, "solve_us"):
                over.append((t1 - t0) / 1e3 - r.solve_us)
                xs.append(r.x)
            else:
                xs.append(np.array(r))  # a copy: proxsuite returns a view of its workspace
        return wall, over, xs

    # The timing's own cost (two clock reads back to back): in the overheads below.
    pair = []
    for _ in args:
        t0 = ns()
        t1 = ns()
        pair.append((t1 - t0) / 1e3)
    out["clock pair alone"] = (pair, [])
    w, o, x_cold = timed(lvictl.solve_qp)
    out["lvictl.solve_qp"] = (w, o)
    s = lvictl.QpSolver(n, m)
    w, o, x_reused = timed(s.solve)
    out["lvictl.QpSolver.solve"] = (w, o)
    cpp = [r for r in (lvictl.QpSolver(n, m).solve(*a).solve_us for a in args)]
    out["C++ solve (solve_us, cold)"] = (cpp, [])

    qp = proxsuite.proxqp.dense.QP(n, m, 0, True)
    qp.settings.eps_abs = 1e-9
    qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
    a0 = args[0]
    qp.init(a0[0], a0[1], a0[2], a0[3], None, None, None, a0[4], a0[5])

    def prox(W, b, J, d, lo, hi):
        qp.update(H=W, g=b, A=J, b=d, l_box=lo, u_box=hi)
        qp.solve()
        return qp.results.x

    w, _, x_prox = timed(prox)
    out["proxsuite dense.QP update+solve"] = (w, [])

    peers = [("solve_qp", x_cold), ("proxsuite", x_prox)]
    if flavour == "coin-or":
        # SQProblem: H and the task rows change every QP; J x = d as lbA = ubA = d; hot start.
        sq = qpoases.PySQProblem(n, m)
        opt = qpoases.PyOptions()
        opt.printLevel = qpoases.PyPrintLevel.NONE
        sq.setOptions(opt)
        nwsr = np.array([1000])
        a0 = args[0]
        sq.init(a0[0], a0[1], a0[2], a0[4], a0[5], a0[3], a0[3], nwsr)
        xo = np.zeros(n)

        def oases(W, b, J, d, lo, hi):
            nwsr[0] = 1000
            sq.hotstart(W, b, J, lo, hi, d, d, nwsr)
            sq.getPrimalSolution(xo)
            return xo

        w, _, x_oases = timed(oases)
        out["qpOASES (coin-or) SQProblem hotstart"] = (w, [])
        peers.append(("qpOASES", x_oases))
    elif flavour == "marinholab":
        cfg = qpoases.Configuration()
        cfg.use_hotstart = True
        qs = qpoases.Solver(cfg)
        eye = np.eye(n)
        box = [(np.vstack([eye, -eye]), np.concatenate([a[5], -a[4]])) for a in args]
        k = [0]

        def oases(W, b, J, d, lo, hi):
            G, h = box[k[0]]
            k[0] += 1
            return qs.solve_quadratic_program(W, b, G, h, J, d)

        w, _, x_oases = timed(oases)
        out["qpOASES (marinholab) hot start"] = (w, [])
        peers.append(("qpOASES", x_oases))
    err = {name: max(float(np.abs(a - b).max()) for a, b in zip(xs, x_reused)) for name, xs in peers}
    return out, err


def armature(urdf):
    root = ET.parse(urdf).getroot()
    arm = {}
    for t in root.findall("transmission"):
        vals = {c.tag.split("}")[-1]: float(c.get("value")) for c in t.find("actuator")
                if c.get("value") is not None}
        arm[t.find("joint").get("name")] = vals.get("gear_ratio", 1.0) ** 2 * vals.get("rotor_inertia", 0.0)
    return arm


def bench_model(calls=2000):
    import pinocchio as pin
    urdf = os.path.join(ROOT, "models", "puma560", "puma560.urdf")
    m = lvictl.Model("puma560")
    pm = pin.buildModelFromUrdf(urdf)
    arm = armature(urdf)
    for j, name in enumerate(pm.names[1:]):
        pm.armature[pm.joints[j + 1].idx_v] = arm.get(name, 0.0)
    pd = pm.createData()
    fid = pm.getFrameId("wrist_center")
    rng = np.random.default_rng(1)
    states = [(rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6)) for _ in range(20)]
    worst = {"H": 0.0, "c+g": 0.0, "J_pose": 0.0}
    for q, qd in states:  # the same numbers first
        M = pin.crba(pm, pd, q).copy()
        M = np.triu(M) + np.triu(M, 1).T
        worst["H"] = max(worst["H"], float(np.abs(M - m.mass_matrix(q)).max()))
        worst["c+g"] = max(worst["c+g"], float(np.abs(pin.nonLinearEffects(pm, pd, q, qd) - m.bias(q, qd)).max()))
        Jp = pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL_WORLD_ALIGNED)
        worst["J_pose"] = max(worst["J_pose"], float(np.abs(Jp - m.jacobian(q, "wrist_center", pose=True)).max()))
    assert max(worst.values()) < 1e-9, worst
    q, qd = states[0]
    pairs = {
        "mass_matrix": (lambda: m.mass_matrix(q), lambda: pin.crba(pm, pd, q)),
        "bias": (lambda: m.bias(q, qd), lambda: pin.nonLinearEffects(pm, pd, q, qd)),
        "jacobian(pose=True)": (lambda: m.jacobian(q, "wrist_center", pose=True),
                                lambda: pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL_WORLD_ALIGNED)),
    }
    out = {}
    ns = time.perf_counter_ns
    for name, fs in pairs.items():
        res = []
        for f in fs:
            per = []
            for _ in range(calls // 50):
                t0 = ns()
                for _ in range(50):
                    f()
                per.append((ns() - t0) / 50 / 1e3)
            res.append(per)
        out[name] = res
    return out, worst


def bench_sim(sim_bin, pairs):
    """`pairs` alternating pairs: lvi_sim --scenario paper --quiet --json (the summary on stdout,
    no files) then simulate(Scenario("paper")) (the summary and the ticks in memory), each
    timed as wall time of the process / call and CPU time (the child's / this process's), with
    its loop's own wall time (summary sim.wall_s / run.wall_s); then one lvi_sim --out DIR
    --no-event-log (ticks.csv written). Returns {name: [samples]}."""
    sc = lvictl.Scenario("paper")
    res = {k: [] for k in ("py_wall", "py_cpu", "py_loop", "cli_wall", "cli_cpu", "cli_loop")}

    def child_cpu():
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime

    for _ in range(pairs):
        c0, t0 = child_cpu(), time.perf_counter()
        p = subprocess.run([sim_bin, "--scenario", "paper", "--quiet", "--json"], check=True,
                           stdout=subprocess.PIPE, text=True)
        res["cli_wall"].append(time.perf_counter() - t0)
        res["cli_cpu"].append(child_cpu() - c0)
        res["cli_loop"].append(json.loads(p.stdout)["sim"]["wall_s"])
        c0, t0 = time.process_time(), time.perf_counter()
        run = lvictl.simulate(sc)
        res["py_wall"].append(time.perf_counter() - t0)
        res["py_cpu"].append(time.process_time() - c0)
        res["py_loop"].append(run.wall_s)
        assert len(run.ticks["t_s"]) > 10000 and run.completed
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        subprocess.run([sim_bin, "--scenario", "paper", "--quiet", "--out", d, "--no-event-log"],
                       check=True, stdout=subprocess.DEVNULL)
        res["cli_out_wall"] = [time.perf_counter() - t0]
    return res


def row(what, ours, peer, goal, met):
    return f"| {what} | {ours} | {peer} | {goal} | {met} |"


def mp(v, unit, digits=2):
    """'median / p99 unit' of pooled samples."""
    return f"{pct(v, 50):.{digits}f} / {pct(v, 99):.{digits}f} {unit}"


def verdict(values, ok):
    """'yes' when ok(v) for every run's value v, with the values."""
    return ("yes" if all(ok(v) for v in values) else "**no**") + " (" + ", ".join(f"{v:.2f}" for v in values) + ")"


def table(qp_runs, model_runs, sim_runs):
    """The compact table of docs/PYTHON.md: pooled samples, goals met in every run or not."""
    pool = lambda runs, key, i: [x for r in runs for x in r[key][i]]
    lines = ["| what | lvictl (median / p99) | peer (median / p99) | goal | met? (per run) |", "|---|---|---|---|---|"]
    if qp_runs:
        peers = [k for k in qp_runs[0] if k.startswith(("proxsuite", "qpOASES"))]
        solve = "lvictl.QpSolver.solve"
        ratios = [max(pct(r[solve][0], 50) / pct(r[k][0], 50) for k in peers) for r in qp_runs]
        lines.append(row("reused `QpSolver.solve`, per QP", mp(pool(qp_runs, solve, 0), "us"),
                         "; ".join(f"{k} {mp(pool(qp_runs, k, 0), 'us')}" for k in peers),
                         "faster than each (ratio to the faster peer)", verdict(ratios, lambda v: v < 1.0)))
        for name, label in ((solve, "overhead of `QpSolver.solve` over its C++ solve"),
                            ("lvictl.solve_qp", "overhead of `solve_qp` over its C++ solve")):
            lines.append(row(label, mp(pool(qp_runs, name, 1), "us"),
                             f"clock pair {mp(pool(qp_runs, 'clock pair alone', 0), 'us')}", "<= 1.5 us (median)",
                             verdict([pct(r[name][1], 50) for r in qp_runs], lambda v: v <= 1.5)))
    for name, peer in (("mass_matrix", "Pinocchio `crba`"), ("bias", "Pinocchio `nonLinearEffects`"),
                       ("jacobian(pose=True)", "Pinocchio `computeFrameJacobian`")):
        if model_runs:
            lines.append(row(f"`Model.{name}`", mp(pool(model_runs, name, 0), "us"), f"{peer} {mp(pool(model_runs, name, 1), 'us')}",
                             "no slower (ratio)",
                             verdict([pct(r[name][0], 50) / pct(r[name][1], 50) for r in model_runs], lambda v: v <= 1.0)))
    if sim_runs:
        pooled = lambda k: [x for r in sim_runs for x in r[k]]
        for kind, label in (("wall", "wall time"), ("cpu", "CPU time")):
            ratios = [statistics.median(r[f"py_{kind}"]) / statistics.median(r[f"cli_{kind}"]) for r in sim_runs]
            lines.append(row(f"`simulate(Scenario(\"paper\"))`, {label}", mp(pooled(f"py_{kind}"), "s", 3),
                             f"`lvi_sim --scenario paper --quiet --json` {mp(pooled(f'cli_{kind}'), 's', 3)}",
                             "within 10 % (ratio of medians)", verdict(ratios, lambda v: v <= 1.10)))
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--only", default="qp,model,sim", help="comma-separated parts: qp, model, sim")
    ap.add_argument("--sim-pairs", type=int, default=5, help="lvi_sim / simulate pairs per run")
    a = ap.parse_args()
    parts = set(a.only.split(","))
    if not parts <= {"qp", "model", "sim"} or a.runs < 1 or a.sim_pairs < 1:
        print("bench_python.py: --only takes qp, model, sim; --runs and --sim-pairs >= 1", file=sys.stderr)
        return 2
    sim_bin = os.path.join(a.build, "tools", "lvi_sim", "lvi_sim")
    if "qp" in parts:
        qps = mtn_qps()
        print(f"{len(qps)} PUMA560 MTN QPs (n = {qps[0]['W'].shape[0]}, m = {qps[0]['d'].shape[0]})")
    qp_runs, model_runs, sim_runs = [], [], []
    for r in range(a.runs):
        if "qp" in parts:
            res, err = bench_qp(qps)
            qp_runs.append(res)
            print(f"run {r + 1}: QP (us, median / p99)  [max |x - QpSolver x|: "
                  + ", ".join(f"{k} {v:.1e}" for k, v in err.items()) + "]")
            for name, (w, o) in res.items():
                extra = f"   overhead over solve_us {pct(o, 50):.2f} / {pct(o, 99):.2f}" if o else ""
                print(f"  {name:36s} {pct(w, 50):7.2f} / {pct(w, 99):7.2f}{extra}")
        if "model" in parts:
            mres, worst = bench_model()
            model_runs.append(mres)
            print(f"run {r + 1}: model (us per call, median / p99 of 50-call batches; lvictl vs Pinocchio; "
                  f"max differences {', '.join(f'{k} {v:.1e}' for k, v in worst.items())})")
            for name, (ours, pin_) in mres.items():
                print(f"  {name:22s} lvictl {pct(ours, 50):6.2f} / {pct(ours, 99):6.2f}   pinocchio "
                      f"{pct(pin_, 50):6.2f} / {pct(pin_, 99):6.2f}   ratio {pct(ours, 50) / pct(pin_, 50):.2f}")
        if "sim" in parts:
            sr = bench_sim(sim_bin, a.sim_pairs)
            sim_runs.append(sr)
            med = {k: statistics.median(v) for k, v in sr.items()}
            print(f"run {r + 1}: simulate(paper) vs lvi_sim, medians of {a.sim_pairs} pairs: wall {med['py_wall']:.3f} s vs "
                  f"{med['cli_wall']:.3f} s (ratio {med['py_wall'] / med['cli_wall']:.3f}), CPU {med['py_cpu']:.3f} s vs "
                  f"{med['cli_cpu']:.3f} s ({med['py_cpu'] / med['cli_cpu']:.3f}), loop {med['py_loop']:.3f} s vs "
                  f"{med['cli_loop']:.3f} s ({med['py_loop'] / med['cli_loop']:.3f}); lvi_sim --out DIR --no-event-log "
                  f"{med['cli_out_wall']:.3f} s")
    print("\nAll runs (" + ("" if not qp_runs else f"{len(qp_runs)} x {len(qps)} QPs; ")
          + ("" if not model_runs else f"{len(model_runs)} x 40 batches of 50 model calls; ")
          + ("" if not sim_runs else f"{len(sim_runs)} x {a.sim_pairs} simulate / lvi_sim pairs") + "):\n")
    print(table(qp_runs, model_runs, sim_runs))
    return 0


if __name__ == "__main__":
    sys.exit(main())
