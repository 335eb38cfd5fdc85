"""Bad input from a script: a clear one-line exception, and the interpreter lives on (checked in a
child interpreter that runs every bad call and then exits normally)."""
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import lvictl


def test_scenario_fields_read_and_set():
    sc = lvictl.Scenario("paper")
    assert sc.name == "paper" and sc.duration == 10.0 and sc.rate_hz == 1000.0 and len(sc.q0) == 6
    sc.scheme = "mvn"
    sc.duration = 2.0
    sc.rate_hz = 500.0
    sc.line_delta = np.array([0.0, 0.1, 0.0])
    sc.gains.task_kp = 5.0
    sc.solver_method = "projection"
    assert (sc.scheme, sc.duration, sc.rate_hz, sc.gains.task_kp, sc.solver_method) == ("mvn", 2.0, 500.0, 5.0, "projection")
    assert np.array_equal(sc.line_delta, [0.0, 0.1, 0.0])
    with pytest.raises(ValueError, match="scheme"):
        sc.scheme = "fastest"
    with pytest.raises(ValueError, match="method"):
        sc.solver_method = "simplex"
    with pytest.raises(ValueError, match=r"line_delta: expected shape \(3,\)"):
        sc.line_delta = np.zeros(2)
    with pytest.raises(ValueError, match="not finite"):
        sc.q0 = np.array([0, np.nan])


def test_missing_and_broken_scenarios(tmp_path):
    with pytest.raises(FileNotFoundError, match="cannot open file"):
        lvictl.Scenario(str(tmp_path / "none.toml"))
    with pytest.raises(FileNotFoundError):
        lvictl.Scenario("no_such_scenario")
    bad = tmp_path / "bad.toml"
    bad.write_text("duration = [oops\n")
    with pytest.raises(ValueError) as e:
        lvictl.Scenario(str(bad))
    assert "bad.toml" in str(e.value) and "\n" not in str(e.value)
    unknown = tmp_path / "unknown.toml"
    unknown.write_text("scheme = 'mtn'\nspeed = 3\n")
    with pytest.raises(ValueError, match="speed"):
        lvictl.Scenario(str(unknown))


def test_the_interpreter_survives_every_bad_call():
    script = textwrap.dedent("""
        import numpy as np, lvictl
        m = lvictl.Model("puma560"); sc = lvictl.Scenario("paper")
        bad_frame = sc.copy(); bad_frame.frame = "elbow"
        bad = [
            lambda: m.mass_matrix(np.zeros(0)), lambda: m.jacobian(np.full(6, np.inf), "tool0"),
            lambda: m.position(np.zeros((6, 1)), "tool0"), lambda: m.position(None, "tool0"),
            lambda: lvictl.solve_qp(np.eye(2), np.zeros(2), np.zeros((0, 2)), np.zeros(0),
                                    np.zeros(3), np.zeros(2)),
            lambda: lvictl.solve_qp(np.eye(0), np.zeros(0), np.zeros((0, 0)), np.zeros(0),
                                    np.zeros(0), np.zeros(0)),
            lambda: lvictl.QpSolver(-1, 2), lambda: lvictl.QpSolver(10**9, 10**9),
            lambda: lvictl.QpSolver(2, 0).solve(np.eye(2), np.zeros(2), np.zeros((1, 2)),
                                               np.zeros(1), np.zeros(2), np.zeros(2)),
            lambda: lvictl.scheme_qp(sc, "mtn", np.zeros(6), np.zeros(6), float("nan")),
            lambda: lvictl.simulate(sc, until=-1.0), lambda: lvictl.simulate(sc, rate=1e9),
            lambda: lvictl.sign("x", b"", b""), lambda: lvictl.verify("x", b"", 3),
            lambda: lvictl.read_run("/nonexistent"), lambda: lvictl.Model(""),
            lambda: lvictl.Scenario.from_toml("q0 = 'x'"),
            # The array conversion's edges: 3-D, 0-D, complex, text, object arrays, a scalar.
            lambda: m.gravity(np.zeros((1, 2, 3))), lambda: m.gravity(np.float64(0.0)),
            lambda: m.gravity(np.zeros(6, dtype=complex)), lambda: m.gravity(np.array(["a"] * 6)),
            lambda: m.gravity(np.array([object()] * 6)), lambda: m.bias(np.zeros(6), 0.0),
            lambda: m.jdot_qd(np.zeros(6), np.zeros(7), "tool0"),
            # solve_qp: sizes that disagree are refused before any solver of that size is made.
            lambda: lvictl.solve_qp(np.eye(6), np.zeros(10000), np.zeros((0, 6)), np.zeros(0),
                                    np.zeros(6), np.zeros(6)),
            lambda: lvictl.solve_qp(np.eye(2), np.zeros(2), np.zeros((1, 2)), np.zeros(1),
                                    np.zeros(2), np.zeros(2), A=np.zeros((5, 3)),
                                    a_lower=np.zeros(5), a_upper=np.zeros(5)),
            lambda: lvictl.solve_qp(np.full((2, 2), np.nan), np.zeros(2), np.zeros((0, 2)),
                                    np.zeros(0), -np.ones(2), np.ones(2)),
            # A frame the scenario's model does not have, in the controller and in the simulator.
            lambda: lvictl.scheme_qp(bad_frame, "mtn", np.zeros(6), np.zeros(6), 0.0),
            lambda: lvictl.simulate(bad_frame, until=0.01),
            # solve / solve_qp's own argument parsing (vectorcall): an uninitialized solver,
            # None or a list for an array, a method that is not a str, a stray keyword.
            lambda: lvictl.QpSolver.__new__(lvictl.QpSolver).solve(np.eye(2), np.zeros(2), np.zeros((0, 2)),
                                                                np.zeros(0), -np.ones(2), np.ones(2)),
            lambda: lvictl.solve_qp(None, None, None, None, None, None),
            lambda: lvictl.solve_qp([[1.0]], [0.0], [[1.0]], [0.0], [0.0], [1.0]),
            lambda: lvictl.solve_qp(np.eye(1), np.zeros(1), np.ones((1, 1)), np.zeros(1), np.zeros(1),
                                    np.ones(1), method=None),
            lambda: lvictl.QpSolver(1, 1).solve(W=np.eye(1), b=np.zeros(1), J=np.ones((1, 1)), d=np.zeros(1),
                                                lower=np.zeros(1), upper=np.ones(1), x0=np.zeros(1)),
        ]
        for k, f in enumerate(bad):
            try:
                f()
            except (ValueError, TypeError, FileNotFoundError, OverflowError, MemoryError) as e:
                assert str(e).strip(), k
            else:
                raise SystemExit(f"call {k} raised nothing")
        print("alive", len(bad))
    """)
    p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "alive 34"


def test_a_skipped_test_fails(tmp_path):
    """The suites' shared plugin (python/testing/lvi_pytest_skip.py, loaded by their conftest.py
    as here): a test that skips makes pytest fail, and says why; a passing one does not."""
    (tmp_path / "conftest.py").write_text('pytest_plugins = ["lvi_pytest_skip"]\n')
    (tmp_path / "test_skips.py").write_text(
        "import pytest\n\ndef test_ok():\n    pass\n\ndef test_skips():\n    pytest.skip('not here')\n")
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(tmp_path)],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 1, run.stdout + run.stderr
    assert "skipped tests fail the suite" in run.stdout and "1 failed, 1 passed" in run.stdout, run.stdout
