#!/usr/bin/env python3
"""Tests of tools/results/make_results.py and tools/plot/plot_figures.py on synthetic runs:
the verdicts of docs/RESULTS.md follow the numbers (flip a number, the verdict flips), the
scenario-limit violations are counted against the scenario's overrides, and bad input gives one
line on stderr with exit status 2. Fixed data, no randomness, no clock."""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

ROOT = os.environ.get("LVI_SOURCE_DIR") or os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
PY = sys.executable
RESULTS = os.path.join(ROOT, "tools", "results", "make_results.py")
PLOT = os.path.join(ROOT, "tools", "plot", "plot_figures.py")
import lvictl.results as L  # noqa: E402  (PYTHONPATH=<build>/python: tests/paper/CMakeLists.txt)

SCHEMES = L.ALL_SCHEMES
N = 6
RATE = 100.0
TICKS = 201  # 2 s at 100 Hz; duration 1.5 s + 0.5 s hold

SCENARIO = """name = "{name}"
urdf = "{urdf}"
frame = "wrist_center"
q0 = [0.0, 0.7853981633974483, -2.6179938779914944, 0.0, 0.0, 0.0]
duration = 1.5
hold = 0.5
rate_hz = 100.0
[line]
start = "fk"
delta = [-0.1, 0.1, 0.0]
[bounds]
eta_p = 0.9
mu_p = 20.0
mu_v = 20.0
{limits}
"""


def header():
    cols = ["t_s", "controller_t_s", "command_seq", "state_seq", "period_us", "latency_us", "compute_us",
            "solve_us", "iterations", "solver_status", "kkt_residual", "fallback", "ee_error_m", "deadline_misses"]
    for p, u in (("q", "rad"), ("qd", "rad_s"), ("qdd", "rad_s2"), ("tau_cmd", "nm")):
        cols += [f"{p}{i}_{u}" for i in range(N)]
    return cols


def write_run(d, scheme, ee=1e-6, qd_peak=0.1, tau_wiggle=0.0, diverge_at=None, viol_pos=0):
    os.makedirs(d, exist_ok=True)
    rows = []
    for k in range(TICKS):
        t = k / RATE
        qd = [qd_peak * (1 if i == 0 else 0) for i in range(N)]
        tau = [1.0 + (tau_wiggle * (1 if k % 2 else -1) if i == 1 else 0.0) for i in range(N)]
        q = [0.0, 0.78, -2.6, 0.0, 0.0, 0.0]
        row = [t, t, k, k, 10000, 5, 4, 2.0 + (k % 3), 1, "solved", 1e-14, 0, ee, 0] + q + qd
        row += ["" if k == 0 else 0.0] * N + tau
        rows.append(",".join(str(x) for x in row))
    with open(os.path.join(d, "ticks.csv"), "w") as f:
        f.write(",".join(header()) + "\n" + "\n".join(rows) + "\n")
    det = {kind: [{"count": 0, "first_time_s": None, "worst_excess": 0.0} for _ in range(N)]
           for kind in ("position", "velocity", "acceleration", "torque")}
    if viol_pos:
        det["position"][4] = {"count": viol_pos, "first_time_s": 0.5, "worst_excess": 0.01}
    summary = {"scenario": "x", "scheme": scheme, "mode": "sim", "rate_hz": RATE, "duration_s": 2.0,
               "ticks": TICKS, "completed": diverge_at is None, "ee_error_max_m": ee, "ee_error_rms_m": ee / 2,
               "limit_violations": {"position": viol_pos, "velocity": 0, "acceleration": 0, "torque": 0},
               "limit_details": det, "max_abs_torque_nm": [1.0] * N, "diverged": diverge_at is not None,
               "divergence_time_s": diverge_at, "divergence_reason": "test" if diverge_at is not None else None,
               "solver_status_counts": {"solved": TICKS}, "messages": {"fallback_ticks": 0}}
    with open(os.path.join(d, "summary.json"), "w") as f:
        json.dump(summary, f)


class ResultsScript(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="lvi_results_test_")
        self.sdir = os.path.join(self.tmp, "scenarios")
        os.makedirs(self.sdir)
        urdf = os.path.join(ROOT, "models", "puma560", "puma560.urdf")
        with open(os.path.join(self.sdir, "paper.toml"), "w") as f:
            f.write(SCENARIO.format(name="paper", urdf=urdf, limits=""))
        with open(os.path.join(self.sdir, "limits.toml"), "w") as f:
            f.write(SCENARIO.format(name="limits", urdf=urdf, limits="[limits]\nqd_max = [0.2, 2, 2, 3, 3, 3]\n"))
        self.runs = os.path.join(self.tmp, "runs")
        self.figs = os.path.join(self.tmp, "figures")
        os.makedirs(self.figs)

    def tearDown(self):
        shutil.rmtree(self.tmp)

    def baseline(self, over=None):
        """A world where every claim holds: conventional MTN diverges at 6.2 s in 'paper', the
        QP schemes are clean, MVN/MKE/MAN are smoother than MTN/IWT, and in 'limits' every
        conventional scheme exceeds qd_max of joint 1 (0.2) while the QP ones stay below."""
        for sc in ("paper", "limits"):
            for s in SCHEMES:
                kw = dict(ee=1e-6, qd_peak=0.1, tau_wiggle=0.5 if s in ("mtn", "iwt") else 0.0)
                if s in L.CONVENTIONAL_SCHEMES and sc == "limits":
                    kw["qd_peak"] = 0.3
                if s == "conventional_mtn" and sc == "paper":
                    kw["diverge_at"] = 6.2
                kw.update((over or {}).get((sc, s), {}))
                write_run(os.path.join(self.runs, sc, s), s, **kw)

    def make(self):
        out = os.path.join(self.tmp, "RESULTS.md")
        p = subprocess.run([PY, RESULTS, "--runs", self.runs, "--scenarios", "paper,limits",
                            "--scenario-dir", self.sdir, "--figures", self.figs, "--out", out],
                           capture_output=True, text=True)
        self.assertEqual(p.returncode, 0, p.stderr)
        with open(out) as f:
            return f.read()

    @staticmethod
    def section(doc, title):
        start = doc.index(title)
        end = doc.find("\n### ", start + 1)
        end2 = doc.find("\n## ", start + 1)
        end = min(x for x in (end, end2, len(doc)) if x != -1)
        return doc[start:end]

    def test_every_claim_holds_on_the_baseline(self):
        self.baseline()
        doc = self.make()
        for title in ("### 1.", "### 2.", "### 2b.", "### 3.", "### 4."):
            sec = self.section(doc, title)
            self.assertIn("**holds**", sec, title)
            if title == "### 1.":  # judged per scenario; only 'paper' has a diverging conventional MTN here
                self.assertIn("On the paper scenario itself the claim **holds**", sec)
            elif title != "### 2b.":  # 2b also judges "sizable activity", which the baseline lacks
                self.assertNotIn("**does not hold**", sec, title)

    def test_conventional_mtn_that_does_not_diverge_fails_claim_1(self):
        self.baseline({("paper", "conventional_mtn"): {"diverge_at": None}})
        sec = self.section(self.make(), "### 1.")
        self.assertIn("`paper`: does not diverge", sec)
        self.assertIn("On the paper scenario itself the claim **does not hold**", sec)

    def test_divergence_far_from_6_2_s_is_reported_with_its_time(self):
        self.baseline({("paper", "conventional_mtn"): {"diverge_at": 0.36}})
        sec = self.section(self.make(), "### 1.")
        self.assertIn("at t = 0.360 s, not within 1 s of 6.2 s", sec)

    def test_ee_error_above_1e_4_fails_claim_3(self):
        self.baseline({("paper", "mvn"): {"ee": 2e-4}})
        sec = self.section(self.make(), "### 3.")
        self.assertIn("**does not hold** (above: MVN)", sec)

    def test_a_qp_violation_fails_claim_2(self):
        self.baseline({("paper", "mtn"): {"viol_pos": 7}})
        sec = self.section(self.make(), "### 2.")
        self.assertIn("break them: MTN", sec)
        self.assertIn("**does not hold**", sec)

    def test_scenario_limits_count_against_the_overrides(self):
        # A QP scheme at 0.25 rad/s breaks the scenario's 0.2 rad/s but not the URDF's 2 rad/s.
        self.baseline({("limits", "mke"): {"qd_peak": 0.25}})
        sec = self.section(self.make(), "### 2b.")
        self.assertIn("**does not hold**", sec)
        doc = self.make()
        row = [ln for ln in doc.splitlines() if ln.startswith("| MKE (QP)")]
        self.assertEqual(len(row), 2)  # paper and limits tables
        self.assertIn(f"| 0/0/0/0 | 0/{TICKS}/0/0 |", row[1])

    def test_rough_torques_on_mvn_fail_claim_4(self):
        self.baseline({("paper", "mvn"): {"tau_wiggle": 1.0}, ("limits", "mvn"): {"tau_wiggle": 1.0}})
        sec = self.section(self.make(), "### 4.")
        self.assertNotIn("**holds**", sec)

    def test_missing_runs_are_one_line_and_status_2(self):
        for script, extra in ((RESULTS, ["--figures", self.figs, "--out", os.path.join(self.tmp, "x.md")]),
                              (PLOT, ["--out", self.figs])):
            p = subprocess.run([PY, script, "--runs", os.path.join(self.tmp, "nothing"), "--scenarios", "paper",
                                "--scenario-dir", self.sdir] + extra, capture_output=True, text=True)
            self.assertEqual(p.returncode, 2, script)
            self.assertEqual(len(p.stderr.strip().splitlines()), 1, p.stderr)

    def test_bad_flags_are_one_line_and_status_2(self):
        for script in (RESULTS, PLOT):
            p = subprocess.run([PY, script, "--bogus"], capture_output=True, text=True)
            self.assertEqual(p.returncode, 2, script)
            self.assertEqual(len(p.stderr.strip().splitlines()), 1, p.stderr)
            self.assertIn("--help", p.stderr)

    def test_reproduce_sh_usage_errors(self):
        script = os.path.join(ROOT, "tools", "reproduce.sh")
        p = subprocess.run(["bash", script, "--help"], capture_output=True, text=True)
        self.assertEqual(p.returncode, 0)
        self.assertIn("--build DIR", p.stdout)
        fake_build = os.path.join(self.tmp, "fake-build")
        os.makedirs(fake_build)
        open(os.path.join(fake_build, "CMakeCache.txt"), "w").close()
        for args, why in ((["--bogus"], "unknown argument"),
                          (["--build", os.path.join(self.tmp, "no-such-build")], "missing or not configured"),
                          (["--build", fake_build, "--scenarios", "no_such_scenario"], "no scenario file"),
                          (["--timing-runs", "x"], "whole number")):
            p = subprocess.run(["bash", script] + args, capture_output=True, text=True)
            self.assertEqual(p.returncode, 2, args)
            self.assertEqual(len(p.stderr.strip().splitlines()), 1, p.stderr)
            self.assertIn(why, p.stderr)
            self.assertFalse(os.path.exists(os.path.join(self.tmp, "no-such-build")))

    def test_plots_are_written_small(self):
        self.baseline()
        p = subprocess.run([PY, PLOT, "--runs", self.runs, "--scenarios", "limits", "--scenario-dir", self.sdir,
                            "--out", self.figs, "--motion", ""],
                           capture_output=True, text=True)
        self.assertEqual(p.returncode, 0, p.stderr)
        pngs = sorted(f for f in os.listdir(self.figs) if f.endswith(".png"))
        self.assertIn("limits_use_limits.png", pngs)
        self.assertIn("fig3_mtn_limits.png" in pngs, [False])  # Fig. 3/4 only for --torques scenarios
        for f in pngs:
            self.assertLess(os.path.getsize(os.path.join(self.figs, f)), 150_000, f)


if __name__ == "__main__":
    unittest.main()
