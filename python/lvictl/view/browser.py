"""Headless Chromium for the viewer's tests and screenshots (docs/VIEWER.md, "Tests"): Debian's
chromium and chromedriver through selenium (PyPI), software WebGL (SwiftShader), a fresh profile,
no network of its own. Selenium gets the driver's path, so Selenium Manager never looks for one."""
from __future__ import annotations

import base64
import io
import tempfile
import time

kChromedriver = "/usr/bin/chromedriver"
kChromium = "/usr/bin/chromium"
kFlags = ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--use-gl=swiftshader",
          "--enable-unsafe-swiftshader", "--disable-background-networking", "--disable-component-update",
          "--disable-sync", "--no-first-run")


def Headless(width: int = 1000, height: int = 620):
    """A selenium Chrome driver (quit() it). RuntimeError (one line) without chromium/selenium."""
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        raise RuntimeError("selenium is not installed (tools/install-deps.sh puts it in the venv)") from None
    opts = webdriver.ChromeOptions()
    opts.binary_location = kChromium
    for a in kFlags + (f"--window-size={width},{height}",
                       f"--user-data-dir={tempfile.mkdtemp(prefix='lvi_view_chrome_')}"):
        opts.add_argument(a)
    d = webdriver.Chrome(service=Service(executable_path=kChromedriver), options=opts)
    # Warm up: the first WebGL context starts Chromium's GPU process (software GL), which takes
    # seconds on a loaded machine; a page opened after it loads faster.
    d.get("data:text/html,<canvas id=c></canvas><script>document.getElementById('c').getContext('webgl')</script>")
    return d


def WaitFor(driver, script: str, timeout: float = 20.0, poll: float = 0.1):
    """Polls the JavaScript expression until it is truthy; returns its value (AssertionError on timeout)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        v = driver.execute_script("return " + script)
        if v:
            return v
        time.sleep(poll)
    raise AssertionError(f"timed out after {timeout} s waiting for: {script}")


def CanvasPng(driver) -> bytes:
    """The 3D canvas as PNG bytes, from canvas.toDataURL (the page keeps its drawing buffer): the
    canvas alone, without an element screenshot's compositor round trip (seconds when loaded)."""
    url = driver.execute_script("return document.getElementById('canvas3d').toDataURL('image/png')")
    return base64.b64decode(url.split(",", 1)[1])


def CanvasPixels(driver):
    """The 3D canvas as an (h, w, 3) uint8 NumPy array."""
    import numpy as np
    from PIL import Image
    return np.asarray(Image.open(io.BytesIO(CanvasPng(driver))).convert("RGB"))
