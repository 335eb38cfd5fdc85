"""The saved page in a real browser (headless Chromium, started once for this file): it opens from
file:// with no server and no browser flags beyond headless ones, shows the arm at the slider's
time, and colours a joint that reaches its position limit (docs/VIEWER.md, "Tests")."""
import os

import numpy as np
import pytest
from selenium.webdriver.common.by import By

import lvictl

from conftest import canvas_pixels, make_browser, view_cli, wait_for

kBackground = np.array([0xf4, 0xf5, 0xf7])
kWarning = np.array([0xff, 0x00, 0xff])


@pytest.fixture(scope="module")
def browser():
    d = make_browser()
    yield d
    d.quit()


def _page(tmp, scenario, until):
    sc = lvictl.Scenario(scenario)
    run = lvictl.simulate(sc, until=until, out=tmp / scenario, measure_timing=False)
    out = tmp / f"{scenario}.html"
    r = view_cli("--replay", str(tmp / scenario), "--html", str(out))
    assert r.returncode == 0, r.stderr
    return run, out


def _open(browser, path):
    browser.get("file://" + str(path) + "#paused")
    wait_for(browser, "window.lviView && window.lviView.ready && window.lviView.renderedFrames > 0")


def _slide(browser, frame):
    """Moves the time slider to frame, as a user does (an input event), and waits for two renders."""
    slider = browser.find_element(By.ID, "slider")
    browser.execute_script("arguments[0].value = arguments[1];"
                           "arguments[0].dispatchEvent(new Event('input'));", slider, str(frame))
    wait_for(browser, f"lviView.drawnFrame === {frame}")
    return browser.execute_script("return lviView.drawn")


def _is_arm(px, xy):
    """Whether the canvas pixel at xy (CSS px) and its 3x3 neighbourhood are arm, not background."""
    x, y = int(round(xy[0])), int(round(xy[1]))
    patch = px[y - 1:y + 2, x - 1:x + 2].reshape(-1, 3).astype(int)
    return bool(np.all(np.abs(patch - kBackground).sum(axis=1) > 40))


def test_saved_page_shows_the_arm_at_the_sliders_time(browser, tmp_path):
    run, page = _page(tmp_path, "paper", 3.0)
    _open(browser, page)
    assert browser.execute_script("return location.protocol") == "file:"
    model = lvictl.Model("puma560")
    q = run.joint_matrix("q", "rad")
    shots = []
    for frame in (6, 170):
        t = _slide(browser, frame)
        k = int(np.argmin(np.abs(run.ticks["t_s"] - run.ticks["t_s"][0] - t)))
        assert abs(run.ticks["t_s"][k] - run.ticks["t_s"][0] - t) < 1e-6   # the page's time is a tick's (float32)
        assert abs(t - frame / 60.0) < 1.5 / 60.0                           # at 60 frames/s of run time
        wrist = model.position(q[k], "wrist_center")                        # the oracle: Model at ticks.csv's q
        px = canvas_pixels(browser)
        assert len(np.unique(px.reshape(-1, 3), axis=0)) > 50, "blank canvas"
        xy = browser.execute_script("return lviView.project(arguments[0])", list(wrist))
        assert _is_arm(px, xy), f"no arm at the wrist centre's pixel {xy} at t = {t}"
        shots.append((px, xy, wrist))
    (a, xa, wa), (b, xb, wb) = shots
    assert np.linalg.norm(wa - wb) > 0.05
    diff = np.abs(a.astype(int) - b.astype(int)).sum(axis=2) > 30
    assert diff.sum() > 200, "the slider moved nothing"


def test_joint_colour_at_a_position_limit(browser, tmp_path):
    # scenarios/paper_exact.toml drives the PUMA560's wrist joint 5 into its -100 deg hard stop
    # (its header says so). The oracle: the joint's distance to its URDF limit from ticks.csv.
    run, page = _page(tmp_path, "paper_exact", 1.5)
    model = lvictl.Model("puma560")
    lo, hi = model.limits["q_min"][4], model.limits["q_max"][4]
    q5 = run.ticks["q4_rad"]
    closeness = np.minimum(q5 - lo, hi - q5) / (hi - lo)
    t0 = run.ticks["t_s"][0]
    far = int(np.argmax(closeness > 0.3))
    at = int(np.argmax(closeness < 0.005))
    assert closeness[at] < 0.005, "the scenario no longer reaches joint 5's limit: pick another"
    _open(browser, page)
    counts = []
    for k in (far, at):
        t = _slide(browser, int(round((run.ticks["t_s"][k] - t0) * 60.0)) + 1)
        kk = int(np.argmin(np.abs(run.ticks["t_s"] - t0 - t)))
        px = canvas_pixels(browser).astype(int)
        counts.append(int((np.abs(px - kWarning).sum(axis=2) < 60).sum()))
        colours = browser.execute_script("return lviView.linkColours()")
        assert ("ff00ff" in colours) == (closeness[kk] <= 0.01), (t, closeness[kk], colours)
    assert counts[0] == 0, counts
    assert counts[1] > 100, counts
