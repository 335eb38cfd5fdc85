"""lvictl from Python: the arm model, the QP schemes and solvers, the in-process simulator, the
run directories and their event logs, and the message authentication (docs/PYTHON.md).

    import lvictl
    m = lvictl.Model("puma560")
    run = lvictl.simulate(lvictl.Scenario("paper"), scheme="mvn")
    print(run.summary["ee_error_max_m"], run.ticks["t_s"][-1])
"""
from __future__ import annotations

import json
import os
from typing import Optional, Union


def _data_dir() -> Optional[str]:
    """models/, scenarios/, config/: lvictl/data when installed by pip, else the build tree's
    <build>/share/lvictl (this package is <build>/python/lvictl)."""
    here = os.path.dirname(os.path.abspath(__file__))
    for d in (os.path.join(here, "data"), os.path.join(here, "..", "..", "share", "lvictl")):
        if os.path.isdir(os.path.join(d, "models")) and os.path.isdir(os.path.join(d, "scenarios")):
            return os.path.realpath(d)
    return None


# The C++ core finds its data through $LVI_DATA_DIR (common/paths/paths.h); a value already set
# wins. Set before the module's first lookup.
if not os.environ.get("LVI_DATA_DIR") and _data_dir():
    os.environ["LVI_DATA_DIR"] = _data_dir()

from ._lvictl import (Gains, Model, QpResult, QpSolver, Scenario, auth_check,  # noqa: E402
                      scheme_qp, sign, solve_qp, verify)
from ._run import Event, Run, read_run, read_ticks  # noqa: E402
from . import _lvictl  # noqa: E402

try:  # lcm-gen's Python types (package lvi), generated at build time from lcmtypes/*.lcm
    import lvi as lcmtypes  # noqa: E402
except ImportError:  # pragma: no cover - a broken install
    lcmtypes = None

DATA_DIR = os.environ.get("LVI_DATA_DIR")
SCHEMES = ["mtn", "iwt", "man", "mke", "mvn", "conventional_mtn", "pinv_man", "pinv_mvn"]
QP_SCHEMES = SCHEMES[:5]
VELOCITY_LEVEL = {"mke", "mvn", "pinv_mvn"}


def simulate(scenario: Scenario, scheme: Optional[str] = None, rate: Optional[float] = None,
             until: Optional[float] = None, out: Optional[Union[str, "os.PathLike[str]"]] = None,
             measure_timing: bool = True) -> Run:
    """lvi_sim's in-process loop (the controller and the Bullet plant in lockstep) on `scenario`,
    with lvi_sim's --scheme, --rate, --until; the GIL is released while it runs. Returns a Run
    with `summary` (lvi_sim's summary JSON as a dict) and `ticks` (ticks.csv's columns, collected
    in memory at full precision: no file; NaN where the CSV has an empty field). With out=DIR,
    DIR gets what `lvi_sim --out DIR` writes (summary.json, ticks.csv, events.lcmlog), so
    read_run(DIR) gives the same Run (its ticks as the CSV's 9 significant digits). ValueError for a bad scenario or argument."""
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario: expected an lvictl.Scenario, got {type(scenario).__name__}")
    d = os.fspath(out) if out is not None else None
    if d is not None:
        os.makedirs(d, exist_ok=True)
    csv_path = os.path.join(d, "ticks.csv") if d is not None else ""
    log_path = os.path.join(d, "events.lcmlog") if d is not None else ""
    text, completed, wall_s, ticks = _lvictl._simulate(scenario, scheme, rate, until, csv_path, log_path,
                                                       measure_timing)
    if d is not None:
        with open(os.path.join(d, "summary.json"), "w") as f:
            f.write(text + "\n")
    run = Run(json.loads(text), ticks, d, completed=completed)
    run.wall_s = wall_s
    return run


__all__ = ["Model", "Scenario", "Gains", "QpSolver", "QpResult", "solve_qp", "scheme_qp", "simulate",
           "Run", "Event", "read_run", "read_ticks", "sign", "verify", "auth_check", "lcmtypes",
           "SCHEMES", "QP_SCHEMES", "VELOCITY_LEVEL", "DATA_DIR"]
