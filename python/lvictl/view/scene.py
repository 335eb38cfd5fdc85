"""The data a view page draws (docs/VIEWER.md): the arm's shapes, its limits, the task's path and
obstacle (the scene), and per frame the link poses and the run's state (frames).

Poses come from lvictl.Model (position and rotation of every link frame), never from kinematics
written here. Big arrays travel as base64 of little-endian float32 ("f32:" prefix), so a saved
page of the 10.5 s paper run stays small (docs/VIEWER.md, "Size").
"""
from __future__ import annotations

import base64
import math
import os
import tomllib
from typing import Dict, List, Optional

import numpy as np

from .. import DATA_DIR, Model, Scenario, simulate
from .geometry import ArmGeometry

# Warning thresholds the page uses for the joint colouring, fractions of the joint's range:
# from kNearLimit the link shades towards red; within kAtLimit it takes the warning colour.
kNearLimit = 0.10
kAtLimit = 0.01


def F32(a) -> str:
    """An array as "f32:" + base64 of its little-endian float32 values (row-major)."""
    return "f32:" + base64.b64encode(np.ascontiguousarray(a, dtype="<f4").tobytes()).decode("ascii")


def ScenarioFile(name_or_path: str) -> str:
    """A scenario TOML by path, or a shipped one by name ("paper"). FileNotFoundError (one line)."""
    if os.path.isfile(name_or_path):
        return os.path.abspath(name_or_path)
    for d in (DATA_DIR or "", os.getcwd()):
        p = os.path.join(d, "scenarios", name_or_path + ".toml")
        if os.path.isfile(p):
            return p
    raise FileNotFoundError(f"scenario '{name_or_path}': no such file or shipped scenario")


def _urdf_path(sc: Scenario, toml_path: str) -> str:
    u = sc.urdf
    for base in (os.path.dirname(toml_path), DATA_DIR or ""):
        p = os.path.join(base, u)
        if os.path.isfile(p):
            return os.path.abspath(p)
    if os.path.isfile(u):
        return os.path.abspath(u)
    raise FileNotFoundError(f"the scenario's urdf '{u}': no such file")


def _rotation_to_quaternion(r: np.ndarray) -> List[float]:
    """A rotation matrix as a unit quaternion [x, y, z, w] (Shepperd's method)."""
    t = r[0, 0] + r[1, 1] + r[2, 2]
    if t > 0:
        s = 2.0 * math.sqrt(1.0 + t)
        return [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s]
    i = int(np.argmax([r[0, 0], r[1, 1], r[2, 2]]))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2.0 * math.sqrt(max(1e-300, 1.0 + r[i, i] - r[j, j] - r[k, k]))
    q = [0.0, 0.0, 0.0, 0.0]
    q[i] = 0.25 * s
    q[j] = (r[j, i] + r[i, j]) / s
    q[k] = (r[k, i] + r[i, k]) / s
    q[3] = (r[k, j] - r[j, k]) / s
    return q


class Arm:
    """The arm of a scenario: its model, shapes, and which links each joint moves."""

    def __init__(self, urdf: str, frame: str):
        self.urdf = urdf
        self.model = Model(urdf)
        self.geometry = ArmGeometry(urdf)
        frames = set(self.model.frames)
        self.links = sorted(self.geometry["links"], key=self._chain_order)
        for name in self.links + [frame]:
            if name not in frames:
                raise ValueError(f"unknown URDF frame '{name}' (not a frame of {urdf})")
        self.frame = frame
        self.nq = self.model.nq
        self.joint_of_link = [self._moving_joint(name) for name in self.links]

    def _chain_order(self, link: str) -> int:
        return len(self._ancestors(link))

    def _ancestors(self, link: str) -> List[tuple]:
        """(joint name, joint type) from the link up to the root."""
        import xml.etree.ElementTree as ET
        if not hasattr(self, "_parent"):
            root = ET.parse(self.urdf).getroot()
            self._parent = {j.find("child").get("link"): (j.get("name"), j.get("type"), j.find("parent").get("link"))
                            for j in root.findall("joint")}
        out = []
        while link in self._parent:
            name, kind, link = self._parent[link]
            out.append((name, kind))
        return out

    def _moving_joint(self, link: str) -> int:
        """Index (in the model's joint order) of the nearest movable joint above the link, -1 for none."""
        for name, kind in self._ancestors(link):
            if kind in ("revolute", "continuous", "prismatic") and name in self.model.joint_names:
                return list(self.model.joint_names).index(name)
        return -1

    def Poses(self, q: np.ndarray) -> np.ndarray:
        """(links, 7): position (m) and quaternion [x, y, z, w] of every drawn link at q."""
        out = np.empty((len(self.links), 7))
        for k, name in enumerate(self.links):
            out[k, :3] = self.model.position(q, name)
            out[k, 3:] = _rotation_to_quaternion(self.model.rotation(q, name))
        return out

    def Ee(self, q: np.ndarray) -> np.ndarray:
        return self.model.position(q, self.frame)


def _shape_json(s: Dict) -> Dict:
    d = dict(s)
    if "positions" in d:
        d["positions"] = F32(d["positions"])
    return d


def _obstacle(toml_path: str) -> Optional[Dict]:
    with open(toml_path, "rb") as f:
        try:
            doc = tomllib.load(f)
        except tomllib.TOMLDecodeError as e:
            raise ValueError(f"{toml_path}: bad TOML: {e}") from None
    ob = doc.get("obstacle")
    if not ob:
        return None
    return {"center": [float(x) for x in ob["center"]], "radius": float(ob["radius"]),
            "margin": float(ob.get("margin", 0.0))}


def ReferencePath(sc: Scenario) -> np.ndarray:
    """The task's reference r_d(t) over the whole task, (points, 3) m: from the controller's own
    reference generator (an in-process lockstep run of the scenario, lvictl.simulate), sampled
    every 10 ms."""
    run = simulate(sc, measure_timing=False)
    ref = np.column_stack([run.ticks["ref_x_m"], run.ticks["ref_y_m"], run.ticks["ref_z_m"]])
    t = run.ticks["t_s"]
    keep = np.unique(np.searchsorted(t, np.arange(0.0, t[-1] + 1e-9, 0.01)).clip(0, len(t) - 1))
    ref = ref[keep]
    return ref[np.all(np.isfinite(ref), axis=1)]


class Scene:
    """What does not change during a run: the arm, limits, path, obstacle, labels."""

    def __init__(self, scenario: str, with_path: bool = True):
        self.toml = ScenarioFile(scenario)
        self.scenario = Scenario(self.toml)
        self.arm = Arm(_urdf_path(self.scenario, self.toml), self.scenario.frame)
        self.obstacle = _obstacle(self.toml)
        self.path = ReferencePath(self.scenario) if with_path else None

    def Json(self, **meta) -> Dict:
        lim = self.arm.model.limits
        sc = self.scenario
        return {
            "meta": dict({"scenario": sc.name, "arm": self.arm.model.name, "frame": self.arm.frame,
                          "scheme": sc.scheme, "method": sc.solver_method, "nq": self.arm.nq,
                          "joints": list(self.arm.model.joint_names),
                          "geometry": self.arm.geometry["source"], "near_limit": kNearLimit,
                          "at_limit": kAtLimit}, **meta),
            "links": [{"name": n, "joint": j, "shapes": [_shape_json(s) for s in self.arm.geometry["links"][n]]}
                      for n, j in zip(self.arm.links, self.arm.joint_of_link)],
            # No limit (a continuous joint) as +-1e30: JSON has no infinity, and the page then
            # finds the joint far from any limit.
            "limits": {k: [float(np.clip(x, -1e30, 1e30)) for x in lim[k]] for k in ("q_min", "q_max", "tau_max")},
            "path": F32(self.path) if self.path is not None and len(self.path) else None,
            "obstacle": self.obstacle,
        }
