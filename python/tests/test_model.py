"""lvictl.Model against oracles that do not use model/: NumPy forward kinematics from the URDF,
finite differences, the kinetic energy (H), the potential energy (g) and the Lagrangian (c)."""
import os

import numpy as np
import pytest

import lvictl
from conftest import SOURCE_DIR, UrdfOracle

ARMS = {"puma560": "models/puma560/puma560.urdf", "panda": "models/panda/panda.urdf"}
RNG = np.random.default_rng(7)


def states(m, k=3):
    lo = np.where(np.isfinite(m.limits["q_min"]), m.limits["q_min"], -3.0)
    hi = np.where(np.isfinite(m.limits["q_max"]), m.limits["q_max"], 3.0)
    return [(lo + (hi - lo) * RNG.uniform(0.1, 0.9, m.nq), RNG.uniform(-1, 1, m.nq)) for _ in range(k)]


@pytest.fixture(params=list(ARMS))
def arm(request):
    return lvictl.Model(request.param), UrdfOracle(os.path.join(SOURCE_DIR, ARMS[request.param]))


def test_names_and_limits():
    m = lvictl.Model("puma560")
    assert m.nq == 6 and m.joint_names == [f"joint{i}" for i in range(1, 7)]
    assert "wrist_center" in m.frames and "tool0" in m.frames
    assert set(m.limits) == {"q_min", "q_max", "qd_max", "qdd_max", "tau_max"}
    assert all(v.shape == (6,) and v.dtype == np.float64 for v in m.limits.values())
    # A path gives the same model as the name.
    p = lvictl.Model(os.path.join(SOURCE_DIR, ARMS["puma560"]))
    assert np.array_equal(p.limits["tau_max"], m.limits["tau_max"])


def test_position_and_rotation_match_numpy_fk(arm):
    m, o = arm
    for q, _ in states(m):
        poses = o.poses(q)
        for link in poses:
            if link not in m.frames:
                continue
            R, p = poses[link]
            assert np.allclose(m.position(q, link), p, atol=1e-12), link
            assert np.allclose(m.rotation(q, link), R, atol=1e-12), link


def test_jacobians_match_finite_differences(arm):
    m, _ = arm
    frame = m.frames[-1]
    h = 1e-6
    for q, _ in states(m):
        J = m.jacobian(q, frame)
        Jp = m.jacobian(q, frame, pose=True)
        assert J.shape == (3, m.nq) and Jp.shape == (6, m.nq)
        assert np.array_equal(Jp[:3], J)
        R = m.rotation(q, frame)
        for i in range(m.nq):
            e = np.zeros(m.nq)
            e[i] = h
            v = (m.position(q + e, frame) - m.position(q - e, frame)) / (2 * h)
            W = (m.rotation(q + e, frame) - m.rotation(q - e, frame)) / (2 * h) @ R.T
            w = np.array([W[2, 1], W[0, 2], W[1, 0]])
            assert np.allclose(J[:, i], v, atol=1e-7)
            assert np.allclose(Jp[3:, i], w, atol=1e-7)


def test_jdot_qd_matches_finite_differences(arm):
    m, _ = arm
    frame = m.frames[-1]
    h = 1e-6
    for q, qd in states(m):
        fd = (m.jacobian(q + h * qd, frame, pose=True) - m.jacobian(q - h * qd, frame, pose=True)) / (2 * h) @ qd
        assert np.allclose(m.jdot_qd(q, qd, frame, pose=True), fd, atol=1e-6)
        assert np.allclose(m.jdot_qd(q, qd, frame), fd[:3], atol=1e-6)


def test_mass_matrix_is_the_kinetic_energy(arm):
    m, o = arm
    for q, _ in states(m):
        H = m.mass_matrix(q)
        assert np.allclose(H, H.T, atol=1e-12)
        for _ in range(4):
            qd = RNG.uniform(-1, 1, m.nq)
            assert 0.5 * qd @ H @ qd == pytest.approx(o.kinetic(q, qd), rel=1e-7, abs=1e-9)
        # Every entry, by polarisation of T.
        E = np.eye(m.nq)
        Hk = np.array([[o.kinetic(q, E[i] + E[j]) - o.kinetic(q, E[i]) - o.kinetic(q, E[j])
                        for j in range(m.nq)] for i in range(m.nq)])
        assert np.allclose(H, Hk, atol=1e-7 * max(1.0, np.abs(H).max()))


def test_gravity_is_the_gradient_of_the_potential_energy(arm):
    m, o = arm
    h = 1e-6
    for q, _ in states(m):
        E = np.eye(m.nq) * h
        fd = np.array([(o.potential(q + E[i]) - o.potential(q - E[i])) / (2 * h) for i in range(m.nq)])
        assert np.allclose(m.gravity(q), fd, atol=1e-6)


def test_bias_is_coriolis_from_the_lagrangian_plus_gravity(arm):
    m, _ = arm
    h = 1e-6
    for q, qd in states(m):
        # c_i = sum_jk (dH_ij/dq_k - 1/2 dH_jk/dq_i) qd_j qd_k, dH by central differences.
        dH = [(m.mass_matrix(q + e) - m.mass_matrix(q - e)) / (2 * h) for e in np.eye(m.nq) * h]
        c = np.array([sum(dH[k][i] @ qd * qd[k] for k in range(m.nq)) - 0.5 * qd @ dH[i] @ qd
                      for i in range(m.nq)])
        assert np.allclose(m.bias(q, qd), c + m.gravity(q), atol=1e-6)


def test_views_and_other_dtypes_are_taken():
    m = lvictl.Model("puma560")
    big = np.arange(12, dtype=np.float64) / 10
    q = big[::2]  # a strided view
    assert np.array_equal(m.position(q, "tool0"), m.position(np.ascontiguousarray(q), "tool0"))
    assert np.array_equal(m.gravity(np.zeros(6, dtype=np.int64)), m.gravity(np.zeros(6)))


def test_every_layout_and_dtype_reads_the_same_numbers():
    """The in-place fast path (aligned native float64, any strides) and the converting path give
    the numbers of a plain float64 copy; what NumPy cannot cast safely is a TypeError. Outputs are
    new, writable, C-ordered float64 arrays, never shared between calls."""
    m = lvictl.Model("puma560")
    q = np.linspace(-0.7, 0.9, 6)
    qd = np.linspace(0.3, -0.4, 6)
    want_g, want_J = m.gravity(q), m.jacobian(q, "tool0", pose=True)
    raw = np.zeros(6 * 8 + 1, dtype=np.uint8)[1:].view(np.float64)  # 8-byte data at an odd address
    raw[:] = q
    assert not raw.flags.aligned
    layouts = {
        "reversed view": q[::-1].copy()[::-1],
        "column of an F-order matrix": np.asfortranarray(np.column_stack([q, q]))[:, 1],
        "big-endian": q.astype(">f8"),
        "float32": q.astype(np.float32),
        "unaligned": raw,
        "read-only": np.frombuffer(q.tobytes(), dtype=np.float64),
        "memoryview": memoryview(q.copy()),
    }
    for name, v in layouts.items():
        tol = 1e-6 if name == "float32" else 0.0
        assert np.allclose(m.gravity(v), m.gravity(np.asarray(v, dtype=np.float64)), rtol=0, atol=0), name
        assert np.allclose(m.gravity(v), want_g, rtol=tol, atol=tol * 100), name
        assert np.allclose(m.jacobian(v, "tool0", pose=True), want_J, rtol=tol, atol=tol), name
    assert np.array_equal(m.bias(q[::-1].copy()[::-1], qd.astype(">f8")), m.bias(q, qd))
    for bad in ([0.0] * 6, q.astype(np.complex128), np.array(["0"] * 6), None):
        with pytest.raises(TypeError):
            m.gravity(bad)
    a, b = m.mass_matrix(q), m.mass_matrix(q)
    assert a.dtype == np.float64 and a.flags.c_contiguous and a.flags.writeable and a.flags.owndata
    a[0, 0] = -1.0
    assert b[0, 0] > 0 and m.mass_matrix(q)[0, 0] == b[0, 0]


@pytest.mark.parametrize("call, message", [
    (lambda m: m.position(np.zeros(7), "tool0"), "expected 6 joint positions, got 7"),
    (lambda m: m.bias(np.zeros(6), np.zeros(5)), "expected 6 joint velocities, got 5"),
    (lambda m: m.jacobian(np.zeros((2, 3)), "tool0"), "q: expected shape (6,), got (2, 3)"),
    (lambda m: m.gravity(np.array([0, 0, np.nan, 0, 0, 0])), "q[2] is nan"),
    (lambda m: m.bias(np.zeros(6), np.full(6, np.inf)), "qd[0] is inf"),
    (lambda m: m.position(np.zeros(6), "elbow"), 'unknown frame "elbow"'),
])
def test_bad_input_raises_value_error(call, message):
    m = lvictl.Model("puma560")
    with pytest.raises(ValueError) as e:
        call(m)
    assert message in str(e.value) and "\n" not in str(e.value)
    assert m.gravity(np.zeros(6)).shape == (6,)  # still usable


def test_missing_and_broken_urdf(tmp_path):
    with pytest.raises(FileNotFoundError, match="cannot open URDF file"):
        lvictl.Model(str(tmp_path / "none.urdf"))
    with pytest.raises(FileNotFoundError, match="shipped: panda, puma560"):
        lvictl.Model("kuka")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/>")
    with pytest.raises(ValueError):
        lvictl.Model(str(bad))
    with pytest.raises(TypeError):
        lvictl.Model("puma560").gravity("abc")
