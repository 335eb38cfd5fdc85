"""Run: one lvi_sim / tools/launch.sh --out directory (summary.json, ticks.csv, events.lcmlog),
or the result of lvictl.simulate."""
from __future__ import annotations

import io
import json
import os
from typing import Any, Dict, Iterator, NamedTuple, Optional, Union

import numpy as np

PathLike = Union[str, "os.PathLike[str]"]

# ticks.csv's one text column (metrics/run_metrics.cc WriteCsvHeader); every other one is a number.
_TEXT_COLUMNS = ("solver_status",)


def _fill_empty(body: str) -> str:
    """Every empty field (between two commas, or at either end of a line) as nan."""
    b = body.replace(",,", ",nan,").replace(",,", ",nan,").replace("\n,", "\nnan,").replace(",\n", ",nan\n")
    if b.startswith(","):
        b = "nan" + b
    if b.endswith(","):
        b += "nan"
    return b


def read_ticks(path: PathLike) -> Dict[str, np.ndarray]:
    """ticks.csv as a dict of arrays, one per column: float64 (an empty field is NaN), the
    solver_status column as an array of str. FileNotFoundError / ValueError (one line)."""
    path = os.fspath(path)
    with open(path) as f:
        header_line = f.readline()
        body = f.read()
    header = header_line.rstrip("\n").split(",")
    if not header_line.strip():
        raise ValueError(f"{path}: empty file, expected a header row")
    lines = body.splitlines()
    if not lines:
        raise ValueError(f"{path}: no data rows")
    ncol = len(header)
    text_idx = [i for i, h in enumerate(header) if h in _TEXT_COLUMNS]
    out: Dict[str, np.ndarray] = {}
    for i in text_idx:
        try:
            out[header[i]] = np.array([ln.split(",", i + 1)[i] for ln in lines], dtype=str)
        except IndexError:
            raise ValueError(f"{path}: a row has fewer than {ncol} fields") from None
    numeric = [i for i in range(ncol) if i not in text_idx]
    try:
        table = np.loadtxt(io.StringIO(_fill_empty(body)), delimiter=",", usecols=numeric,
                           dtype=np.float64, ndmin=2, comments=None)
    except ValueError as e:
        raise ValueError(f"{path}: {' '.join(str(e).split())}") from None
    if table.shape != (len(lines), len(numeric)) or any(ln.count(",") != ncol - 1 for ln in lines):
        raise ValueError(f"{path}: expected {ncol} fields in each of {len(lines)} rows")
    for k, i in enumerate(numeric):
        out[header[i]] = table[:, k].copy()
    return {h: out[h] for h in header}



# The CSV names each joint's unit (metrics/run_metrics.cc WriteCsvHeader): a revolute joint's
# columns end in rad, rad_s, rad_s2, nm; a prismatic joint's in these linear units.
LINEAR_UNIT = {"rad": "m", "rad_s": "m_s", "rad_s2": "m_s2", "nm": "n"}


def count_joints(cols) -> int:
    """The number of joints of a ticks table: q0, q1, ... in rad or m."""
    n = 0
    while f"q{n}_rad" in cols or f"q{n}_m" in cols:
        n += 1
    return n


def joint_column(cols, prefix: str, i: int, unit: str):
    """Joint i's column prefix{i}_unit, or its linear-unit column for a prismatic joint."""
    name = f"{prefix}{i}_{unit}"
    return cols[name] if name in cols else cols[f"{prefix}{i}_{LINEAR_UNIT[unit]}"]


class Event(NamedTuple):
    """One event of an event log: its channel, timestamp (us), raw bytes and decoded message
    (an lcm-gen type of the package lvi; None for a message of no lvictl type)."""
    channel: str
    timestamp_us: int
    data: bytes
    message: Any


class Run:
    """A finished run: `summary` (the summary JSON as a dict, lvi_sim's keys), `ticks` (a dict
    of NumPy arrays, one per column of ticks.csv), `directory` (None for an in-memory run
    without out=), and events() from its event log."""

    def __init__(self, summary: dict, ticks: Dict[str, np.ndarray], directory: Optional[str] = None,
                 key: Any = None, completed: Optional[bool] = None):
        self.summary = summary
        self.ticks = ticks
        self.directory = directory
        self._key = key
        self.event_log = os.path.join(directory, "events.lcmlog") if directory else None
        self.completed = bool(summary.get("completed", completed)) if completed is None else completed

    @property
    def scheme(self) -> str:
        return self.summary.get("scheme", "")

    @property
    def nq(self) -> int:
        return count_joints(self.ticks)

    def joint_matrix(self, prefix: str, unit: str) -> np.ndarray:
        """(ticks, nq) from the columns prefix{i}_unit, e.g. joint_matrix("q", "rad"); a prismatic
        joint's column is in its linear unit (q{i}_m for "rad": LINEAR_UNIT)."""
        return np.column_stack([joint_column(self.ticks, prefix, i, unit) for i in range(self.nq)])

    def events(self) -> Iterator[Event]:
        """The event log's events in order, decoded with lcm-gen's Python types (by their
        fingerprint). With a key (read_run's key_file), each one's MAC is checked first and a
        message that fails raises ValueError naming the event. Needs PyPI's lcm."""
        if self.event_log is None:
            raise FileNotFoundError("this run has no event log (simulate(..., out=DIR) writes one)")
        path = self.event_log
        if not os.path.exists(path):
            raise FileNotFoundError(f"{path}: missing (lvi_sim --out without --no-event-log writes it)")
        import lcm  # PyPI's lcm (EventLog); imported here so the rest works without it
        from . import _lvictl, lcmtypes
        by_fp = {t._get_packed_fingerprint(): t for t in
                 (getattr(lcmtypes, name) for name in dir(lcmtypes) if name.endswith("_t"))}
        log = lcm.EventLog(path, "r")
        try:
            for k, ev in enumerate(log):
                data = bytes(ev.data)
                if self._key is not None:
                    reason = _lvictl.auth_check(ev.channel, data, self._key)
                    if reason != "ok":
                        raise ValueError(f"{path}: event {k} on {ev.channel}: {reason}")
                t = by_fp.get(data[:8])
                yield Event(ev.channel, ev.timestamp, data, t.decode(data) if t is not None else None)
        finally:
            log.close()


def read_run(directory: PathLike, key_file: Optional[PathLike] = None) -> Run:
    """The Run in an lvi_sim --out (or tools/launch.sh --out) directory. With key_file, events()
    verifies every message's MAC. FileNotFoundError when summary.json or ticks.csv is missing."""
    directory = os.fspath(directory)
    spath = os.path.join(directory, "summary.json")
    tpath = os.path.join(directory, "ticks.csv")
    for p in (spath, tpath):
        if not os.path.exists(p):
            raise FileNotFoundError(f"{p}: missing (expected lvi_sim --out output)")
    with open(spath) as f:
        try:
            summary = json.load(f)
        except json.JSONDecodeError as e:
            raise ValueError(f"{spath}: bad JSON: {e}") from None
    if key_file is not None:
        key_file = os.fspath(key_file)
        if not os.path.exists(key_file):
            raise FileNotFoundError(f"key file {key_file}: cannot open")
    return Run(summary, read_ticks(tpath), directory, key_file)
