#!/usr/bin/env python3
"""Figures of the paper reproduction from lvi_sim outputs (the logger's per-tick CSV).

  plot_figures.py --runs DIR --scenarios paper,tool,limits --out docs/figures

DIR/<scenario>/<scheme>/{summary.json,ticks.csv} as written by
`lvi_sim --scenario scenarios/<scenario>.toml --all-schemes --out DIR/<scenario>`.
End-effector positions (3-D path, stick figures) come from lvictl.Model.position on a subsample
of rows: the CSV has no Cartesian column. Run with the lvictl package importable (docs/PYTHON.md:
pip install ., or PYTHONPATH=<build>/python as tools/reproduce.sh does).

Writes PNG files (dpi 100) and prints one line per file. Any error: one line on stderr, exit 2.
"""
import argparse
import io
import json
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np
from PIL import Image  # (Debian python3-pil, a matplotlib dependency)

import lvictl
import lvictl.results as L

DPI = 100
STRIDE = 10  # plot every 10th tick (100 Hz) for time series
COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]
SCHEME_LABEL = {"mtn": "MTN", "iwt": "IWT", "man": "MAN", "mke": "MKE", "mvn": "MVN",
                "conventional_mtn": "conventional MTN", "pinv_man": "pseudoinverse MAN",
                "pinv_mvn": "pseudoinverse MVN"}
SCHEME_COLOR = {"mtn": "tab:blue", "iwt": "tab:orange", "man": "tab:green", "mke": "tab:red",
                "mvn": "tab:purple", "conventional_mtn": "black", "pinv_man": "tab:brown", "pinv_mvn": "tab:gray"}
# The arm drawn as a chain of frame origins (base -> shoulder -> elbow -> forearm -> wrist -> tool).
STICK_FRAMES = ["base_link", "link2", "link3", "link4", "wrist_center", "tool0"]


def failure_time(run):
    """The divergence time, else the first limit violation (URDF limits, the summary's)."""
    s = run.summary
    if s.get("divergence_time_s") is not None:
        return float(s["divergence_time_s"]), "diverged"
    first = None
    for kind, arr in s.get("limit_details", {}).items():
        if not isinstance(arr, list):
            continue
        for j, d in enumerate(arr):
            t = d.get("first_time_s")
            if t is not None and (first is None or t < first[0]):
                first = (float(t), f"joint {j + 1} {kind} limit")
    return first if first else (None, None)


def mark_failure(ax, run):
    t, what = failure_time(run)
    if t is None:
        return
    ax.axvline(t, color="red", ls="--", lw=1)
    ax.annotate(f"{what}\nt = {t:.2f} s", xy=(t, 0.97), xycoords=("data", "axes fraction"),
                va="top", ha="left", fontsize=7, color="red")


def joint_lines(ax, t, y, ylabel, title):
    for i in range(y.shape[1]):
        ax.plot(t[::STRIDE], y[::STRIDE, i], lw=0.9, label=f"joint {i + 1}", color=COLORS[i % len(COLORS)])
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(True, lw=0.3)


def save(fig, path):
    """PNG at DPI, reduced to a 96-colour palette (line plots lose nothing visible; files are
    about a quarter of the size)."""
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, dpi=DPI, format="png", metadata={"Software": None})
    plt.close(fig)
    buf.seek(0)
    img = Image.open(buf).convert("RGB").quantize(colors=96, method=Image.Quantize.MEDIANCUT)
    img.save(path, optimize=True)
    print(f"plot_figures: wrote {path} ({os.path.getsize(path) // 1024} KiB)")


def fig3(runs, name, out):
    """Like the paper's Fig. 3: conventional MTN against QP MTN."""
    if "conventional_mtn" not in runs or "mtn" not in runs:
        return None
    fig, axes = plt.subplots(2, 2, figsize=(9, 6), sharex=True)
    for col, scheme in enumerate(["conventional_mtn", "mtn"]):
        r = runs[scheme]
        lab = SCHEME_LABEL[scheme] + ("" if scheme.startswith("conv") else " (QP)")
        joint_lines(axes[0, col], r.t, r.qd, "joint velocity (rad/s)", f"{lab}: joint velocities")
        joint_lines(axes[1, col], r.t, r.tau, "joint torque (N·m)", f"{lab}: joint torques")
        for ax in axes[:, col]:
            mark_failure(ax, r)
    axes[0, 0].legend(fontsize=7, ncol=2)
    fig.suptitle(f"Scenario '{name}': conventional MTN vs QP MTN (cf. paper Fig. 3)", fontsize=10)
    path = os.path.join(out, f"fig3_mtn_{name}.png")
    save(fig, path)
    return path


def fig4(runs, name, out):
    """Like Fig. 4: the torques of each QP scheme."""
    schemes = [s for s in L.QP_SCHEMES if s in runs]
    fig, axes = plt.subplots(len(schemes), 1, figsize=(8, 1.9 * len(schemes)), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, s in zip(axes, schemes):
        r = runs[s]
        joint_lines(ax, r.t, r.tau, "τ (N·m)", f"{SCHEME_LABEL[s]} (QP)")
        mark_failure(ax, r)
        ax.label_outer()
    axes[0].legend(fontsize=6, ncol=6, loc="upper right")
    fig.suptitle(f"Scenario '{name}': joint torques of the QP schemes (cf. paper Fig. 4)", fontsize=10)
    path = os.path.join(out, f"fig4_torques_{name}.png")
    save(fig, path)
    return path


def positions(urdf, qs, frames):
    """[len(qs)][len(frames)][3]: the frames' positions (lvictl.Model, the controller's model)."""
    m = lvictl.Model(urdf)
    return np.array([[m.position(np.asarray(q, dtype=float), f) for f in frames] for q in qs])


def fig5(runs, name, scenario, out, n_path=50, n_stick=8):
    """Like Fig. 5: the end-effector path in 3-D and stick figures of the arm at intervals."""
    schemes = [s for s in L.QP_SCHEMES if s in runs]
    ee = scenario.get("frame", "wrist_center")
    urdf = scenario["urdf_path"]
    fig = plt.figure(figsize=(2.9 * len(schemes), 3.4))
    for k, s in enumerate(schemes):
        r = runs[s]
        rows = np.linspace(0, len(r.t) - 1, n_path).round().astype(int)
        path = positions(urdf, r.q[rows], [ee])[:, 0, :]
        sticks_rows = np.linspace(0, np.searchsorted(r.t, r.duration), n_stick).round().astype(int)
        sticks_rows = np.minimum(sticks_rows, len(r.t) - 1)
        frames = STICK_FRAMES if ee == "tool0" else STICK_FRAMES[:-1]
        sticks = positions(urdf, r.q[sticks_rows], frames)
        ax = fig.add_subplot(1, len(schemes), k + 1, projection="3d")
        for i, st in enumerate(sticks):
            ax.plot(st[:, 0], st[:, 1], st[:, 2], "-o", ms=1.5, lw=0.8,
                    color=plt.cm.viridis(i / max(1, len(sticks) - 1)))
        ax.plot(path[:, 0], path[:, 1], path[:, 2], "r-", lw=1.5, label=f"{ee} path")
        ax.set_xlabel("x (m)", fontsize=7, labelpad=-2)
        ax.set_ylabel("y (m)", fontsize=7, labelpad=-2)
        ax.set_zlabel("z (m)", fontsize=7, labelpad=-2)
        ax.tick_params(labelsize=6, pad=0)
        ax.set_title(f"{SCHEME_LABEL[s]}" + (" (diverged)" if r.summary.get("diverged") else ""), fontsize=9)
        ax.view_init(elev=25, azim=-60)
        if k == 0:
            ax.legend(fontsize=6, loc="upper left")
    fig.suptitle(f"Scenario '{name}': motion trajectories, {len(sticks_rows)} arm poses over "
                 f"0…{r.duration:g} s, dark → light (cf. paper Fig. 5)", fontsize=10)
    p = os.path.join(out, f"fig5_motion_{name}.png")
    save(fig, p)
    return p


def fig_ee_error(runs, name, out):
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for s, r in runs.items():
        e = np.maximum(r.ee_error[::STRIDE], 1e-12)
        ax.semilogy(r.t[::STRIDE], e, lw=0.9, color=SCHEME_COLOR[s],
                    ls="-" if r.is_qp else "--", label=SCHEME_LABEL[s] + (" (QP)" if r.is_qp else ""))
    ax.axhline(1e-4, color="k", lw=0.8, ls=":", label="1e-4 m")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("end-effector error |r_d − r| (m)")
    ax.set_title(f"Scenario '{name}': end-effector position error (floored at 1e-12 m)", fontsize=10)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7, ncol=3)
    p = os.path.join(out, f"ee_error_{name}.png")
    save(fig, p)
    return p


def fig_solver(runs, name, out):
    schemes = [s for s in L.QP_SCHEMES if s in runs]
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for s in schemes:
        r = runs[s]
        c = SCHEME_COLOR[s]
        axes[0].plot(r.t, r.iterations, lw=0.6, color=c, label=SCHEME_LABEL[s])
        axes[1].semilogy(r.t, np.maximum(r.solve_us, 1e-2), lw=0.4, color=c, label=SCHEME_LABEL[s])
    axes[0].set_ylabel("solver iterations per tick")
    axes[1].set_ylabel("solve time per tick (µs)")
    axes[1].set_xlabel("time t (s)")
    axes[0].set_title(f"Scenario '{name}': LVI solver work per tick (QP schemes; wall time on a "
                      "shared 2-core machine)", fontsize=9)
    for ax in axes:
        ax.grid(True, which="both", lw=0.3)
    axes[0].legend(fontsize=7, ncol=5)
    p = os.path.join(out, f"solver_{name}.png")
    save(fig, p)
    return p


def fig_limits(runs, name, scenario, out):
    """max_i |qd_i| / qd_max_i and max_i |qdd_i| / qdd_max_i over time (scenario limits)."""
    lim = scenario["limits_effective"]
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for s, r in runs.items():
        c = SCHEME_COLOR[s]
        ls = "-" if r.is_qp else "--"
        lab = SCHEME_LABEL[s] + (" (QP)" if r.is_qp else "")
        v = np.max(np.abs(r.qd) / lim["qd_max"], axis=1)
        with np.errstate(invalid="ignore"):
            a = np.nanmax(np.abs(r.qdd[1:]) / lim["qdd_max"], axis=1)
        axes[0].plot(r.t[::STRIDE], v[::STRIDE], lw=0.9, ls=ls, color=c, label=lab)
        axes[1].plot(r.t[1::STRIDE], a[::STRIDE], lw=0.9, ls=ls, color=c, label=lab)
    for ax in axes:
        ax.axhline(1.0, color="k", lw=0.8, ls=":")
        ax.grid(True, which="both", lw=0.3)
    # Diverging runs reach 100x their limits; the interesting range is around 1.
    axes[0].set_ylim(0.0, 2.0)
    axes[0].set_ylabel("max_i |q̇_i| / q̇_max,i (–)\n(clipped at 2)")
    axes[1].set_ylabel("max_i |q̈_i| / q̈_max,i (–)\n(log, clipped)")
    axes[1].set_yscale("log")
    axes[1].set_ylim(1e-3, 1e2)
    axes[1].set_xlabel("time t (s)")
    axes[0].set_title(f"Scenario '{name}': use of the scenario's velocity and acceleration limits "
                      "(1 = at the limit)", fontsize=9)
    axes[0].legend(fontsize=7, ncol=4)
    p = os.path.join(out, f"limits_use_{name}.png")
    save(fig, p)
    return p


class OneLineParser(argparse.ArgumentParser):
    """Usage errors as one line on stderr, exit status 2 (the project's CLI convention)."""

    def error(self, message):
        self.exit(2, f"%s: %s (see --help)\n" % ("plot_figures", message))


def main():
    ap = OneLineParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", required=True, help="directory with <scenario>/<scheme>/ run outputs")
    ap.add_argument("--scenarios", default="paper,tool,limits", help="comma-separated scenario names")
    ap.add_argument("--scenario-dir", default=None, help="folder of <scenario>.toml (default: repo scenarios/)")
    ap.add_argument("--out", required=True, help="output folder for the PNG files")
    ap.add_argument("--lvi-model", help="ignored (positions come from lvictl.Model; kept for old command lines)")
    ap.add_argument("--motion", default="paper,tool", help="scenarios that get the 3-D motion figure")
    ap.add_argument("--torques", default="paper,paper_exact,tool", help="scenarios that get the Fig. 3 and Fig. 4 figures")
    a = ap.parse_args()
    repo = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
    sdir = a.scenario_dir or os.path.join(repo, "scenarios")
    os.makedirs(a.out, exist_ok=True)
    motion = set(x for x in a.motion.split(",") if x)
    torques = set(x for x in a.torques.split(",") if x)
    for name in [x for x in a.scenarios.split(",") if x]:
        sc = L.load_scenario(os.path.join(sdir, f"{name}.toml"), repo)
        runs = L.load_runs(a.runs, name, sc)
        if name in torques:
            fig3(runs, name, a.out)
            fig4(runs, name, a.out)
        if name in motion:
            fig5(runs, name, sc, a.out)
        fig_ee_error(runs, name, a.out)
        fig_solver(runs, name, a.out)
        if sc["limits_overridden"]:
            fig_limits(runs, name, sc, a.out)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Exception as e:  # one line, exit status 2 (project CLI convention)
        print(f"plot_figures: {type(e).__name__}: {' '.join(str(e).split())}", file=sys.stderr)
        sys.exit(2)
