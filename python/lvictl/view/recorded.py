"""A recorded run as page frames (docs/VIEWER.md, "Replay and saved pages").

From the run directory's ticks.csv (q, commanded torques, reference, EE error, deadline misses);
the plant's mode and flags from its events.lcmlog when there is one (joint_state_t, matched by the
state sequence number of each tick; with a key file only messages whose MAC verifies count).
Frames are sampled at `fps` (default 60/s, the page's play rate): the tick at or after each frame
time; the EE error of a frame is the largest over the ticks it stands for, so no peak is lost.
"""
from __future__ import annotations

import json
import os
from typing import Dict, Optional

import numpy as np

from .. import auth_check, lcmtypes, read_ticks
from .scene import F32, Scene

kDefaultFps = 60.0


def _state_flags(log_path: str, key_file: Optional[str]) -> Dict[int, tuple]:
    """{state seq: (mode, flags)} of the plant's joint_state_t messages in the event log."""
    import lcm  # PyPI's lcm (EventLog)
    out: Dict[int, tuple] = {}
    fp = lcmtypes.joint_state_t._get_packed_fingerprint()
    log = lcm.EventLog(log_path, "r")
    try:
        for ev in log:
            if ev.channel != "LVI_STATE":
                continue
            data = bytes(ev.data)
            if data[:8] != fp or (key_file and auth_check(ev.channel, data, key_file) != "ok"):
                continue
            m = lcmtypes.joint_state_t.decode(data)
            out.setdefault(int(m.seq), (int(m.mode), int(m.flags)))
    finally:
        log.close()
    return out


def _run_scenario(run_dir: str, scenario: Optional[str]) -> str:
    if scenario:
        return scenario
    spath = os.path.join(run_dir, "summary.json")
    if os.path.isfile(spath):
        with open(spath) as f:
            try:
                name = json.load(f).get("scenario", "")
            except json.JSONDecodeError:
                name = ""
        if name:
            return name
    raise ValueError(f"{run_dir}: no scenario named in summary.json; give --scenario")


def RecordedFrames(run_dir: str, scenario: Optional[str] = None, fps: float = kDefaultFps,
                   key_file: Optional[str] = None):
    """(scene, page JSON) of the run in run_dir. FileNotFoundError when it has no ticks.csv."""
    tpath = os.path.join(run_dir, "ticks.csv")
    if not os.path.isdir(run_dir):
        raise FileNotFoundError(f"run directory {run_dir}: no such directory")
    if not os.path.isfile(tpath):
        raise FileNotFoundError(f"run directory {run_dir}: no ticks.csv (expected lvi_sim or launch.sh --out output)")
    if not (fps > 0 and fps <= 1000):
        raise ValueError(f"--fps: expected 0 < fps <= 1000, got {fps}")
    scene = Scene(_run_scenario(run_dir, scenario), with_path=False)
    ticks = read_ticks(tpath)
    nq = scene.arm.nq
    if f"q{nq - 1}_rad" not in ticks or f"q{nq}_rad" in ticks:
        raise ValueError(f"{tpath}: its joint count does not match the scenario's arm ({nq} joints)")
    t = ticks["t_s"]
    ok = np.isfinite(t) & np.all(np.isfinite(np.column_stack([ticks[f"q{i}_rad"] for i in range(nq)])), axis=1)
    rows = np.nonzero(ok)[0]
    if len(rows) == 0:
        raise ValueError(f"{tpath}: no row with a finite time and joint positions")
    tt = t[rows]
    idx = rows[np.unique(np.searchsorted(tt, np.arange(tt[0], tt[-1] + 1e-9, 1.0 / fps)).clip(0, len(rows) - 1))]
    q = np.column_stack([ticks[f"q{i}_rad"][idx] for i in range(nq)])
    tau = np.column_stack([ticks[f"tau_cmd{i}_nm"][idx] for i in range(nq)])
    ref_all = np.column_stack([ticks["ref_x_m"], ticks["ref_y_m"], ticks["ref_z_m"]])
    err_all = np.nan_to_num(ticks["ee_error_m"], nan=0.0)
    bounds = np.append(idx, len(t))
    err = np.array([err_all[a:max(a + 1, b)].max() for a, b in zip(bounds[:-1], bounds[1:])])
    misses = np.nan_to_num(ticks["deadline_misses"][idx], nan=0.0)
    poses = np.stack([scene.arm.Poses(qi) for qi in q])
    ee = np.stack([scene.arm.Ee(qi) for qi in q])
    mode = np.full(len(idx), -1.0)
    flags = np.zeros(len(idx))
    log_path = os.path.join(run_dir, "events.lcmlog")
    source = "ticks.csv"
    if os.path.isfile(log_path):
        by_seq = _state_flags(log_path, key_file)
        seqs = ticks["state_seq"][idx]
        for k, s in enumerate(seqs):
            if np.isfinite(s) and int(s) in by_seq:
                mode[k], flags[k] = by_seq[int(s)]
        source = "ticks.csv + events.lcmlog" + (" (verified)" if key_file else "")
    fin = np.all(np.isfinite(ref_all), axis=1)
    path_rows = np.nonzero(fin)[0]
    path = ref_all[path_rows[np.unique(np.searchsorted(t[path_rows], np.arange(0, t[-1] + 1e-9, 0.01))
                                       .clip(0, len(path_rows) - 1))]] if len(path_rows) else np.zeros((0, 3))
    scene.path = path
    page = scene.Json(live=False, source=source, run=os.path.basename(os.path.abspath(run_dir)), fps=fps)
    page["frames"] = {"n": int(len(idx)), "t": F32(t[idx] - tt[0]), "poses": F32(poses), "q": F32(q),
                      "tau": F32(np.nan_to_num(tau)), "ee": F32(ee), "ref": F32(np.nan_to_num(ref_all[idx])),
                      "err": F32(err), "misses": F32(misses), "mode": F32(mode), "flags": F32(flags)}
    return scene, page
