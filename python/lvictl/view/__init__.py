"""See the arm (docs/VIEWER.md): a live 3D view of a run on the bus, the replay of a recorded run,
and a recorded run as one HTML page that opens from disk with no server.

    import lvictl.view
    lvictl.view.save_html("runs/paper/mtn", "mtn.html")              # a page to open or send
    lvictl.view.replay("runs/paper/mtn", port=8080)                  # serve it (blocks)
    lvictl.view.live(scenario="paper", key_file="lvi.key")           # the bus, at http://127.0.0.1:8080/

Command line: `python -m lvictl.view --help` (tools/view.sh).
"""
from __future__ import annotations

import os
import signal
import sys
import threading
from typing import Optional

from .geometry import ArmGeometry, CapsuleRadius, LoadStl
from .page import Html, WriteHtml
from .recorded import RecordedFrames, kDefaultFps
from .scene import Arm, Scene

kDefaultPort = 8080
kDefaultHost = "127.0.0.1"


def save_html(run_dir: str, out: str, scenario: Optional[str] = None, fps: float = kDefaultFps,
              key_file: Optional[str] = None) -> int:
    """Writes the page of the run in run_dir to out; returns its size in bytes."""
    _, page = RecordedFrames(os.fspath(run_dir), scenario, fps, key_file)
    return WriteHtml(page, os.fspath(out))


def _check_key(key_file: str) -> None:
    """FileNotFoundError / ValueError (one line) unless key_file holds a usable key."""
    from .. import sign
    sign("LVI_STATE", bytes(40), key_file)


def _serve(server, on_ready, stop: threading.Event) -> None:
    def on_signal(signum, frame):  # noqa: ARG001
        stop.set()
        threading.Thread(target=server.shutdown, daemon=True).start()
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, on_signal)
        signal.signal(signal.SIGINT, on_signal)
    if on_ready:
        on_ready(server)
    try:
        server.serve_forever(poll_interval=0.2)
    finally:
        stop.set()
        server.server_close()


def _url(server) -> str:
    host, port = server.server_address[:2]
    return f"http://{'localhost' if host in ('127.0.0.1', '::1') else host}:{port}/"


def _announce(server) -> None:
    print(f"view: {_url(server)}", flush=True)


def replay(run_dir: str, port: int = kDefaultPort, host: str = kDefaultHost, scenario: Optional[str] = None,
           fps: float = kDefaultFps, key_file: Optional[str] = None, on_ready=_announce) -> None:
    """Serves the page of a recorded run (play, pause, time slider) until SIGINT/SIGTERM."""
    from .live import MakeServer
    _, page = RecordedFrames(os.fspath(run_dir), scenario, fps, key_file)
    server = MakeServer(host, port, Html(page).encode("utf-8"), None, None)
    _serve(server, on_ready, threading.Event())


def live(scenario: str = "paper", lcm_url: Optional[str] = None, key_file: Optional[str] = None,
         insecure: bool = False, port: int = kDefaultPort, host: str = kDefaultHost, on_ready=_announce) -> None:
    """Listens on the bus (every message verified with key_file) and serves the live page until
    SIGINT/SIGTERM. ValueError / FileNotFoundError / OSError (one line) for a bad key, scenario or
    a port in use."""
    from .live import Bus, Listen, MakeServer, OpenBus, Pusher
    if key_file is None and not insecure:
        raise ValueError("--key-file is required (or --insecure for a bus without authentication)")
    if key_file is not None:
        _check_key(key_file)
    scene = Scene(scenario)
    url = lcm_url or os.environ.get("LCM_DEFAULT_URL") or "udpm://239.255.76.67:7667?ttl=0"
    bus = Bus(scene.arm.nq, key_file)
    pusher = Pusher(scene, bus)
    server = MakeServer(host, port, Html(scene.Json(live=True, source="LCM")).encode("utf-8"), pusher, bus)
    lc = OpenBus(url, bus)
    stop = threading.Event()
    threads = [threading.Thread(target=Listen, args=(lc, stop), daemon=True),
               threading.Thread(target=pusher.Run, daemon=True)]
    for t in threads:
        t.start()
    try:
        _serve(server, on_ready, stop)
    finally:
        pusher.stopped = True
        with pusher.cond:
            pusher.cond.notify_all()
        for t in threads:  # so nothing holds the model at exit
            t.join(2.0)


__all__ = ["save_html", "replay", "live", "Scene", "Arm", "ArmGeometry", "CapsuleRadius", "LoadStl", "Html",
           "WriteHtml", "RecordedFrames"]
