"""lvictl.results: the measures of docs/RESULTS.md over lvi_sim --out directories (read with
lvictl.read_run) and the scenario's limits (lvictl.Scenario.limits, the controller's own).

Shared by tools/results/make_results.py and tools/plot/plot_figures.py. Pure functions of the
files: no clock, no randomness, so the same run directory gives the same numbers.

Units follow the logger's CSV (metrics/run_metrics.cc WriteCsvHeader): s, rad, rad/s,
rad/s^2, N*m, us, m; a prismatic joint's in m, m/s, m/s^2, N.
"""
import os
import tomllib

import numpy as np

from . import _lvictl
from ._run import count_joints, joint_column, read_run

QP_SCHEMES = ["mtn", "iwt", "man", "mke", "mvn"]
CONVENTIONAL_SCHEMES = ["conventional_mtn", "pinv_man", "pinv_mvn"]
ALL_SCHEMES = QP_SCHEMES + CONVENTIONAL_SCHEMES
# Velocity-level QP schemes (x = qd) and acceleration-level ones (x = qdd), paper Section II.
VELOCITY_LEVEL = {"mke", "mvn", "pinv_mvn"}

LIMIT_TOLERANCE = 1e-9  # the logger's default absolute slack (MetricsSettings::limit_tolerance)


class RunError(RuntimeError):
    pass


def joint_count(cols):
    n = count_joints(cols)
    if n == 0:
        raise RunError("CSV has no q0_rad or q0_m column")
    return n


def matrix(cols, prefix, suffix, n):
    return np.column_stack([joint_column(cols, prefix, i, suffix) for i in range(n)])


def urdf_limits(urdf_path):
    """The URDF's limits as the model reads them (lvictl.Model(urdf_path).limits)."""
    return _lvictl.Model(urdf_path).limits


def load_scenario(path, repo_root):
    """The scenario TOML plus 'urdf_path', 'urdf_limits' and 'limits_effective' (the URDF's
    limits with the scenario's overrides, as the controller applies them: Scenario.limits)."""
    with open(path, "rb") as f:
        sc = tomllib.load(f)
    try:
        scenario = _lvictl.Scenario(path)
    except (ValueError, FileNotFoundError) as e:
        raise RunError(str(e)) from None
    urdf_path = scenario.urdf
    if not os.path.exists(urdf_path):
        raise RunError(f"{path}: urdf '{sc.get('urdf')}' not found")
    sc["urdf_path"] = urdf_path
    sc["urdf_limits"] = urdf_limits(urdf_path)
    sc["limits_effective"] = scenario.limits()
    sc["limits_overridden"] = bool(sc.get("limits", {}))
    sc["source_path"] = path
    return sc


class Run:
    """One lvi_sim --out directory of one scheme on one scenario."""

    def __init__(self, directory, scenario):
        self.dir = directory
        self.scenario = scenario
        try:
            run = read_run(directory)
        except (FileNotFoundError, ValueError) as e:
            raise RunError(str(e)) from None
        self.summary = run.summary
        self.scheme = self.summary["scheme"]
        self.cols = {k: v for k, v in run.ticks.items() if v.dtype.kind == "f"}
        self.status = list(run.ticks.get("solver_status", []))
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
