#!/usr/bin/env python3
"""Does the live view add deadline misses to a 1 kHz run? (docs/VIEWER.md, "Measured")

Alternates paper runs (tools/launch.sh, real time, 1 kHz) without and with the live view (--view,
and a headless Chromium showing its page for the whole run), RUNS pairs, and prints each run's
deadline misses and plant late cycles (summary.json) and the medians. Run it inside a namespace:

  tools/netns.sh run -- env PYTHONPATH=build/python /opt/lvictl/venv/bin/python tools/view/bench_misses.py --runs 3
"""
import argparse
import json
import os
import statistics
import subprocess
import tempfile

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.dirname(os.path.dirname(here))


def run(build, out, view, port):
    cmd = [os.path.join(root, "tools", "launch.sh"), "--build", build, "--out", out, "--quiet"]
    if view:
        cmd += ["--view", "--view-port", str(port), "--view-wait", "60"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    browser, received = None, None
    lines = []
    for line in p.stdout:
        lines.append(line)
        if view and line.startswith("launch.sh: view: "):
            from lvictl.view.browser import Headless, WaitFor
            browser = Headless()
            browser.get(line.split()[2])
            WaitFor(browser, "window.lviView && lviView.ready", timeout=60)
            break
    rest = p.communicate()[0]
    if browser is not None:
        received = browser.execute_script("return lviView.received")
        browser.quit()
    if p.returncode != 0:  # a failed run (e.g. the watchdog on a loaded machine) is reported, not hidden
        print(f"bench_misses: launch.sh failed (exit {p.returncode}), see {out}", flush=True)
        return None, None, received
    s = json.load(open(os.path.join(out, "summary.json")))
    return s["deadline_misses"], s["plant_late_cycles"], received


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--build", default=os.environ.get("LVI_BUILD_DIR", os.path.join(root, "build")))
    a = ap.parse_args()
    res = {False: [], True: []}
    tmp = tempfile.mkdtemp(prefix="lvi_view_bench_")  # kept: a failed run's logs are there
    print(f"runs in {tmp}", flush=True)
    for k in range(a.runs):
        for view in (False, True):
            m, late, rec = run(a.build, os.path.join(tmp, f"{k}-{int(view)}"), view, 8097)
            if m is None:
                continue
            res[view].append((m, late))
            print(f"run {k + 1} {'with' if view else 'without'} the view: deadline_misses {m}, "
                  f"plant_late_cycles {late}" + (f", states the page received {rec}" if view else ""), flush=True)
    for view in (False, True):
        if not res[view]:
            continue
        ms = [m for m, _ in res[view]]
        ls = [l for _, l in res[view]]
        print(f"{'with' if view else 'without'} the view: deadline misses median {statistics.median(ms)} "
              f"(runs {ms}), plant late cycles median {statistics.median(ls)} (runs {ls})")


if __name__ == "__main__":
    main()
