"""lvictl.simulate and lvictl.read_run against lvi_sim itself: the same summary (every key and
value, timing off) and the same ticks.csv; the event log decoded by lcm-gen's Python types agrees
with the CSV."""
import json
import subprocess

import numpy as np
import pytest

import lvictl
from conftest import tool

UNTIL = "2.0"


def lvi_sim(*args):
    p = subprocess.run([tool("lvi_sim"), "--scenario", "paper", "--quiet", "--no-timing", *args],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p.stdout


def strip_wall(summary):
    s = json.loads(json.dumps(summary))
    s.get("sim", {}).pop("wall_s", None)
    s.get("sim", {}).pop("realtime_factor", None)
    return s


@pytest.mark.parametrize("scheme", ["mtn", "mvn", "pinv_man"])
def test_simulate_gives_lvi_sims_summary(scheme, tmp_path):
    expected = json.loads(lvi_sim("--scheme", scheme, "--until", UNTIL, "--json"))
    run = lvictl.simulate(lvictl.Scenario("paper"), scheme=scheme, until=float(UNTIL), measure_timing=False)
    assert strip_wall(run.summary) == strip_wall(expected)
    assert run.completed is True and run.scheme == scheme
    n = int(round(float(UNTIL) * 1000))
    assert run.ticks["t_s"].shape[0] >= n and run.ticks["solver_status"].dtype.kind == "U"
    assert run.directory is None  # no file behind an in-memory run
    # Every column against lvi_sim's own ticks.csv of the same run (9 significant digits).
    lvi_sim("--scheme", scheme, "--until", UNTIL, "--out", str(tmp_path), "--no-event-log")
    csv = lvictl.read_ticks(tmp_path / "ticks.csv")
    assert list(csv) == list(run.ticks)
    for k, v in csv.items():
        if v.dtype.kind == "f":
            assert np.allclose(v, run.ticks[k], rtol=5e-9, atol=0, equal_nan=True), k
        else:
            assert np.array_equal(v, run.ticks[k]), k


def test_read_run_and_out_match_lvi_sim_out(tmp_path):
    lvi_sim("--scheme", "mke", "--until", UNTIL, "--out", str(tmp_path / "cli"))
    ref = lvictl.read_run(tmp_path / "cli")
    run = lvictl.simulate(lvictl.Scenario("paper"), scheme="mke", until=float(UNTIL), out=tmp_path / "py",
                          measure_timing=False)
    again = lvictl.read_run(tmp_path / "py")
    assert strip_wall(run.summary) == strip_wall(ref.summary) == strip_wall(again.summary)
    # What simulate(out=) writes is what lvi_sim --out writes, byte for byte.
    assert (tmp_path / "py" / "ticks.csv").read_bytes() == (tmp_path / "cli" / "ticks.csv").read_bytes()
    assert list(ref.ticks) == list(run.ticks) == list(again.ticks)
    # The in-memory ticks are the CSV's values at full precision: equal to its 9 significant
    # digits (WriteCsvRow's precision), NaN exactly where it has an empty field.
    for k, v in ref.ticks.items():
        if v.dtype.kind == "f":
            assert run.ticks[k].dtype == np.float64 and run.ticks[k].shape == v.shape, k
            assert np.array_equal(np.isnan(v), np.isnan(run.ticks[k])), k
            assert np.allclose(v, run.ticks[k], rtol=5e-9, atol=0, equal_nan=True), k
        else:
            assert np.array_equal(v, run.ticks[k]), k
    # The CSV as numbers, independently of read_ticks: NumPy's own CSV reader.
    raw = np.genfromtxt(tmp_path / "cli" / "ticks.csv", delimiter=",", names=True)
    assert np.array_equal(raw["q3_rad"], ref.ticks["q3_rad"], equal_nan=True)
    assert (tmp_path / "py" / "events.lcmlog").exists()


def test_events_decode_to_the_ticks(tmp_path):
    lvi_sim("--scheme", "man", "--until", "0.5", "--out", str(tmp_path))
    run = lvictl.read_run(tmp_path)
    events = list(run.events())
    kinds = {type(e.message).__name__ for e in events}
    assert {"joint_state_t", "joint_command_t", "control_status_t"} <= kinds
    states, seen = [], set()
    for e in events:  # each seq once: a re-publication (state 0 answering the hello) keeps its seq
        if type(e.message).__name__ == "joint_state_t" and e.message.seq not in seen:
            seen.add(e.message.seq)
            states.append(e.message)
    q = np.array([s.q for s in states])
    # Every state the plant published, in order, is a row of the CSV's measured q.
    Q = run.joint_matrix("q", "rad")
    assert q.shape[1] == 6 and len(q) >= len(Q) - 1
    assert np.allclose(q[: len(Q)], Q[: len(q)], atol=1e-8)


def test_events_with_a_key_check_every_mac(tmp_path):
    lvi_sim("--scheme", "man", "--until", "0.05", "--out", str(tmp_path))
    key = bytes(range(32))
    keyfile = tmp_path / "key"
    keyfile.write_bytes(key)
    keyfile.chmod(0o600)
    # lvi_sim's in-process loop does not sign (no key): a keyed read must refuse the first event.
    with pytest.raises(ValueError, match="event 0 on LVI_.*: unsigned"):
        next(lvictl.read_run(tmp_path, key_file=keyfile).events())
    # Each event signed here verifies; a flipped bit does not.
    for e in lvictl.read_run(tmp_path).events():
        signed = lvictl.sign(e.channel, e.data, key)
        assert lvictl.verify(e.channel, signed, keyfile)
        assert not lvictl.verify(e.channel, signed[:-1] + bytes([signed[-1] ^ 1]), key)


def test_simulate_bad_input(tmp_path):
    sc = lvictl.Scenario("paper")
    with pytest.raises(ValueError, match="scheme"):
        lvictl.simulate(sc, scheme="fast")
    with pytest.raises(ValueError, match="rate"):
        lvictl.simulate(sc, rate=0.0)
    bad = sc.copy()
    bad.q0 = np.zeros(5)
    with pytest.raises(ValueError, match="q0: expected 6 joint positions, got 5"):
        lvictl.simulate(bad, until=0.01)
    with pytest.raises(TypeError):
        lvictl.simulate("paper")
    with pytest.raises(FileNotFoundError, match="summary.json"):
        lvictl.read_run(tmp_path)
    assert lvictl.simulate(sc, until=0.01).completed


def test_read_ticks_against_the_csv_module(tmp_path):
    """Empty fields (at either end and in the middle of a row) are NaN, text stays text; every
    value as Python's csv module and float() read it."""
    import csv
    p = tmp_path / "ticks.csv"
    p.write_text("a,b,solver_status,c\n,1.5,solved,\n2,,task_relaxed,3e-9\n-4,5,,6\n")
    got = lvictl.read_ticks(p)
    rows = list(csv.reader(open(p)))
    for j, name in enumerate(rows[0]):
        col = [r[j] for r in rows[1:]]
        if name == "solver_status":
            assert list(got[name]) == col
        else:
            assert np.array_equal(got[name], [float(x) if x else np.nan for x in col], equal_nan=True)
    (tmp_path / "short.csv").write_text("a,b\n1,2\n3\n")
    with pytest.raises(ValueError, match="short.csv"):
        lvictl.read_ticks(tmp_path / "short.csv")
