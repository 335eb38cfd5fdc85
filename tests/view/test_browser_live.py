"""The live view in a real browser, inside a network namespace (ctest runs this file through
tools/netns.sh run, so the bus, the viewer and the browser share the namespace's localhost):
a launch.sh --view run whose page moves where the arm is, and forged states that move nothing
(docs/VIEWER.md, "Tests"). Headless Chromium is started once for the file."""
import os
import signal
import socket
import subprocess
import time

import numpy as np
import pytest

import lvictl

from conftest import BUILD_DIR, SOURCE_DIR, VIEW_SH, canvas_pixels, make_browser, wait_for

kLaunch = os.path.join(SOURCE_DIR, "tools", "launch.sh")
# The canvas position (px) of the middle drawn link's frame origin in the state on the canvas.
kElbow = ("var k = Math.floor(lviView.last.poses.length / 14), p = lviView.last.poses;"
          "return lviView.project([p[7 * k], p[7 * k + 1], p[7 * k + 2]]);")


@pytest.fixture(scope="module")
def browser():
    d = make_browser()
    yield d
    d.quit()


def _url_line(proc, prefix, timeout=90.0):
    """Reads proc's stdout until a line starting with prefix; returns the URL in it."""
    end = time.monotonic() + timeout
    seen = []
    while time.monotonic() < end:
        line = proc.stdout.readline()
        if not line:
            if proc.poll() is not None:
                break
            continue
        seen.append(line)
        if line.startswith(prefix):
            return line[len(prefix):].split()[0]
    raise AssertionError(f"no '{prefix}' line: {''.join(seen)[-2000:]}")


def test_live_run_moves_where_the_arm_is(browser, tmp_path):
    # The paper's line, slowed to 30 s: long enough for two screenshots a second apart on a loaded
    # machine (a page took 4-10 s to load there); the run is interrupted once they are taken, so
    # a fast machine does not wait for it. The line starts from rest: the screenshots are taken from
    # t = 6 s of the run on, where the arm moves centimetres a second (in the run's first second it
    # moves a few pixels only, and a fast machine reaches the screenshots within that second).
    text = open(os.path.join(lvictl.DATA_DIR, "scenarios", "paper.toml")).read()
    text = text.replace("duration = 10.0", "duration = 30.0").replace('urdf = "models/', f'urdf = "{lvictl.DATA_DIR}/models/')
    assert "duration = 30.0" in text
    sc = tmp_path / "paper_30s.toml"
    sc.write_text(text)
    proc = subprocess.Popen([kLaunch, "--scenario", str(sc), "--view", "--view-port", "8091", "--view-wait", "60", "--build", BUILD_DIR,
                             "--out", str(tmp_path / "run"), "--quiet", "--timeout", "120"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        url = _url_line(proc, "launch.sh: view: ")
        browser.get(url)
        wait_for(browser, "window.lviView && lviView.received > 5", timeout=30)
        wait_for(browser, "lviView.drawn >= 6.0", timeout=60)
        # The rate: states the page received per second of the run's (real-time plant) clock, from
        # the states' own times, so a slow screenshot on a loaded machine does not count against it.
        n0, p0 = browser.execute_script("return [lviView.received, lviView.last.t]")
        elbow_a = browser.execute_script(kElbow)
        a = canvas_pixels(browser)
        ta = browser.execute_script("return lviView.drawn")
        wait_for(browser, f"lviView.drawn >= {ta + 1.0}", timeout=30)   # a second of the run later
        n1, p1 = browser.execute_script("return [lviView.received, lviView.last.t]")
        b = canvas_pixels(browser)
        elbow_b = browser.execute_script(kElbow)
        print(f"live: {n1 - n0} states in {p1 - p0:.2f} s of the run")
        assert len(np.unique(a.reshape(-1, 3), axis=0)) > 50, "blank canvas"
        assert (n1 - n0) / (p1 - p0) >= 30, f"{n1 - n0} states in {p1 - p0:.2f} s: fewer than 30 a second"
        diff = np.abs(a.astype(int) - b.astype(int)).sum(axis=2) > 30
        assert diff.sum() > 200, "two screenshots a second apart do not differ"
        # Where the arm is: the elbow (the middle drawn link's frame, from the state's poses, which
        # lvictl.Model computed), not the end-effector trace or the reference marker: it moved
        # on the canvas, and the pixels around it changed.
        assert np.hypot(*np.subtract(elbow_a, elbow_b)) > 5, (elbow_a, elbow_b)
        ys, xs = np.nonzero(diff)
        for x, y in (elbow_a, elbow_b):
            assert np.min(np.hypot(xs - x, ys - y)) < 10, "no change where the arm's elbow is"
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)                # as Ctrl-C: launch.sh stops everything
        out, _ = proc.communicate(timeout=60)
        assert proc.returncode in (0, 130), out           # finished, or interrupted by the test
        with socket.socket() as s, pytest.raises(ConnectionRefusedError):
            s.connect(("127.0.0.1", 8091))                 # the view stopped with the run
    finally:
        if proc.poll() is None:
            proc.terminate()
            proc.wait(10)


def _state(nq, q, seq):
    m = lvictl.lcmtypes.joint_state_t()
    m.utime, m.seq, m.publish_wall_utime, m.num_joints = seq * 1000, seq, 0, nq
    m.q, m.qd, m.tau = list(q), [0.0] * nq, [0.0] * nq
    m.mode, m.flags = 1, 0
    m.mac = [0] * 32
    return m.encode()


def test_forged_states_move_nothing(browser, tmp_path):
    import lcm
    key = tmp_path / "lvi.key"
    key.write_bytes(os.urandom(32))
    os.chmod(key, 0o600)
    other = tmp_path / "other.key"
    other.write_bytes(os.urandom(32))
    os.chmod(other, 0o600)
    env = dict(os.environ, LVI_BUILD_DIR=BUILD_DIR)
    proc = subprocess.Popen([VIEW_SH, "--key-file", str(key), "--port", "8092", "--scenario", "paper"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    try:
        url = _url_line(proc, "view: ")
        lc = lcm.LCM()
        browser.get(url)
        wait_for(browser, "window.lviView && lviView.ready")
        sc = lvictl.Scenario("paper")
        qa = np.array(sc.q0)
        qb = qa + np.array([1.0, -0.5, 0.8, 1.0, 1.0, 0.0])
        good = lvictl.sign("LVI_STATE", _state(6, qa, 1), str(key))
        for _ in range(3):
            lc.publish("LVI_STATE", good)
            time.sleep(0.05)
        wait_for(browser, "lviView.received >= 1")
        time.sleep(0.3)
        n0 = browser.execute_script("return lviView.received")
        a = canvas_pixels(browser)
        forged = [lvictl.sign("LVI_STATE", _state(6, qb, 2), str(other)),            # wrong key: bad MAC
                  _state(6, qb, 3),                                                   # unsigned
                  lvictl.sign("LVI_STATE", _state(6, [float("nan")] * 6, 4), str(key)),  # NaN, signed
                  lvictl.sign("LVI_STATE", _state(5, qb[:5], 5), str(key))]           # 5 joints, signed
        for m in forged:
            lc.publish("LVI_STATE", m)
        c = wait_for(browser, "lviView.counts.bad_mac >= 2 && lviView.counts.nan >= 1 && "
                              "lviView.counts.wrong_joints >= 1 && lviView.counts")
        assert c["bad_mac"] == 2 and c["nan"] == 1 and c["wrong_joints"] == 1, c
        time.sleep(0.3)
        b = canvas_pixels(browser)
        assert browser.execute_script("return lviView.received") == n0
        assert np.array_equal(a, b), f"{int((a != b).any(axis=2).sum())} pixels changed"
        # The control: the same q, signed with the key, does move the arm.
        lc.publish("LVI_STATE", lvictl.sign("LVI_STATE", _state(6, qb, 6), str(key)))
        wait_for(browser, f"lviView.received > {n0}")
        time.sleep(0.3)
        c2 = canvas_pixels(browser)
        assert (np.abs(c2.astype(int) - b.astype(int)).sum(axis=2) > 30).sum() > 200
    finally:
        proc.terminate()
        proc.wait(10)
