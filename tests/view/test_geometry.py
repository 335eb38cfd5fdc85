"""The viewer's geometry (python/lvictl/view/geometry.py): capsules between the PUMA560's joint
frames sized from its link lengths, STL loading, the Panda's shipped meshes, and bad input."""
import os
import struct

import numpy as np
import pytest

import lvictl
from lvictl.view import ArmGeometry, CapsuleRadius, LoadStl
from lvictl.view.scene import Arm, _rotation_to_quaternion

from conftest import SOURCE_DIR

PUMA = os.path.join(SOURCE_DIR, "models", "puma560", "puma560.urdf")
PANDA = os.path.join(SOURCE_DIR, "models", "panda", "panda.urdf")


def _rot(qx, qy, qz, qw):
    return np.array([[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
                     [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
                     [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)]])


def test_puma_capsules_have_the_dh_link_lengths():
    # docs/PUMA560.md's DH lengths (m), written here, not read from the URDF: the shoulder height
    # d1 = 0.67183, a2 = 0.4318, the offset (a3, d3) = (0.0203, 0.15005), d4 = 0.4318, the tool 0.1.
    g = ArmGeometry(PUMA)
    assert g["source"] == "capsules"
    caps = [s for shapes in g["links"].values() for s in shapes if s["type"] == "capsule"]
    lengths = sorted(round(float(np.linalg.norm(s["b"])), 5) for s in caps)
    expect = sorted([0.67183, 0.4318, round(float(np.hypot(0.0203, 0.15005)), 5), 0.4318, 0.1])
    assert lengths == expect
    for s in caps:
        length = float(np.linalg.norm(s["b"]))
        assert s["radius"] == pytest.approx(min(0.06, max(0.025, 0.12 * length)))
        assert 0.025 <= s["radius"] <= 0.06


def test_every_joint_moves_a_drawn_shape():
    # The joint colouring shows each joint on the links it moves: every joint must move one.
    for urdf, frame in ((PUMA, "tool0"), (PANDA, "panda_hand_tcp")):
        arm = Arm(urdf, frame)
        assert sorted(set(j for j in arm.joint_of_link if j >= 0)) == list(range(arm.nq)), urdf


def test_puma_capsules_join_the_joint_frames_at_every_configuration():
    # Placed by lvictl.Model's poses, each capsule runs from its link's frame to the next frame's
    # origin (the capsules form a connected chain from the base to the tool), at random q.
    arm = Arm(PUMA, "tool0")
    rng = np.random.default_rng(7)
    lim = arm.model.limits
    for _ in range(20):
        q = rng.uniform(lim["q_min"], lim["q_max"])
        poses = arm.Poses(q)
        ends = []
        for k, name in enumerate(arm.links):
            p, r = poses[k, :3], _rot(*poses[k, 3:])
            assert np.allclose(r @ r.T, np.eye(3), atol=1e-12)
            assert np.allclose(r, arm.model.rotation(q, name), atol=1e-12)
            for s in arm.geometry["links"][name]:
                if s["type"] != "capsule":
                    assert np.allclose(s["origin"], [0, 0, 0, 0, 0, 0, 1])   # a joint ball, at the joint
                    continue
                assert np.allclose(r @ np.array(s["a"]) + p, arm.model.position(q, name), atol=1e-12)
                ends.append(r @ np.array(s["b"]) + p)
        origins = [arm.model.position(q, f) for f in ("link2", "link3", "link4", "tool0")]
        origins.append(arm.model.position(q, "link1") + arm.model.rotation(q, "link1") @ [0, 0, 0.67183])
        for o in origins:
            assert min(np.linalg.norm(e - o) for e in ends) < 1e-12, "a joint frame without a capsule ending on it"


def test_quaternion_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(200):
        a, b = rng.normal(size=3), rng.normal(size=3)
        r = np.linalg.qr(np.column_stack([a, b, np.cross(a, b)]))[0]
        r = r * np.sign(np.linalg.det(r))
        assert np.allclose(_rot(*_rotation_to_quaternion(r)), r, atol=1e-12)


def _tetra():
    return np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 0], [0, 1, 0], [0, 0, 1]],
                     [[0, 0, 0], [0, 0, 1], [1, 0, 0]], [[1, 0, 0], [0, 1, 0], [0, 0, 1]]], dtype=float) * 0.25


def test_stl_binary_and_ascii(tmp_path):
    tris = _tetra()
    b = tmp_path / "t.stl"
    with open(b, "wb") as f:
        f.write(b"binary written by the test".ljust(80, b"\0") + struct.pack("<I", len(tris)))
        for t in tris:
            f.write(struct.pack("<12fH", 0, 0, 0, *t.reshape(-1), 0))
    a = tmp_path / "a.stl"
    a.write_text("solid t\n" + "".join("facet normal 0 0 0\nouter loop\n" + "".join(
        f"vertex {v[0]} {v[1]} {v[2]}\n" for v in t) + "endloop\nendfacet\n" for t in tris) + "endsolid t\n")
    assert np.array_equal(LoadStl(str(b)), tris)
    assert np.array_equal(LoadStl(str(a)), tris)
    (tmp_path / "short.stl").write_bytes(b.read_bytes()[:-7])
    with pytest.raises(ValueError, match="not a binary or ASCII STL"):
        LoadStl(str(tmp_path / "short.stl"))
    with pytest.raises(FileNotFoundError, match="no such file"):
        LoadStl(str(tmp_path / "none.stl"))


def test_panda_meshes_are_shipped_and_placed():
    # The shipped collision meshes (models/panda/meshes) load, and at q = 0 every link's mesh,
    # placed by lvictl.Model, lies within the Panda's published envelope: a 0.855 m reach from the
    # shoulder (0.333 m above the base), so within 1.3 m of the base, and each mesh touches the
    # neighbourhood of its own frame (within 0.2 m: no mesh drawn at some other link's place).
    g = ArmGeometry(PANDA)
    assert g["source"] == "sidecar"
    meshes = {n: s for n, shapes in g["links"].items() for s in shapes if s["type"] == "mesh"}
    assert sorted(meshes) == sorted([f"panda_link{i}" for i in range(8)] + ["panda_hand"])
    arm = Arm(PANDA, "panda_hand_tcp")
    q = np.zeros(arm.nq)
    poses = arm.Poses(q)
    for k, name in enumerate(arm.links):
        if name not in meshes:
            continue
        v = meshes[name]["positions"].reshape(-1, 3).astype(float)
        assert len(v) >= 3 * 100, f"{name}: {len(v) // 3} triangles"
        w = v @ _rot(*poses[k, 3:]).T + poses[k, :3]
        assert np.max(np.linalg.norm(w, axis=1)) < 1.3
        assert np.min(np.linalg.norm(w - poses[k, :3], axis=1)) < 0.2
    total = sum(os.path.getsize(os.path.join(SOURCE_DIR, "models", "panda", "meshes", f))
                for f in os.listdir(os.path.join(SOURCE_DIR, "models", "panda", "meshes")))
    assert total < 300_000
    assert os.path.isfile(os.path.join(SOURCE_DIR, "models", "panda", "meshes", "LICENSE"))


def test_geometry_bad_input(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such file"):
        ArmGeometry(str(tmp_path / "none.urdf"))
    (tmp_path / "bad.urdf").write_text("<robot><link name='a'>")
    with pytest.raises(ValueError, match="bad XML"):
        ArmGeometry(str(tmp_path / "bad.urdf"))
    (tmp_path / "ghost.urdf").write_text(
        "<robot name='r'><link name='a'/><link name='ghost_link_only_here'/></robot>")
    (tmp_path / "arm.urdf").write_text(
        "<robot name='r'><link name='a'><visual><geometry><box size='1 1'/></geometry></visual></link></robot>")
    with pytest.raises(ValueError, match="box size: expected 3"):
        ArmGeometry(str(tmp_path / "arm.urdf"))
    os.makedirs(tmp_path / "meshes")
    (tmp_path / "meshes" / "visuals.urdf").write_text(
        "<robot name='v'><link name='elsewhere'><visual><geometry><sphere radius='0.1'/></geometry></visual></link></robot>")
    (tmp_path / "plain.urdf").write_text("<robot name='r'><link name='a'/></robot>")
    with pytest.raises(ValueError, match="link 'elsewhere', which the arm's URDF does not have"):
        ArmGeometry(str(tmp_path / "plain.urdf"))
    assert CapsuleRadius(0.0) == 0.025 and CapsuleRadius(10.0) == 0.06
