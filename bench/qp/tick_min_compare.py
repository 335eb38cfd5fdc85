#!/usr/bin/env python3
"""Solve time per tick of two lvi_sim builds with preemption filtered out: each scenario x scheme
runs --runs times per build, old and new alternated (old, new, old, new, ...), lockstep with
the Bullet plant (the ticks are the same in every run: the iteration counts are deterministic).
Per tick the minimum solve time over the runs is kept (a preempted tick is slow in one run, not
in all), then the median / p99 / max over the ticks of those minima. On a loaded machine these
are still upper bounds of a quiet machine's times, but no longer dominated by the ms-long
preemptions that the plain per-run p99 shows.

Usage (from the repository root):
  bench/qp/tick_min_compare.py --old /work/wt/stage4/build/tools/lvi_sim/lvi_sim \
      --new build/tools/lvi_sim/lvi_sim --method projection --runs 3 \
      --rows puma_torque:mtn panda_line:mtn panda_obstacle:mvn
"""
import argparse
import csv
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def pct(v, p):
    v = sorted(v)
    k = max(0, min(len(v) - 1, int(round(p / 100.0 * len(v) + 0.5)) - 1))  # nearest rank
    return v[k]


def run(sim, scenario, scheme, out):
    cmd = [sim, "--scenario", scenario, "--scheme", scheme, "--quiet", "--out", out,
           "--no-event-log"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode == 2:
        sys.exit("tick_min_compare: lvi_sim failed: " + p.stderr.strip())
    with open(os.path.join(out, "ticks.csv")) as f:
        rows = list(csv.DictReader(f))
    return [float(r["solve_us"]) for r in rows], [int(r["iterations"]) for r in rows]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--old", required=True)
    ap.add_argument("--new", required=True)
    ap.add_argument("--method", default="projection")
    ap.add_argument("--solver", action="append", default=[], help="extra [solver] line")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--rows", nargs="+", required=True, help="scenario:scheme")
    a = ap.parse_args()
    print("| scenario | scheme | iterations p99 old → new | per-tick min solve µs median / p99 / max,"
          " old | new | p99 new / old |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory(prefix="lvi_tickmin_") as tmp:
        for row in a.rows:
            scenario, scheme = row.split(":")
            path = os.path.join(tmp, scenario + ".toml")
            with open(os.path.join(ROOT, "scenarios", scenario + ".toml")) as f:
                text = f.read()
            with open(path, "w") as f:
                f.write(text + "\n[solver]\nmethod = \"%s\"\n" % a.method)
                for line in a.solver:
                    f.write(line + "\n")
            best, its = {}, {}
            for r in range(a.runs):
                for tag, sim in (("old", a.old), ("new", a.new)):
                    us, it = run(sim, path, scheme, os.path.join(tmp, "%s_%s_%d" % (row, tag, r)))
                    best[tag] = us if tag not in best else [min(x, y) for x, y in zip(best[tag], us)]
                    its[tag] = it
            stats = {t: (pct(best[t], 50), pct(best[t], 99), max(best[t])) for t in best}
            print("| %s | %s | %d → %d | %.1f / %.1f / %.0f | %.1f / %.1f / %.0f | %.2f |" % (
                scenario, scheme, pct(its["old"], 99), pct(its["new"], 99), *stats["old"],
                *stats["new"], stats["new"][1] / stats["old"][1]))
            sys.stdout.flush()


if __name__ == "__main__":
    main()
