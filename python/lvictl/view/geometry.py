"""What the viewer draws for an arm: per link, a list of shapes in the link's frame (docs/VIEWER.md).

From the URDF's <visual> elements where it has any, else from a sidecar <urdf dir>/meshes/visuals.urdf
(the Panda's: models/panda/meshes), else capsules between the joint frames sized from the link
lengths (the PUMA560, whose URDF has no <visual>). Shapes:

    {"type": "mesh", "positions": float32 array (3 * 3 * triangles,), m, link frame}
    {"type": "box", "size": [x, y, z], "origin": [x, y, z, qx, qy, qz, qw]}
    {"type": "capsule", "radius": r, "a": [x, y, z], "b": [x, y, z]}      (segment a-b, m)
    {"type": "sphere", "radius": r, "origin": [...]}, {"type": "cylinder", "radius", "length", "origin"}

Bad input (a missing or malformed URDF, an unreadable mesh, a visual of a link the URDF does not
have): ValueError / FileNotFoundError with a one-line message.
"""
from __future__ import annotations

import math
import os
import struct
import xml.etree.ElementTree as ET
from typing import Dict, List, Optional, Tuple

import numpy as np

# Capsule radius = kCapsuleRadiusPerLength * link length, clamped to [kCapsuleRadiusMin, kCapsuleRadiusMax] (m).
kCapsuleRadiusPerLength = 0.12
kCapsuleRadiusMin = 0.025
kCapsuleRadiusMax = 0.06
# Joint offsets shorter than this (m) get no capsule (coincident frames).
kMinCapsuleLength = 1e-4
# A joint ball's radius over the radius of the capsule that ends at the joint.
kJointBallScale = 1.2
kSidecar = os.path.join("meshes", "visuals.urdf")


def _floats(text: Optional[str], n: int, what: str) -> List[float]:
    try:
        v = [float(x) for x in (text or "").split()]
    except ValueError:
        raise ValueError(f"{what}: expected {n} numbers, got '{text}'") from None
    if len(v) != n or not all(math.isfinite(x) for x in v):
        raise ValueError(f"{what}: expected {n} finite numbers, got '{text}'")
    return v


def RpyToQuaternion(rpy: List[float]) -> List[float]:
    """URDF roll-pitch-yaw (fixed axes X, Y, Z: R = Rz(y) Ry(p) Rx(r)) as a quaternion [x, y, z, w]."""
    r, p, y = (0.5 * a for a in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return [sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy]


def _origin(el: ET.Element, what: str) -> Tuple[List[float], List[float]]:
    o = el.find("origin")
    if o is None:
        return [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]
    xyz = _floats(o.get("xyz", "0 0 0"), 3, f"{what} origin xyz")
    rpy = _floats(o.get("rpy", "0 0 0"), 3, f"{what} origin rpy")
    return xyz, RpyToQuaternion(rpy)


def _rotate(q: List[float], v: np.ndarray) -> np.ndarray:
    """Rotates the rows of v (k, 3) by the unit quaternion q = [x, y, z, w]."""
    x, y, z, w = q
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return v @ r.T


def LoadStl(path: str) -> np.ndarray:
    """The triangles of an STL file (binary or ASCII) as (triangles, 3, 3) float64 vertices, in the
    file's units. FileNotFoundError / ValueError (one line) for a missing, truncated or empty file."""
    if not os.path.isfile(path):
        raise FileNotFoundError(f"mesh {path}: no such file")
    with open(path, "rb") as f:
        data = f.read()
    if len(data) >= 84:
        (count,) = struct.unpack_from("<I", data, 80)
        if 84 + 50 * count == len(data) and count > 0:
            rec = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]),
                                count=count, offset=84)
            tris = rec["v"].astype(np.float64)
            if not np.all(np.isfinite(tris)):
                raise ValueError(f"mesh {path}: non-finite vertex")
            return tris
    text = data.decode("ascii", errors="replace")
    if text.lstrip().startswith("solid"):
        verts = []
        for line in text.splitlines():
            parts = line.split()
            if parts and parts[0] == "vertex":
                verts.append(_floats(" ".join(parts[1:]), 3, f"mesh {path} vertex"))
        if verts and len(verts) % 3 == 0:
            return np.array(verts, dtype=np.float64).reshape(-1, 3, 3)
    raise ValueError(f"mesh {path}: not a binary or ASCII STL with triangles")


def _mesh_shape(el: ET.Element, base_dir: str, what: str) -> Dict:
    fn = el.get("filename", "")
    if fn.startswith("package://") or fn.startswith("file://"):
        fn = fn.split("://", 1)[1]
        fn = os.path.join(base_dir, os.path.basename(fn)) if not os.path.isabs(fn) else fn
    path = fn if os.path.isabs(fn) else os.path.join(base_dir, fn)
    if not path.lower().endswith(".stl"):
        raise ValueError(f"{what}: mesh '{fn}': only STL meshes are read (docs/VIEWER.md)")
    tris = LoadStl(path)
    scale = _floats(el.get("scale", "1 1 1"), 3, f"{what} mesh scale")
    return {"type": "mesh", "triangles": tris * np.array(scale)}


def _visual_shapes(visual: ET.Element, base_dir: str, what: str) -> Dict:
    xyz, quat = _origin(visual, what)
    g = visual.find("geometry")
    if g is None or len(g) == 0:
        raise ValueError(f"{what}: <visual> without <geometry>")
    s = g[0]
    if s.tag == "mesh":
        shape = _mesh_shape(s, base_dir, what)
        tris = shape.pop("triangles").reshape(-1, 3)
        shape["positions"] = (_rotate(quat, tris) + np.array(xyz)).astype(np.float32).reshape(-1)
        return shape
    if s.tag == "box":
        return {"type": "box", "size": _floats(s.get("size"), 3, f"{what} box size"), "origin": xyz + quat}
    if s.tag == "sphere":
        return {"type": "sphere", "radius": _floats(s.get("radius"), 1, f"{what} sphere radius")[0],
                "origin": xyz + quat}
    if s.tag == "cylinder":
        return {"type": "cylinder", "radius": _floats(s.get("radius"), 1, f"{what} cylinder radius")[0],
                "length": _floats(s.get("length"), 1, f"{what} cylinder length")[0], "origin": xyz + quat}
    raise ValueError(f"{what}: unknown geometry <{s.tag}>")


def _parse(path: str) -> ET.Element:
    if not os.path.isfile(path):
        raise FileNotFoundError(f"URDF {path}: no such file")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        raise ValueError(f"URDF {path}: bad XML: {e}") from None
    if root.tag != "robot":
        raise ValueError(f"URDF {path}: the root element is <{root.tag}>, expected <robot>")
    return root


def _visuals(root: ET.Element, base_dir: str, links: List[str], source: str) -> Dict[str, List[Dict]]:
    out: Dict[str, List[Dict]] = {}
    for link in root.findall("link"):
        name = link.get("name", "")
        vis = link.findall("visual")
        if not vis:
            continue
        if name not in links:
            raise ValueError(f"{source}: <visual> of link '{name}', which the arm's URDF does not have")
        out[name] = [_visual_shapes(v, base_dir, f"{source}: link {name}") for v in vis]
    return out


def CapsuleRadius(length: float) -> float:
    """The capsule radius for a link of this length, m."""
    return min(kCapsuleRadiusMax, max(kCapsuleRadiusMin, kCapsuleRadiusPerLength * length))


def _capsules(root: ET.Element, links: List[str]) -> Dict[str, List[Dict]]:
    """One capsule per joint (fixed ones too) from its parent link's frame origin to the joint's
    origin, in the parent's frame; and for a movable joint at the end of such a capsule, a ball of
    kJointBallScale times the capsule's radius on the child link (so a link that is only a joint,
    like the PUMA560's link5 at the wrist, is drawn and takes its joint's colour)."""
    out: Dict[str, List[Dict]] = {name: [] for name in links}
    for j in root.findall("joint"):
        parent = (j.find("parent").get("link") if j.find("parent") is not None else "")
        child = (j.find("child").get("link") if j.find("child") is not None else "")
        xyz, _ = _origin(j, f"joint {j.get('name')}")
        length = math.sqrt(sum(x * x for x in xyz))
        if parent not in out or length < kMinCapsuleLength:
            continue
        r = CapsuleRadius(length)
        out[parent].append({"type": "capsule", "radius": r, "a": [0.0, 0.0, 0.0], "b": xyz})
        if j.get("type") != "fixed" and child in out:
            out[child].append({"type": "sphere", "radius": kJointBallScale * r, "origin": [0.0] * 6 + [1.0]})
    return {k: v for k, v in out.items() if v}


def ArmGeometry(urdf: str) -> Dict:
    """{"links": {link name: [shapes]}, "source": "visual" | "sidecar" | "capsules"} for the URDF."""
    root = _parse(urdf)
    links = [l.get("name", "") for l in root.findall("link")]
    base = os.path.dirname(os.path.abspath(urdf))
    shapes = _visuals(root, base, links, urdf)
    if shapes:
        return {"links": shapes, "source": "visual"}
    side = os.path.join(base, kSidecar)
    if os.path.isfile(side):
        shapes = _visuals(_parse(side), os.path.dirname(side), links, side)
        if shapes:
            return {"links": shapes, "source": "sidecar"}
    return {"links": _capsules(root, links), "source": "capsules"}
