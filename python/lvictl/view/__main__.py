"""python -m lvictl.view (tools/view.sh): the live view, a replay, or a saved page (docs/VIEWER.md).
Bad input (a missing or bad key, an unknown URDF frame, a run directory without logs, a port in
use, a bad option): one line on stderr, exit status 2."""
from __future__ import annotations

import argparse
import sys

from . import kDefaultHost, kDefaultPort, kDefaultFps, live, replay, save_html

kUsage = """\
tools/view.sh [--lcm-url U] [--key-file K | --insecure] [--port 8080] [--host 127.0.0.1] [--scenario S]
tools/view.sh --replay RUNDIR [--port 8080] [--host H] [--scenario S] [--fps F] [--key-file K]
tools/view.sh --replay RUNDIR --html OUT.html [--scenario S] [--fps F] [--key-file K]"""

kDescription = """\
See the arm in a browser (docs/VIEWER.md). Live (the default): listens on the bus, verifies every
message with --key-file, and serves the page at http://HOST:PORT/ (the arm, the reference path and
end-effector trace, the obstacle, joints coloured by closeness to their limits, plots of the
EE error and the torques, the run's state). --replay RUNDIR serves a recorded run (lvi_sim or
launch.sh --out directory; play, pause, time slider); with --html OUT it writes that page to OUT
instead: one file that opens from disk with no server. Exit status 0, or 2 on bad input."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse prints the usage too)
        sys.stderr.write(f"view: {message} (see --help)\n")
        raise SystemExit(2)


def _port(text: str) -> int:
    try:
        p = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number 0..65535, got '{text}'") from None
    if not 0 <= p <= 65535:
        raise argparse.ArgumentTypeError(f"expected a port number 0..65535, got '{text}'")
    return p


def _fps(text: str) -> float:
    try:
        f = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected frames per second, got '{text}'") from None
    if not 0 < f <= 1000:
        raise argparse.ArgumentTypeError(f"expected 0 < fps <= 1000, got '{text}'")
    return f


def Parser() -> argparse.ArgumentParser:
    p = _Parser(prog="view.sh", usage=kUsage, description=kDescription,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--lcm-url", help="LCM URL (default: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0)")
    p.add_argument("--key-file", help="message-authentication key (32 bytes, mode 0600), as the run's processes")
    p.add_argument("--insecure", action="store_true", help="live: a bus without keys (nothing verified; warns)")
    p.add_argument("--port", type=_port, default=kDefaultPort, help=f"HTTP port (default {kDefaultPort}; 0: any free)")
    p.add_argument("--host", default=kDefaultHost, help=f"address to bind (default {kDefaultHost}: this host only)")
    p.add_argument("--scenario", help="scenario TOML or shipped name (live default: paper; replay: the run's)")
    p.add_argument("--replay", metavar="RUNDIR", help="a recorded run directory (ticks.csv, events.lcmlog)")
    p.add_argument("--html", metavar="OUT", help="with --replay: write the run's page to OUT and exit")
    p.add_argument("--fps", type=_fps, default=kDefaultFps,
                   help=f"replay/--html: frames per second of run time kept (default {kDefaultFps:g})")
    return p


def main(argv=None) -> int:
    a = Parser().parse_args(argv)
    try:
        if a.html and not a.replay:
            raise ValueError("--html needs --replay RUNDIR (the run to write)")
        if a.replay and a.insecure:
            raise ValueError("--insecure is for the live view only")
        if a.html:
            size = save_html(a.replay, a.html, a.scenario, a.fps, a.key_file)
            print(f"view: wrote {a.html} ({size / 1e6:.2f} MB)")
        elif a.replay:
            replay(a.replay, a.port, a.host, a.scenario, a.fps, a.key_file)
        else:
            if a.insecure:
                print("view: WARNING: --insecure: messages are not verified", file=sys.stderr)
            live(a.scenario or "paper", a.lcm_url, a.key_file, a.insecure, a.port, a.host)
    except (ValueError, OSError, KeyError, RuntimeError) as e:
        msg = " ".join(str(e).split()) or type(e).__name__
        if isinstance(e, OSError) and e.errno == 98:
            msg = f"port {a.port} on {a.host} is in use"
        sys.stderr.write(f"view: {msg}\n")
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
