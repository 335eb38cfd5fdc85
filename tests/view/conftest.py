"""Shared pieces of the viewer's tests (docs/VIEWER.md, "Tests"): paths, a skip that fails, the
CLI, and the headless Chromium of lvictl.view.browser (one per test file)."""
import os
import subprocess

from lvictl.view.browser import CanvasPixels as canvas_pixels  # noqa: F401 (the tests import these)
from lvictl.view.browser import Headless as make_browser  # noqa: F401
from lvictl.view.browser import WaitFor as wait_for  # noqa: F401

SOURCE_DIR = os.environ.get("LVI_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD_DIR = os.environ.get("LVI_BUILD_DIR", os.path.join(SOURCE_DIR, "build"))
VIEW_SH = os.path.join(SOURCE_DIR, "tools", "view.sh")

# A skip fails (python/testing/lvi_pytest_skip.py, next to the lvictl package in build/python).
pytest_plugins = ["lvi_pytest_skip"]


def view_cli(*args, timeout=120, env=None):
    """tools/view.sh ARGS with this build: CompletedProcess (text)."""
    e = dict(os.environ, LVI_BUILD_DIR=BUILD_DIR)
    e.update(env or {})
    return subprocess.run([VIEW_SH, *args], capture_output=True, text=True, timeout=timeout, env=e)

