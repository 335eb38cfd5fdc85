#!/usr/bin/env python3
"""Two lvi_sim builds compared in the same minutes: bench/qp/closed_loop_methods.py run with
--sim OLD, then --sim NEW, alternated for --rounds rounds (old, new, old, new, ...), every other
argument passed through. Per scenario x scheme x method: the median over the rounds of each
statistic (solve us median / p99 / max over the ticks, iterations median / p99 / max), the
median over the rounds of the per-round ratio new p99 / old p99, and the number of rows whose
solve-time p99 is above --limit-us (default 200) for each build. On a loaded machine the solve
times are upper bounds; the alternation makes the ratio the figure that counts.

Usage (from the repository root):
  bench/qp/alternate_sims.py --old /work/wt/stage4/build/tools/lvi_sim/lvi_sim \
      --new build/tools/lvi_sim/lvi_sim --rounds 3 -- --repeats 1 --methods projection \
      --scenarios paper tool puma_torque panda_line
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--old", required=True, help="lvi_sim of the reference build")
    ap.add_argument("--new", required=True, help="lvi_sim of the build under test")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--limit-us", type=float, default=200.0)
    ap.add_argument("--json", help="write the merged numbers here")
    ap.add_argument("rest", nargs=argparse.REMAINDER,
                    help="-- then closed_loop_methods.py arguments (not --sim / --json)")
    a = ap.parse_args()
    rest = [x for x in a.rest if x != "--"]
    if a.rounds < 1:
        sys.exit("alternate_sims: expected --rounds >= 1")
    runs = {"old": [], "new": []}
    with tempfile.TemporaryDirectory(prefix="lvi_alt_") as tmp:
        for r in range(a.rounds):
            for tag, sim in (("old", a.old), ("new", a.new)):
                out = os.path.join(tmp, "%s_%d.json" % (tag, r))
                cmd = [sys.executable, os.path.join(HERE, "closed_loop_methods.py"), "--sim", sim,
                       "--json", out] + rest
                p = subprocess.run(cmd, capture_output=True, text=True)
                if p.returncode != 0:
                    sys.exit("alternate_sims: %s run failed: %s" % (tag, p.stderr.strip()))
                with open(out) as f:
                    runs[tag].append(json.load(f))
    keys = [k for k in runs["old"][0] if all(k in d for t in runs for d in runs[t])]
    med = statistics.median
    merged, over = {}, {"old": 0, "new": 0}
    print("| scenario | scheme | method | iterations p99 old → new | solve µs median / p99 / max, old"
          " | new | p99 ratio new / old | statuses new |")
    print("|---|---|---|---|---|---|---|---|")
    for k in keys:
        row = {}
        for t in runs:
            recs = [d[k][0] for d in runs[t]]
            row[t] = {"us": [med(r["us"][i] for r in recs) for i in range(3)],
                      "it": [med(r["it"][i] for r in recs) for i in range(3)],
                      "status": recs[-1]["status"]}
            for f in ("completed", "ee_max", "violations", "fallbacks"):  # deterministic
                row[t][f] = recs[-1][f]
            over[t] += row[t]["us"][1] > a.limit_us
        ratios = [dn[k][0]["us"][1] / do[k][0]["us"][1]
                  for do, dn in zip(runs["old"], runs["new"]) if do[k][0]["us"][1] > 0]
        row["p99_ratio"] = med(ratios) if ratios else float("nan")
        merged[k] = row
        sc, scheme, method = k.split("|")
        fmt = lambda u: "%.1f / %.1f / %.0f" % tuple(u)
        st = ", ".join("%s %d" % (s, c) for s, c in sorted(row["new"]["status"].items()))
        print("| %s | %s | %s | %g → %g | %s | %s | %.2f | %s |" % (
            sc, scheme, method, row["old"]["it"][1], row["new"]["it"][1], fmt(row["old"]["us"]),
            fmt(row["new"]["us"]), row["p99_ratio"], st))
    print("\nrows with solve p99 > %g us: old %d, new %d (of %d); %d rounds, medians over rounds"
          % (a.limit_us, over["old"], over["new"], len(keys), a.rounds))
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"rounds": a.rounds, "rows": merged, "over_limit": over}, f, indent=1)


if __name__ == "__main__":
    main()
