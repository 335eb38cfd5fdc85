"""The live view's server (docs/VIEWER.md, "Live"): an LCM listener that verifies every message
(lvictl.verify) and keeps the newest good state and status, and a stdlib HTTP server that serves
the page and pushes the newest state to each open page as Server-Sent Events at kPushHz.

A message that fails its MAC, does not decode, carries a NaN/Inf or the wrong joint count changes
nothing and is counted (the counts are pushed to the page). The listener does no per-message work
beyond verify + decode + checks; poses are computed once per push (kPushHz), not per message, so a
1 kHz bus costs the viewer about two verifications and decodes a millisecond.

The per-message MAC check is hashlib's keyed BLAKE2b (the MAC of docs/SECURITY.md: BLAKE2b-256
keyed with the 32-byte key over channel || 0x00 || message[:-32]), about 4 us a message, not
lvictl.verify, which costs ~110 us a call (it builds an Authenticator per call): at 2000 messages a
second that would be a fifth of a core. MacCheck proves the two agree before the viewer starts.
"""
from __future__ import annotations

import hashlib
import hmac
import http.server
import json
import math
import socketserver
import threading
import time
from typing import Dict, Optional

import numpy as np

from .. import lcmtypes, sign, verify
from .scene import Scene

kPushHz = 60.0
kCountsHz = 4.0
kStateChannel = "LVI_STATE"
kStatusChannel = "LVI_CONTROL_STATUS"
kTargetChannel = "LVI_TARGET"
kTargetsKept = 64  # streamed targets remembered by seq, to show the one the controller follows


class MacCheck:
    """verify(channel, message) for one key: keyed BLAKE2b-256, as lvictl.verify. The constructor
    checks it against lvictl.sign and lvictl.verify on probe messages (ValueError if they differ)."""

    def __init__(self, key_file: str):
        with open(key_file, "rb") as f:
            self.key = f.read()
        probe = bytes(range(8)) + b"probe message" + bytes(32)
        good = sign(kStateChannel, probe, key_file)
        bad = good[:-1] + bytes([good[-1] ^ 1])
        if not (self(kStateChannel, good) and verify(kStateChannel, good, key_file) and
                not self(kStateChannel, bad) and not self(kStatusChannel, good) and not self(kStateChannel, probe)):
            raise ValueError(f"key file {key_file}: the viewer's MAC check disagrees with lvictl.verify")

    def __call__(self, channel: str, data: bytes) -> bool:
        if len(data) < 8 + 32 or not any(data[-32:]):
            return False
        mac = hashlib.blake2b(channel.encode() + b"\0" + data[:-32], key=self.key, digest_size=32).digest()
        return hmac.compare_digest(mac, data[-32:])


def _finite(*arrays) -> bool:
    return all(math.isfinite(x) for a in arrays for x in a)


class Bus:
    """The newest verified state and status from LCM, and the counts of what was refused."""

    def __init__(self, nq: int, key: Optional[str]):
        self.nq = nq
        self.check = MacCheck(key) if key is not None else None
        self.lock = threading.Lock()
        self.state = None
        self.status = None
        self.version = 0
        self.targets: Dict[int, list] = {}  # seq -> position (m), verified task_target_t
        self.counts: Dict[str, int] = {"accepted_states": 0, "accepted_status": 0, "accepted_targets": 0,
                                       "bad_mac": 0, "nan": 0, "wrong_joints": 0, "undecodable": 0}

    def _count(self, what: str) -> None:
        with self.lock:
            self.counts[what] += 1

    def _verified(self, channel: str, data: bytes) -> bool:
        if self.check is not None and not self.check(channel, data):
            self._count("bad_mac")
            return False
        return True

    def _decoded(self, channel: str, data: bytes, kind):
        """The message of type kind when its MAC checks out and it decodes; None (counted) else."""
        if not self._verified(channel, data):
            return None
        try:
            return kind.decode(data)
        except Exception:  # noqa: BLE001 - any malformed encoding is one count
            self._count("undecodable")
            return None

    def OnState(self, channel: str, data: bytes) -> None:
        m = self._decoded(channel, data, lcmtypes.joint_state_t)
        if m is None:
            return
        if m.num_joints != self.nq:
            self._count("wrong_joints")
            return
        if not _finite(m.q, m.qd, m.tau):
            self._count("nan")
            return
        with self.lock:
            self.state = m
            self.version += 1
            self.counts["accepted_states"] += 1

    def OnStatus(self, channel: str, data: bytes) -> None:
        m = self._decoded(channel, data, lcmtypes.control_status_t)
        if m is None:
            return
        if m.num_joints != self.nq:
            self._count("wrong_joints")
            return
        if not _finite(m.ee_position, m.ee_reference, [m.ee_error]):
            self._count("nan")
            return
        with self.lock:
            self.status = m
            self.counts["accepted_status"] += 1

    def OnTarget(self, channel: str, data: bytes) -> None:
        """A streamed target (LVI_TARGET), kept by seq: the page shows the one the controller's
        verified status says it follows (target_seq), so an unauthenticated target never shows."""
        m = self._decoded(channel, data, lcmtypes.task_target_t)
        if m is None:
            return
        if not _finite(m.position):
            self._count("nan")
            return
        with self.lock:
            self.targets[int(m.seq)] = [float(v) for v in m.position]
            while len(self.targets) > kTargetsKept:
                self.targets.pop(min(self.targets))
            self.counts["accepted_targets"] += 1

    def TargetOf(self, st) -> Optional[list]:
        """The position of the target the status says the controller follows, or None."""
        if st is None or getattr(st, "target_seq", -1) < 0:
            return None
        with self.lock:
            return self.targets.get(int(st.target_seq))

    def Snapshot(self):
        with self.lock:
            return self.version, self.state, self.status, dict(self.counts)


def _round(values, digits: int = 5):
    return [round(float(v), digits) for v in values]


class Pusher:
    """Builds the newest state's event once per push period and wakes every open page."""

    def __init__(self, scene: Scene, bus: Bus):
        self.scene = scene
        self.bus = bus
        self.cond = threading.Condition()
        self.state_event = None
        self.status_event = None
        self.counts_event = None
        self.state_serial = 0  # +1 per new state event: a page gets each state once
        self.serial = 0
        self.stopped = False

    def _state_json(self, m, st) -> str:
        arm = self.scene.arm
        q = np.asarray(m.q, dtype=np.float64)
        poses = arm.Poses(q).reshape(-1)
        ee = list(st.ee_position) if st is not None else list(arm.Ee(q))
        s = {"t": m.utime * 1e-6, "poses": _round(poses), "q": _round(m.q), "tau": _round(m.tau, 4),
             "ee": _round(ee), "ref": _round(st.ee_reference) if st is not None else None,
             "err": float(st.ee_error) if st is not None else 0.0, "mode": int(m.mode), "flags": int(m.flags),
             "misses": int(st.deadline_misses) if st is not None else 0}
        goal = self.bus.TargetOf(st)
        if goal is not None:
            s["goal"] = _round(goal)
        return json.dumps(s, separators=(",", ":"))

    def Run(self) -> None:
        seen, next_counts = -1, 0.0
        period = 1.0 / kPushHz
        while not self.stopped:
            t0 = time.monotonic()
            version, m, st, counts = self.bus.Snapshot()
            changed = False
            if m is not None and version != seen:
                seen = version
                ev = self._state_json(m, st)
                stat = json.dumps({"scheme": st.scheme, "solver_status": st.solver_status}) if st is not None else None
                with self.cond:
                    self.state_event, self.status_event = ev, stat
                    self.state_serial += 1
                changed = True
            if t0 >= next_counts:
                next_counts = t0 + 1.0 / kCountsHz
                with self.cond:
                    self.counts_event = json.dumps(counts)
                changed = True
            if changed:
                with self.cond:
                    self.serial += 1
                    self.cond.notify_all()
            time.sleep(max(0.0, period - (time.monotonic() - t0)))


class _Server(socketserver.ThreadingMixIn, http.server.HTTPServer):
    daemon_threads = True
    # SO_REUSEADDR: a view restarted on the same port while the last one's connections are in
    # TIME_WAIT binds; a port another process listens on still fails (Linux), "port in use".
    allow_reuse_address = True


def MakeServer(host: str, port: int, page: bytes, pusher: Optional[Pusher], bus: Optional[Bus]) -> _Server:
    """The HTTP server: / the page, /events the SSE stream (live only), /counts JSON (live only).
    OSError when the address cannot be bound (a port in use)."""

    class Handler(http.server.BaseHTTPRequestHandler):
        def log_message(self, fmt, *args):  # quiet: one line per request would flood the terminal
            pass

        def _send(self, code: int, ctype: str, body: bytes) -> None:
            self.send_response(code)
            self.send_header("Content-Type", ctype)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(body)

        def do_GET(self):  # noqa: N802 - the stdlib's name
            path = self.path.split("?", 1)[0]
            if path in ("/", "/index.html"):
                self._send(200, "text/html; charset=utf-8", page)
            elif path == "/counts" and bus is not None:
                self._send(200, "application/json", json.dumps(bus.Snapshot()[3]).encode())
            elif path == "/events" and pusher is not None:
                self._events()
            else:
                self._send(404, "text/plain", b"not found\n")

        def _events(self) -> None:
            self.send_response(200)
            self.send_header("Content-Type", "text/event-stream")
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            print("view: a page connected", flush=True)  # launch.sh --view-wait waits for this line
            seen, seen_state = -1, 0
            try:
                while not pusher.stopped:
                    with pusher.cond:
                        pusher.cond.wait_for(lambda: pusher.serial != seen or pusher.stopped, timeout=1.0)
                        seen = pusher.serial
                        evs = [("counts", pusher.counts_event)]
                        if pusher.state_serial != seen_state:
                            seen_state = pusher.state_serial
                            evs += [("status", pusher.status_event), ("state", pusher.state_event)]
                    out = "".join(f"event: {k}\ndata: {v}\n\n" for k, v in evs if v is not None)
                    self.wfile.write((out or ": idle\n\n").encode())
                    self.wfile.flush()
            except (BrokenPipeError, ConnectionResetError):
                return

    return _Server((host, port), Handler)


def OpenBus(url: str, bus: Bus):
    """An LCM instance on url subscribed to the state, status and target channels. ValueError (one line)
    when LCM cannot open the URL."""
    import lcm
    try:
        lc = lcm.LCM(url)
    except Exception as e:  # noqa: BLE001 - lcm raises RuntimeError or IOError
        raise ValueError(f"--lcm-url {url}: cannot open ({e})") from None
    lc.subscribe(kStateChannel, bus.OnState)
    lc.subscribe(kStatusChannel, bus.OnStatus)
    lc.subscribe(kTargetChannel, bus.OnTarget)
    return lc


def Listen(lc, stop: threading.Event) -> None:
    """LCM's handle loop until stop is set (run in a thread)."""
    while not stop.is_set():
        lc.handle_timeout(100)
