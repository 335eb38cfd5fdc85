#!/usr/bin/env python3
"""The paper's Fig. 3: joint angles and end-effector error of the five QP schemes on the paper's
task (PUMA560, scenarios/paper.toml), simulated in process with lvictl.

    python examples/paper_fig3.py [--out paper_fig3.png]
"""
import argparse

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

import lvictl

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--out", default="paper_fig3.png", help="image file to write (PNG, PDF, ...)")
args = ap.parse_args()

scenario = lvictl.Scenario("paper")
fig, ax = plt.subplots(2, 5, figsize=(17, 6), sharex=True, constrained_layout=True)
for k, scheme in enumerate(lvictl.QP_SCHEMES):
    run = lvictl.simulate(scenario, scheme=scheme)
    t = run.ticks["t_s"]
    for i in range(run.nq):
        ax[0, k].plot(t, run.ticks[f"q{i}_rad"], label=f"$q_{i + 1}$")
    ax[1, k].semilogy(t, run.ticks["ee_error_m"].clip(1e-12))
    ax[0, k].set_title(f"{scheme.upper()}: max error {run.summary['ee_error_max_m']:.1e} m")
    ax[1, k].set_xlabel("t (s)")
ax[0, 0].set_ylabel("joint angle (rad)")
ax[1, 0].set_ylabel("end-effector error (m)")
ax[0, 0].legend(ncol=2, fontsize=8)
fig.savefig(args.out, dpi=90)
print(f"paper_fig3: wrote {args.out}")
