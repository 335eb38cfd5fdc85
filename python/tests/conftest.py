"""Shared pieces of the lvictl tests: where the build and the source are, a skip that fails, and an
independent NumPy model of a URDF (forward kinematics, kinetic and potential energy) to check
lvictl.Model against."""
import math
import os
import xml.etree.ElementTree as ET

import numpy as np

SOURCE_DIR = os.environ.get("LVI_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD_DIR = os.environ.get("LVI_BUILD_DIR", os.path.join(SOURCE_DIR, "build"))

# A skip fails (python/testing/lvi_pytest_skip.py, next to the package in build/python).
pytest_plugins = ["lvi_pytest_skip"]


def tool(name):
    """A binary of the build tree (build/tools/<name>/<name>)."""
    path = os.path.join(BUILD_DIR, "tools", name, name)
    assert os.path.exists(path), f"{path} missing: build the whole tree first"
    return path


def _rpy(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _axis_angle(axis, a):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(a) * kx + (1 - math.cos(a)) * kx @ kx


def _origin(el):
    o = el.find("origin") if el is not None else None
    xyz = np.array([float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()])
    rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
    return _rpy(*rpy), xyz


class UrdfOracle:
    """A serial URDF in plain NumPy, written from the URDF specification (not from model/):
    link poses by chaining joint origins and axis rotations, link inertials, the motor's
    reflected inertia G^2 Jm from <transmission> (drake:gear_ratio, drake:rotor_inertia)."""

    def __init__(self, path):
        root = ET.parse(path).getroot()
        self.links = {}
        for link in root.findall("link"):
            inert = link.find("inertial")
            if inert is None:
                continue
            R, c = _origin(inert)
            m = float(inert.find("mass").get("value"))
            i = inert.find("inertia")
            g = lambda k: float(i.get(k, "0"))
            I = np.array([[g("ixx"), g("ixy"), g("ixz")], [g("ixy"), g("iyy"), g("iyz")],
                          [g("ixz"), g("iyz"), g("izz")]])
            self.links[link.get("name")] = (m, c, R @ I @ R.T)
        self.joints = []  # (name, type, parent, child, R0, p0, axis)
        for j in root.findall("joint"):
            R0, p0 = _origin(j)
            ax = j.find("axis")
            axis = np.array([float(v) for v in ax.get("xyz").split()]) if ax is not None else np.zeros(3)
            self.joints.append((j.get("name"), j.get("type"), j.find("parent").get("link"),
                                j.find("child").get("link"), R0, p0, axis))
        self.moving = [j for j in self.joints if j[1] in ("revolute", "continuous")]
        self.armature = np.zeros(len(self.moving))
        names = [j[0] for j in self.moving]
        for t in root.findall("transmission"):
            jn = t.find("joint").get("name")
            act = t.find("actuator")
            if jn not in names or act is None:
                continue
            vals = {child.tag.split("}")[-1]: float(child.get("value")) for child in act
                    if child.tag.split("}")[-1] in ("rotor_inertia", "gear_ratio")}
            self.armature[names.index(jn)] = vals.get("gear_ratio", 1.0) ** 2 * vals.get("rotor_inertia", 0.0)

    def poses(self, q):
        """{link: (R, p)} in the base frame."""
        out = {}
        base = {j[2] for j in self.joints} - {j[3] for j in self.joints}
        for b in base:
            out[b] = (np.eye(3), np.zeros(3))
        k = 0
        for name, typ, parent, child, R0, p0, axis in self.joints:  # URDFs list joints root to tip here
            Rp, pp = out[parent]
            R = Rp @ R0
            p = pp + Rp @ p0
            if typ in ("revolute", "continuous"):
                R = R @ _axis_angle(axis, q[k])
                k += 1
            out[child] = (R, p)
        return out

    def kinetic(self, q, qd, h=1e-6):
        """1/2 qd' H qd from link velocities (central differences of the poses along qd) plus the
        rotor's 1/2 sum G^2 Jm qd_i^2."""
        a, b = self.poses(q - h * qd), self.poses(q + h * qd)
        mid = self.poses(q)
        T = 0.5 * float(np.sum(self.armature * qd ** 2))
        for name, (m, c, I) in self.links.items():
            Ra, pa = a[name]
            Rb, pb = b[name]
            R, _ = mid[name]
            v = ((pb + Rb @ c) - (pa + Ra @ c)) / (2 * h)
            W = (Rb - Ra) / (2 * h) @ R.T  # skew(w), base frame
            w = np.array([W[2, 1], W[0, 2], W[1, 0]])
            T += 0.5 * m * v @ v + 0.5 * w @ (R @ I @ R.T) @ w
        return T

    def potential(self, q, gravity=(0.0, 0.0, -9.81)):
        g = np.asarray(gravity)
        V = 0.0
        for name, (m, c, _) in self.links.items():
            R, p = self.poses(q)[name]
            V -= m * g @ (p + R @ c)
        return V
