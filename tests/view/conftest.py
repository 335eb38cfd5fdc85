"""Shared pieces of the viewer's tests (docs/VIEWER.md, "Tests"): paths, a skip that fails, and
one headless Chromium per test file (Debian's chromium + chromedriver through selenium)."""
import os
import subprocess
import sys
import tempfile

import pytest

SOURCE_DIR = os.environ.get("LVI_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD_DIR = os.environ.get("LVI_BUILD_DIR", os.path.join(SOURCE_DIR, "build"))
VIEW_SH = os.path.join(SOURCE_DIR, "tools", "view.sh")
kChromedriver = "/usr/bin/chromedriver"
kChromium = "/usr/bin/chromium"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """A skipped test is a failed test (tools/test.sh): turn every skip into a failure."""
    outcome = yield
    rep = outcome.get_result()
    if rep.skipped:
        rep.outcome = "failed"
        rep.longrepr = f"skipped tests fail the suite: {rep.longrepr}"


def view_cli(*args, timeout=120, env=None):
    """tools/view.sh ARGS with this build: CompletedProcess (text)."""
    e = dict(os.environ, LVI_BUILD_DIR=BUILD_DIR)
    e.update(env or {})
    return subprocess.run([VIEW_SH, *args], capture_output=True, text=True, timeout=timeout, env=e)


def make_browser(width=1000, height=620):
    """Headless Chromium (software WebGL) driven by selenium, the driver path given so Selenium
    Manager never looks for one on the network."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    opts = webdriver.ChromeOptions()
    opts.binary_location = kChromium
    for a in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--use-gl=swiftshader",
              "--enable-unsafe-swiftshader", "--disable-background-networking", "--disable-component-update",
              "--disable-sync", "--no-first-run", f"--window-size={width},{height}",
              f"--user-data-dir={tempfile.mkdtemp(prefix='lvi_view_chrome_')}"):
        opts.add_argument(a)
    d = webdriver.Chrome(service=Service(executable_path=kChromedriver), options=opts)
    # Warm up: the first WebGL context starts Chromium's GPU process (software GL), which takes
    # seconds on a loaded machine; a page opened later then loads in about one.
    d.get("data:text/html,<canvas id=c></canvas><script>document.getElementById('c').getContext('webgl')</script>")
    return d


def wait_for(driver, script, timeout=20.0, poll=0.1):
    """Polls the JavaScript expression until it is truthy; returns its value (AssertionError on timeout)."""
    import time
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        v = driver.execute_script("return " + script)
        if v:
            return v
        time.sleep(poll)
    raise AssertionError(f"timed out after {timeout} s waiting for: {script}")


def canvas_pixels(driver):
    """The 3D canvas's pixels as an (h, w, 3) uint8 array: its PNG from canvas.toDataURL (the
    page keeps its drawing buffer), a screenshot of the canvas alone, without the compositor's
    round trip of an element screenshot (seconds on a loaded machine)."""
    import base64
    import io
    import numpy as np
    from PIL import Image
    url = driver.execute_script("return document.getElementById('canvas3d').toDataURL('image/png')")
    png = base64.b64decode(url.split(",", 1)[1])
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
