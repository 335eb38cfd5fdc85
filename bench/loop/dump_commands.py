#!/usr/bin/env python3
"""Prints every joint_command_t in an LCM event log as one line: utime seq state_seq and the
torques as exact hex doubles (float.hex), so two runs can be compared bit for bit with diff.
The wall-clock, session and MAC fields are left out (they differ by design between runs), and so
are hellos (seq -1: joint_command_t.FLAG_HELLO, the controller's challenge; docs/SECURITY.md).
Reads the log with the lvictl package (lcm's EventLog, lcm-gen's types; docs/PYTHON.md).

Usage: bench/loop/dump_commands.py events.lcmlog [CHANNEL]   (default LVI_COMMAND)
"""
import os
import sys

import lvictl


def main():
    if len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help"):
        print(__doc__)
        return 0 if len(sys.argv) >= 2 else 2
    channel = sys.argv[2] if len(sys.argv) > 2 else "LVI_COMMAND"
    path = sys.argv[1]
    run = lvictl.Run({}, {}, os.path.dirname(os.path.abspath(path)))
    run.event_log = path
    for ev in run.events():
        c = ev.message
        if ev.channel != channel or type(c).__name__ != "joint_command_t":
            continue
        if c.seq < 0:
            continue  # a hello, not a command
        print(c.utime, c.seq, c.state_seq, " ".join(float.hex(t) for t in c.tau))
    return 0


if __name__ == "__main__":
    sys.exit(main())
