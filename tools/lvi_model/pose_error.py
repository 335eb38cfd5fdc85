#!/usr/bin/env python3
"""Orientation error of a run, from its ticks.csv and the URDF alone (no lvictl code).

  tools/lvi_model/pose_error.py --urdf models/panda/panda.urdf --frame panda_hand_tcp \
      --scenario scenarios/panda_line.toml RUN_DIR/ticks.csv [RUN_DIR2/ticks.csv ...]

For each CSV prints one JSON line: the largest angle (rad) between the frame's orientation at
the measured q of each tick and the reference, the frame's orientation at the scenario's q0
(a fixed-orientation task; [task] rotation must be 0), i.e. max over ticks of
acos((tr(R(q0)^T R(q)) - 1) / 2). The kinematics are computed here from the URDF's <origin>,
<axis> and joint types (a prismatic joint does not turn), in plain Python. The CSV's q has 9 significant
digits, so angles below ~1e-8 rad are at the rounding floor. Exit 2 with one line on bad input.
"""
import argparse
import csv
import json
import math
import sys
import tomllib
import xml.etree.ElementTree as ET


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def rot_axis(u, th):
    x, y, z = u
    c, s, v = math.cos(th), math.sin(th), 1.0 - math.cos(th)
    return [[c + x * x * v, x * y * v - z * s, x * z * v + y * s],
            [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
            [z * x * v - y * s, z * y * v + x * s, c + z * z * v]]


def rpy(r, p, y):
    return matmul(rot_axis((0, 0, 1), y), matmul(rot_axis((0, 1, 0), p), rot_axis((1, 0, 0), r)))


def floats(text, default):
    return [float(t) for t in text.split()] if text else default


def chain(urdf_path, frame):
    root = ET.parse(urdf_path).getroot()
    by_child = {}
    for j in root.findall("joint"):
        o = j.find("origin")
        xyz = floats(o.get("xyz") if o is not None else None, [0.0, 0.0, 0.0])
        ang = floats(o.get("rpy") if o is not None else None, [0.0, 0.0, 0.0])
        ax = j.find("axis")
        axis = floats(ax.get("xyz") if ax is not None else None, [1.0, 0.0, 0.0])
        n = math.sqrt(sum(a * a for a in axis))
        by_child[j.find("child").get("link")] = (j.get("type"), j.find("parent").get("link"),
                                                 xyz, rpy(*ang), [a / n for a in axis], j.get("name"))
    path, link = [], frame
    while link in by_child:
        path.append(by_child[link])
        link = by_child[link][1]
    if not path and frame not in [l.get("name") for l in root.findall("link")]:
        raise ValueError(f"unknown frame {frame!r}")
    path = list(reversed(path))
    # q's order: the moving joints from the root to the frame (a serial chain; the frame is at or
    # beyond the last moving joint); a prismatic joint takes a q entry but does not turn it.
    moving = [p[5] for p in path if p[0] in ("revolute", "continuous", "prismatic")]
    return path, moving


def rotation(path, moving, q):
    R = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    for typ, _parent, _xyz, Ro, axis, name in path:
        R = matmul(R, Ro)
        if typ in ("revolute", "continuous"):
            R = matmul(R, rot_axis(axis, q[moving.index(name)]))
    return R


def angle(Ra, Rb):
    tr = sum(Ra[k][i] * Rb[k][i] for i in range(3) for k in range(3))  # tr(Ra^T Rb)
    return math.acos(max(-1.0, min(1.0, (tr - 1.0) / 2.0)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--urdf", required=True)
    ap.add_argument("--frame", required=True)
    ap.add_argument("--scenario", required=True)
    ap.add_argument("csv", nargs="+")
    a = ap.parse_args()
    try:
        with open(a.scenario, "rb") as f:
            sc = tomllib.load(f)
        q0 = [float(v) for v in sc["q0"]]
        if any(v != 0.0 for v in sc.get("task", {}).get("rotation", [0.0, 0.0, 0.0])):
            raise ValueError("the scenario's [task] rotation is not 0: not a fixed-orientation task")
        path, moving = chain(a.urdf, a.frame)
        R0 = rotation(path, moving, q0)
        for name in a.csv:
            worst, rows, no_state = 0.0, 0, 0
            with open(name, newline="") as f:
                for row in csv.DictReader(f):
                    # a prismatic joint's column is q{i}_m (the CSV names each joint's unit)
                    cells = [row[f"q{i}_rad"] if f"q{i}_rad" in row else row[f"q{i}_m"]
                             for i in range(len(moving))]
                    if all(c == "" for c in cells):
                        no_state += 1  # the logger saw this tick's status but not its state
                        continue
                    q = [float(c) for c in cells]
                    worst = max(worst, angle(R0, rotation(path, moving, q)))
                    rows += 1
            print(json.dumps({"csv": name, "ticks": rows, "ticks_without_state": no_state,
                              "max_orientation_error_rad": worst}))
    except (OSError, KeyError, ValueError, tomllib.TOMLDecodeError) as e:
        print(f"pose_error.py: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
