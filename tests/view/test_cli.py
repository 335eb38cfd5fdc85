"""tools/view.sh's bad input (one line on stderr, exit 2: docs/VIEWER.md, "Bad input"), --help,
and the saved page of the 10.5 s paper run within its 5 MB budget."""
import os
import socket

import pytest

import lvictl

from conftest import view_cli


def _one_line_exit_2(r, pattern):
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("view: ") and pattern in lines[0], lines[0]


@pytest.fixture(scope="module")
def key(tmp_path_factory):
    d = tmp_path_factory.mktemp("key")
    p = d / "lvi.key"
    p.write_bytes(os.urandom(32))
    os.chmod(p, 0o600)
    return str(p)


def test_help():
    r = view_cli("--help")
    assert r.returncode == 0 and "--replay RUNDIR" in r.stdout and "--key-file" in r.stdout and "--html" in r.stdout


def test_key_missing_or_bad(tmp_path):
    _one_line_exit_2(view_cli("--port", "0"), "--key-file is required")
    _one_line_exit_2(view_cli("--key-file", str(tmp_path / "none.key"), "--port", "0"), "none.key")
    bad = tmp_path / "short.key"
    bad.write_bytes(b"12345")
    os.chmod(bad, 0o600)
    _one_line_exit_2(view_cli("--key-file", str(bad), "--port", "0"), "short.key")


def test_unknown_urdf_frame(tmp_path, key):
    src = os.path.join(lvictl.DATA_DIR, "scenarios", "paper.toml")
    text = open(src).read().replace('frame = "wrist_center"', 'frame = "no_such_frame"')
    assert "no_such_frame" in text
    (tmp_path / "frame.toml").write_text(text.replace('urdf = "models/', f'urdf = "{lvictl.DATA_DIR}/models/'))
    _one_line_exit_2(view_cli("--key-file", key, "--port", "0", "--scenario", str(tmp_path / "frame.toml")),
                     "no_such_frame")


def test_run_directory_without_logs(tmp_path):
    _one_line_exit_2(view_cli("--replay", str(tmp_path), "--html", str(tmp_path / "o.html")), "no ticks.csv")
    _one_line_exit_2(view_cli("--replay", str(tmp_path / "none"), "--port", "0"), "no such directory")
    assert not (tmp_path / "o.html").exists()


def test_port_in_use(key):
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen(1)
    port = s.getsockname()[1]
    try:
        _one_line_exit_2(view_cli("--key-file", key, "--port", str(port)), f"port {port} on 127.0.0.1 is in use")
    finally:
        s.close()


def test_bad_options(tmp_path):
    _one_line_exit_2(view_cli("--port", "http"), "--port")
    _one_line_exit_2(view_cli("--port", "70000"), "--port")
    _one_line_exit_2(view_cli("--frobnicate"), "unrecognized arguments")
    _one_line_exit_2(view_cli("--html", str(tmp_path / "x.html")), "--html needs --replay")
    _one_line_exit_2(view_cli("--replay", str(tmp_path), "--fps", "0"), "--fps")


def test_paper_page_is_at_most_5_mb(tmp_path):
    # The goal: the saved page of the 10.5 s paper run is at most 5 MB.
    run = lvictl.simulate(lvictl.Scenario("paper"), out=tmp_path / "run", measure_timing=False)
    assert run.ticks["t_s"][-1] > 10.4
    r = view_cli("--replay", str(tmp_path / "run"), "--html", str(tmp_path / "paper.html"))
    assert r.returncode == 0, r.stderr
    size = os.path.getsize(tmp_path / "paper.html")
    assert size <= 5_000_000, size
    html = (tmp_path / "paper.html").read_text()
    # Nothing is fetched: no src= or href= to anything outside the page.
    assert " src=" not in html and "<link " not in html


def test_live_mac_check_agrees_with_lvictl_verify(key):
    # The live view's per-message check (hashlib's keyed BLAKE2b) against lvictl.verify, the
    # project's, on signed messages, single-bit corruptions, truncations, unsigned and other channels.
    import random
    from lvictl.view.live import MacCheck
    check = MacCheck(key)
    rng = random.Random(5)
    for n in range(300):
        msg = lvictl.sign("LVI_STATE", bytes(rng.randrange(256) for _ in range(8 + n)) + bytes(32), key)
        cases = [msg, msg[:-1], bytes(len(msg)), msg[:-32] + bytes(32)]
        i = rng.randrange(len(msg))
        cases.append(msg[:i] + bytes([msg[i] ^ (1 << rng.randrange(8))]) + msg[i + 1:])
        for m in cases:
            for ch in ("LVI_STATE", "LVI_CONTROL_STATUS"):
                assert check(ch, m) == lvictl.verify(ch, m, key), (n, ch)


def test_live_shows_only_a_verified_target_that_the_controller_follows(key, tmp_path):
    # A streamed target reaches the page only when its MAC checks out and the controller's status
    # names its seq (target_seq): a forged target, a NaN one, or one the controller does not follow
    # never shows (docs/VIEWER.md, "Use").
    from types import SimpleNamespace

    from lvictl import lcmtypes
    from lvictl.view.live import Bus, Pusher
    from lvictl.view.scene import Scene

    other = tmp_path / "other.key"
    other.write_bytes(os.urandom(32))
    os.chmod(other, 0o600)

    def target(seq, position, key_file):
        m = lcmtypes.task_target_t()
        m.seq, m.session_id, m.frame, m.position = seq, 1, "wrist", list(position)
        m.has_rotation, m.rotation, m.max_speed, m.max_acceleration = 0, [0.0] * 3, 0.0, 0.0
        m.mac = [0] * 32
        return lvictl.sign("LVI_TARGET", m.encode(), key_file)

    bus = Bus(6, key)
    bus.OnTarget("LVI_TARGET", target(3, (0.4, 0.1, 0.5), key))
    bus.OnTarget("LVI_TARGET", target(4, (0.9, 0.9, 0.9), str(other)))            # forged
    bus.OnTarget("LVI_TARGET", target(5, (float("nan"), 0.0, 0.0), key))          # NaN
    bus.OnTarget("LVI_STATE", target(6, (0.2, 0.2, 0.2), key))                    # signed for another channel
    counts = bus.Snapshot()[3]
    assert (counts["accepted_targets"], counts["bad_mac"], counts["nan"]) == (1, 2, 1), counts

    def status(seq):
        return SimpleNamespace(target_seq=seq, ee_position=[0.0] * 3, ee_reference=[0.0] * 3, ee_error=0.0,
                               deadline_misses=0)

    assert bus.TargetOf(status(3)) == [0.4, 0.1, 0.5]
    for seq in (-1, 4, 5, 6, 7):
        assert bus.TargetOf(status(seq)) is None, seq
    assert bus.TargetOf(None) is None

    pusher = Pusher(Scene("paper", with_path=False), bus)
    state = SimpleNamespace(q=[0.0] * 6, tau=[0.0] * 6, utime=0, mode=0, flags=0)
    import json
    assert json.loads(pusher._state_json(state, status(3)))["goal"] == [0.4, 0.1, 0.5]
    assert "goal" not in json.loads(pusher._state_json(state, status(4)))
