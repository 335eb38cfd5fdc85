#!/usr/bin/env python3
"""lvictl's Python calls against their C++ cost and their Python peers (docs/PYTHON.md, "Speed").

  PYTHONPATH=build/python /opt/lvictl/bench-venv/bin/python bench/python/bench_python.py [--runs 5]

1. QPs: the PUMA560 MTN QPs of the paper's closed loop (every 10th tick of simulate(paper, mtn)),
   solved in sequence by lvictl.solve_qp (a cold solver per call), a reused lvictl.QpSolver,
   proxsuite's dense.QP (update + solve, warm-started from the previous result, box constraints)
   and qpOASES's own Python interface (SQProblem hotstart, J x = d as two-sided rows; built from
   source by bench/python/build_qpoases.sh, as no wheel installs here). The
   overhead of lvictl's calls is their wall time minus the C++ solve's own solve_us.
2. Model: Model.mass_matrix / bias / jacobian(pose=True) against Pinocchio's crba /
   nonLinearEffects / computeFrameJacobian (LOCAL_WORLD_ALIGNED) on the same PUMA560 URDF (armature
   set from its transmissions); the numbers are checked equal first.
3. simulate(Scenario("paper")) (ticks in memory) against `lvi_sim --scenario paper` (no files)
   and `lvi_sim ... --out DIR --no-event-log` (ticks.csv written), wall time of the call / process.
Medians and p99 over calls, each run printed; ratios are within one run. The machine is shared:
other builds run, so absolute numbers vary by tens of percent between runs.
"""
import argparse
import os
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
        wall, over, xs = [], [], []
        for a in args:
            t0 = ns()
            r = f(a)
            t1 = ns()
            wall.append((t1 - t0) / 1e3)
            if hasattr(r, "solve_us"):
                over.append((t1 - t0) / 1e3 - r.solve_us)
                xs.append(r.x)
            elif r is not a:
                xs.append(np.array(r))  # a copy: proxsuite returns a view of its workspace
        return wall, over, xs

    # The harness's own cost (the lambda, the argument unpacking, one clock read), in the
    # overheads below; printed so it can be told apart from the binding's.
    w, _, _ = timed(lambda a: a)
    out["harness alone (lambda a: a)"] = (w, [])
    w, o, x_cold = timed(lambda a: lvictl.solve_qp(*a))
    out["lvictl.solve_qp"] = (w, o)
    s = lvictl.QpSolver(n, m)
    w, o, x_reused = timed(lambda a: s.solve(*a))
    out["lvictl.QpSolver.solve"] = (w, o)
    cpp = [r for r in (lvictl.QpSolver(n, m).solve(*a).solve_us for a in args)]
    out["C++ solve (solve_us)"] = (cpp, [])

    qp = proxsuite.proxqp.dense.QP(n, m, 0, True)
    qp.settings.eps_abs = 1e-9
    qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
    a0 = args[0]
    qp.init(a0[0], a0[1], a0[2], a0[3], None, None, None, a0[4], a0[5])

    def prox(a):
        qp.update(H=a[0], g=a[1], A=a[2], b=a[3], l_box=a[4], u_box=a[5])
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

        def oases(a):
            nwsr[0] = 1000
            sq.hotstart(a[0], a[1], a[2], a[4], a[5], a[3], a[3], nwsr)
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

        def oases(a):
            G, h = box[k[0]]
            k[0] += 1
            return qs.solve_quadratic_program(a[0], a[1], G, h, a[2], a[3])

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


def bench_sim(sim_bin):
    """simulate(paper) (ticks in memory, no file) against lvi_sim on the same run with no
    output files (its summary only) and with --out DIR --no-event-log (it writes ticks.csv)."""
    sc = lvictl.Scenario("paper")
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        subprocess.run([sim_bin, "--scenario", "paper", "--quiet"], check=True, stdout=subprocess.DEVNULL)
        cli = time.perf_counter() - t0
        t0 = time.perf_counter()
        run = lvictl.simulate(sc)
        py = time.perf_counter() - t0
        t0 = time.perf_counter()
        subprocess.run([sim_bin, "--scenario", "paper", "--quiet", "--out", d, "--no-event-log"],
                       check=True, stdout=subprocess.DEVNULL)
        cli_out = time.perf_counter() - t0
    assert len(run.ticks["t_s"]) > 10000
    return py, cli, cli_out, run.wall_s


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    a = ap.parse_args()
    sim_bin = os.path.join(a.build, "tools", "lvi_sim", "lvi_sim")
    qps = mtn_qps()
    print(f"{len(qps)} PUMA560 MTN QPs (n = {qps[0]['W'].shape[0]}, m = {qps[0]['d'].shape[0]})")
    qp_runs, model_runs, sim_runs = [], [], []
    for r in range(a.runs):
        res, err = bench_qp(qps)
        qp_runs.append(res)
        print(f"run {r + 1}: QP (us, median / p99)  [max |x - QpSolver x|: "
              + ", ".join(f"{k} {v:.1e}" for k, v in err.items()) + "]")
        for name, (w, o) in res.items():
            extra = f"   overhead over solve_us {pct(o, 50):.2f} / {pct(o, 99):.2f}" if o else ""
            print(f"  {name:34s} {pct(w, 50):7.2f} / {pct(w, 99):7.2f}{extra}")
        mres, worst = bench_model()
        model_runs.append(mres)
        print(f"run {r + 1}: model (us per call, median / p99 of 50-call batches; lvictl vs Pinocchio; "
              f"max differences {', '.join(f'{k} {v:.1e}' for k, v in worst.items())})")
        for name, (ours, pin_) in mres.items():
            print(f"  {name:22s} lvictl {pct(ours, 50):6.2f} / {pct(ours, 99):6.2f}   pinocchio "
                  f"{pct(pin_, 50):6.2f} / {pct(pin_, 99):6.2f}   ratio {pct(ours, 50) / pct(pin_, 50):.2f}")
        py, cli, cli_out, loop = bench_sim(sim_bin)
        sim_runs.append((py, cli, cli_out))
        print(f"run {r + 1}: simulate(paper) {py:.3f} s (loop {loop:.3f} s)  lvi_sim {cli:.3f} s  "
              f"ratio {py / cli:.3f}   lvi_sim --out {cli_out:.3f} s  ratio {py / cli_out:.3f}")
    print("\nmedians over runs:")
    for name in qp_runs[0]:
        w = statistics.median(pct(r[name][0], 50) for r in qp_runs)
        o = [pct(r[name][1], 50) for r in qp_runs if r[name][1]]
        print(f"  {name:34s} median {w:7.2f} us" + (f"   overhead {statistics.median(o):.2f} us" if o else ""))
    for name in model_runs[0]:
        ratio = statistics.median(pct(r[name][0], 50) / pct(r[name][1], 50) for r in model_runs)
        print(f"  {name:22s} lvictl/pinocchio median ratio {ratio:.2f}")
    print(f"  simulate/lvi_sim median ratio {statistics.median(p / c for p, c, _ in sim_runs):.3f}"
          f"   simulate/lvi_sim --out {statistics.median(p / c for p, _, c in sim_runs):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
