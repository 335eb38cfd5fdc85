#!/usr/bin/env python3
"""A screenshot of a saved view page (docs/VIEWER.md, "Screenshots"): opens PAGE from file:// in
headless Chromium (lvictl.view.browser), moves it to run time T, and writes the whole window
(the 3D view, the state panel and the plots) to OUT.png.

Usage: PYTHONPATH=build/python /opt/lvictl/venv/bin/python tools/view/screenshot.py PAGE OUT.png [--t T]
       [--size 1200x700]. Exit status 0, 2 on bad input (one line)."""
import argparse
import os
import sys


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("page")
    p.add_argument("out")
    p.add_argument("--t", type=float, default=5.0, help="run time to show, s (default 5)")
    p.add_argument("--size", default="1200x700", help="window WIDTHxHEIGHT (default 1200x700)")
    a = p.parse_args()
    try:
        w, h = (int(x) for x in a.size.split("x"))
    except ValueError:
        print(f"screenshot: --size: expected WIDTHxHEIGHT, got '{a.size}'", file=sys.stderr)
        return 2
    if not os.path.isfile(a.page):
        print(f"screenshot: {a.page}: no such file", file=sys.stderr)
        return 2
    from lvictl.view.browser import Headless, WaitFor
    d = Headless(w, h)
    try:
        d.get("file://" + os.path.abspath(a.page) + f"#paused&t={a.t}")
        WaitFor(d, "window.lviView && lviView.ready && lviView.renderedFrames > 0", timeout=60)
        d.save_screenshot(a.out)
    finally:
        d.quit()
    print(f"screenshot: {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
