"""Reading lvi_sim outputs (summary.json + ticks.csv) and the scenario's limits.

Shared by tools/results/make_results.py and tools/plot/plot_figures.py. Pure functions of the
files: no clock, no randomness, so the same run directory gives the same numbers.

Units follow the logger's CSV (metrics/run_metrics.cc WriteCsvHeader): s, rad, rad/s,
rad/s^2, N*m, us, m.
"""
import csv
import json
import math
import os
import tomllib
import xml.etree.ElementTree as ET

import numpy as np

QP_SCHEMES = ["mtn", "iwt", "man", "mke", "mvn"]
CONVENTIONAL_SCHEMES = ["conventional_mtn", "pinv_man", "pinv_mvn"]
ALL_SCHEMES = QP_SCHEMES + CONVENTIONAL_SCHEMES
# Velocity-level QP schemes (x = qd) and acceleration-level ones (x = qdd), paper Section II.
VELOCITY_LEVEL = {"mke", "mvn", "pinv_mvn"}

LIMIT_TOLERANCE = 1e-9  # the logger's default absolute slack (MetricsSettings::limit_tolerance)


class RunError(RuntimeError):
    pass


def load_csv(path):
    """Returns (columns dict name -> float ndarray, solver_status list of str)."""
    if not os.path.exists(path):
        raise RunError(f"{path}: missing (expected lvi_sim --out output)")
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if not header:
            raise RunError(f"{path}: empty file, expected a header row")
        rows = list(reader)
    if not rows:
        raise RunError(f"{path}: no data rows")
    status_idx = header.index("solver_status") if "solver_status" in header else -1
    cols = {name: np.empty(len(rows)) for i, name in enumerate(header) if i != status_idx}
    status = []
    for r, row in enumerate(rows):
        if len(row) != len(header):
            raise RunError(f"{path}: row {r + 2}: expected {len(header)} fields, got {len(row)}")
        for i, name in enumerate(header):
            if i == status_idx:
                status.append(row[i])
            else:
                cols[name][r] = float(row[i]) if row[i] != "" else math.nan
    return cols, status


def joint_count(cols):
    n = 0
    while f"q{n}_rad" in cols:
        n += 1
    if n == 0:
        raise RunError("CSV has no q0_rad column")
    return n


def matrix(cols, prefix, suffix, n):
    return np.column_stack([cols[f"{prefix}{i}_{suffix}"] for i in range(n)])


def urdf_limits(urdf_path):
    """Position, velocity, effort limits from <limit>, acceleration from <lvictl:limits>."""
    root = ET.parse(urdf_path).getroot()
    q_min, q_max, qd, qdd, tau = [], [], [], [], []
    for j in root.findall("joint"):
        if j.get("type") not in ("revolute", "prismatic", "continuous"):
            continue
        lim = j.find("limit")
        q_min.append(float(lim.get("lower", "-inf")))
        q_max.append(float(lim.get("upper", "inf")))
        qd.append(float(lim.get("velocity", "inf")))
        tau.append(float(lim.get("effort", "inf")))
        acc = math.inf
        for child in j:
            if child.tag.endswith("}limits") and child.get("acceleration"):
                acc = float(child.get("acceleration"))
        qdd.append(acc)
    return {k: np.array(v) for k, v in
            dict(q_min=q_min, q_max=q_max, qd_max=qd, qdd_max=qdd, tau_max=tau).items()}


def _expand(value, n, key):
    v = value if isinstance(value, list) else [value]
    if len(v) == 1:
        v = v * n
    if len(v) != n:
        raise RunError(f"limits.{key}: expected 1 or {n} values, got {len(v)}")
    return np.array(v, dtype=float)


def load_scenario(path, repo_root):
    """The scenario TOML plus 'urdf_path', 'urdf_limits' and 'limits' (URDF + overrides, as
    controller/control/scenario.cc ApplyLimits: absolutes first, then scale factors)."""
    with open(path, "rb") as f:
        sc = tomllib.load(f)
    urdf = sc.get("urdf", "models/puma560/puma560.urdf")
    cand = [os.path.join(os.path.dirname(path), urdf), os.path.join(repo_root, urdf)]
    urdf_path = next((c for c in cand if os.path.exists(c)), None)
    if urdf_path is None:
        raise RunError(f"{path}: urdf '{urdf}' not found")
    base = urdf_limits(urdf_path)
    n = len(base["q_min"])
    lim = {k: v.copy() for k, v in base.items()}
    over = sc.get("limits", {})
    for key in ("q_min", "q_max", "qd_max", "qdd_max", "tau_max"):
        if key in over:
            lim[key] = _expand(over[key], n, key)
    if "q_scale" in over:
        f = _expand(over["q_scale"], n, "q_scale")
        mid, half = (lim["q_min"] + lim["q_max"]) / 2, (lim["q_max"] - lim["q_min"]) / 2
        lim["q_min"], lim["q_max"] = mid - f * half, mid + f * half
    for key, target in (("qd_scale", "qd_max"), ("qdd_scale", "qdd_max"), ("tau_scale", "tau_max")):
        if key in over:
            lim[target] = lim[target] * _expand(over[key], n, key)
    sc["urdf_path"] = urdf_path
    sc["urdf_limits"] = base
    sc["limits_effective"] = lim
    sc["limits_overridden"] = bool(over)
    sc["source_path"] = path
    return sc


class Run:
    """One lvi_sim --out directory of one scheme on one scenario."""

    def __init__(self, directory, scenario):
        self.dir = directory
        self.scenario = scenario
        spath = os.path.join(directory, "summary.json")
        if not os.path.exists(spath):
            raise RunError(f"{spath}: missing (expected lvi_sim --out output)")
        with open(spath) as f:
            self.summary = json.load(f)
        self.scheme = self.summary["scheme"]
        self.cols, self.status = load_csv(os.path.join(directory, "ticks.csv"))
        self.n = joint_count(self.cols)
        c = self.cols
        self.t = c["t_s"]
        self.q = matrix(c, "q", "rad", self.n)
        self.qd = matrix(c, "qd", "rad_s", self.n)
        self.qdd = matrix(c, "qdd", "rad_s2", self.n)
        self.tau = matrix(c, "tau_cmd", "nm", self.n)
        self.ee_error = c["ee_error_m"]
        self.solve_us = c["solve_us"]
        self.iterations = c["iterations"]
        self.dt = 1.0 / float(self.summary.get("rate_hz") or scenario.get("rate_hz", 1000.0))
        self.duration = float(scenario.get("duration", 10.0))

    @property
    def is_qp(self):
        return self.scheme in QP_SCHEMES

    def task_mask(self):
        return self.t <= self.duration + 1e-12

    # --- torque measures -------------------------------------------------------------------
    def max_abs_tau(self):
        return np.nanmax(np.abs(self.tau), axis=0)

    def tau_energy(self):
        """Integral of tau' tau dt over the whole run (rectangle rule, N^2 m^2 s)."""
        return float(np.nansum(np.sum(self.tau ** 2, axis=1)) * self.dt)

    def smoothness(self):
        """Over the task [0, T]: total variation sum_k sum_i |tau_i(k+1) - tau_i(k)| (N*m) and
        integral of |dtau/dt|^2 dt with dtau/dt by forward differences (N^2 m^2 / s)."""
        tau = self.tau[self.task_mask()]
        d = np.diff(tau, axis=0)
        tv = float(np.nansum(np.abs(d)))
        sq = float(np.nansum(d ** 2) / self.dt)
        return tv, sq

    # --- limits ----------------------------------------------------------------------------
    def violations(self, lim, tol=LIMIT_TOLERANCE):
        """Ticks (rows) with at least one joint beyond `lim`, per kind, and the first time."""
        q, qd, qdd, tau = self.q, self.qd, self.qdd, self.tau
        with np.errstate(invalid="ignore"):
            kinds = {
                "position": np.any((q < lim["q_min"] - tol) | (q > lim["q_max"] + tol), axis=1),
                "velocity": np.any(np.abs(qd) > lim["qd_max"] + tol, axis=1),
                "acceleration": np.any(np.abs(qdd) > lim["qdd_max"] + tol, axis=1),
                "torque": np.any(np.abs(tau) > lim["tau_max"] + tol, axis=1),
            }
        out = {}
        for k, m in kinds.items():
            idx = np.flatnonzero(m)
            out[k] = {"count": int(idx.size), "first_time_s": float(self.t[idx[0]]) if idx.size else None}
        return out

    def worst_ratio(self, lim):
        """Per kind, max over ticks and joints of |value| / limit (1 = at the limit)."""
        with np.errstate(invalid="ignore"):
            return {
                "velocity": float(np.nanmax(np.abs(self.qd) / lim["qd_max"])),
                "acceleration": float(np.nanmax(np.abs(self.qdd) / lim["qdd_max"])),
                "torque": float(np.nanmax(np.abs(self.tau) / lim["tau_max"])),
            }

    def bound_activity(self, lim, eta_p, frac=0.95):
        """Fraction of task ticks where some joint uses >= frac of its velocity or acceleration
        limit, or is inside the critical zone of eq. (9) (beyond eta_p of its range, measured
        from the middle)."""
        m = self.task_mask()
        mid, half = (lim["q_min"] + lim["q_max"]) / 2, (lim["q_max"] - lim["q_min"]) / 2
        with np.errstate(invalid="ignore"):
            near_v = np.any(np.abs(self.qd[m]) >= frac * lim["qd_max"], axis=1)
            near_a = np.any(np.abs(self.qdd[m]) >= frac * lim["qdd_max"], axis=1)
            zone = np.any(np.abs(self.q[m] - mid) >= eta_p * half, axis=1)
        total = max(int(m.sum()), 1)
        return {"velocity": near_v.sum() / total, "acceleration": near_a.sum() / total,
                "position_zone": zone.sum() / total,
                "any": (near_v | near_a | zone).sum() / total}

    def solve_percentiles(self):
        s = self.solve_us[np.isfinite(self.solve_us)]
        it = self.iterations[np.isfinite(self.iterations)]
        if s.size == 0:
            return None
        return {"solve_p50_us": float(np.percentile(s, 50)), "solve_p99_us": float(np.percentile(s, 99)),
                "iter_p50": float(np.percentile(it, 50)), "iter_p99": float(np.percentile(it, 99)),
                "iter_max": float(np.max(it))}


def load_runs(runs_dir, scenario_name, scenario):
    """{scheme: Run} for every scheme directory present under runs_dir/scenario_name."""
    base = os.path.join(runs_dir, scenario_name)
    runs = {}
    for scheme in ALL_SCHEMES:
        d = os.path.join(base, scheme)
        if os.path.isdir(d):
            runs[scheme] = Run(d, scenario)
    if not runs:
        raise RunError(f"{base}: no scheme directories (expected lvi_sim --all-schemes --out {base})")
    return runs
