#!/usr/bin/env python3
"""The runs of bench/loop/alternate.sh as one markdown table (one row per run), then, for each
variant after the first, per pair (same arm, rate and round against the first variant): in how
many pairs a figure was lower, and the median ratio. Usage: alternate_table.py FILE.jsonl"""
import json
import statistics
import sys


def row_of(d):
    if "error" in d:
        return None
    lp, cy = d["loop"], d["cyclictest"]
    mb = d.get("misses_breakdown", {})
    pf = lp.get("plant_page_faults") or {}
    cf = lp.get("page_faults") or {}
    return {
        "arm": d["arm"], "rate": "1 kHz" if d["period_us"] == 1000 else "%g kHz" % (1000 / d["period_us"]),
        "variant": d["variant"], "round": d["round"], "load": d["load_before"].split()[0],
        "cyc": "%s / %s" % (cy["p50_us"], cy["p99_us"]),
        "late": "%d / %d" % (cy["wakeups_later_than_period"], d["cyclictest_plant_cpu"]["wakeups_later_than_period"]),
        "lat": "%.1f / %.1f" % (lp["latency_p50_us"], lp["latency_p99_us"]),
        "work": "%.1f / %.1f" % (lp["tick_work_p50_us"], lp["tick_work_p99_us"]),
        "step": "%.1f / %.1f" % (d["hops_us"]["step"]["p50"], d["hops_us"]["step"]["p99"]),
        "vd": "%.1f" % d["hops_us"]["verify_decode"]["p99"], "sign": "%.1f" % d["hops_us"]["sign"]["p99"],
        "misses": "%d (%s + %s)" % (lp["deadline_misses"], lp.get("misses_overrun"), lp.get("misses_late_state")),
        "pstate": "%.1f" % lp["plant_state_late_us"]["p99"] if "plant_state_late_us" in lp else "-",
        "faults": "%s / %s" % (cf.get("minor", "-"), pf.get("minor", "-")),
        "pwake": "%.1f" % lp["plant_wake_late_us"]["p99"] if "plant_wake_late_us" in lp else "-",
        # The CPU-latency request each loop held, us (-1 none; "-" a build without the key).
        "req": "%s / %s" % tuple("-" if lp.get(k) is None else lp[k]
                                 for k in ("cpu_latency_request_us", "plant_cpu_latency_request_us")),
        "goals": "".join("P" if v else "m" for v in d["goals"].values()),
        "_num": {"lat99": lp["latency_p99_us"], "work99": lp["tick_work_p99_us"],
                 "step99": d["hops_us"]["step"]["p99"], "misses": lp["deadline_misses"],
                 "vd99": d["hops_us"]["verify_decode"]["p99"], "sign99": d["hops_us"]["sign"]["p99"]},
    }


def main():
    runs = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
    rows = [r for r in map(row_of, runs) if r]
    for d in runs:
        if "error" in d:
            print("failed run: %s %s %s round %s: %s" % (d.get("variant"), d.get("arm"), d.get("period_us"),
                                                        d.get("round"), d["error"]), file=sys.stderr)
    cols = [("arm", "arm"), ("rate", "rate"), ("variant", "variant"), ("round", "round"), ("load", "load"),
            ("cyc", "cyclictest p50 / p99"), ("late", "late (ctl / plant)"), ("lat", "latency p50 / p99"),
            ("work", "tick_work p50 / p99"), ("step", "step p50 / p99"), ("vd", "verify_decode p99"),
            ("sign", "sign p99"), ("misses", "misses (overrun + late state)"), ("pstate", "plant state_late p99"),
            ("pwake", "plant wake_late p99"), ("faults", "page faults (ctl / plant)"),
            ("req", "latency request (ctl / plant)"), ("goals", "goals")]
    print("| " + " | ".join(c[1] for c in cols) + " |")
    print("|" + "---|" * len(cols))
    for r in sorted(rows, key=lambda r: (r["arm"] != "puma", r["rate"] != "1 kHz", r["round"])):
        print("| " + " | ".join(str(r[c[0]]) for c in cols) + " |")
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    base = {(r["arm"], r["rate"], r["round"]): r for r in rows if r["variant"] == variants[0]}
    for v in variants[1:]:
        print("\n%s against %s, per pair: lower in n of N, median ratio" % (v, variants[0]))
        for k in ("work99", "lat99", "step99", "vd99", "sign99", "misses"):
            pairs = [(r["_num"][k], base[(r["arm"], r["rate"], r["round"])]["_num"][k]) for r in rows
                     if r["variant"] == v and (r["arm"], r["rate"], r["round"]) in base]
            lower = sum(1 for a, b in pairs if a < b)
            ratios = [a / b for a, b in pairs if b]
            med = statistics.median(ratios) if ratios else float("nan")
            print("  %-7s %d of %d, %.2f" % (k, lower, len(pairs), med))


main()
