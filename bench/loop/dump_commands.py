#!/usr/bin/env python3
"""Prints every joint_command_t in an LCM event log as one line: utime seq state_seq and the
torques as exact hex doubles (float.hex), so two runs can be compared bit for bit with diff.
The wall-clock, session and MAC fields are left out (they differ by design between runs), and so
are hellos (seq -1: joint_command_t.FLAG_HELLO, the controller's challenge; docs/SECURITY.md).

Usage: bench/loop/dump_commands.py events.lcmlog [CHANNEL]   (default LVI_COMMAND)
"""
import struct
import sys


def events(path):
    with open(path, "rb") as f:
        data = f.read()
    off = 0
    while off + 28 <= len(data):
        sync, _num, _ts, clen, dlen = struct.unpack_from(">IqqII", data, off)
        if sync != 0xEDA1DA01:
            raise SystemExit("dump_commands.py: bad sync word at byte %d" % off)
        off += 28
        channel = data[off:off + clen].decode()
        off += clen
        yield channel, data[off:off + dlen]
        off += dlen


def main():
    if len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help"):
        print(__doc__)
        return 0 if len(sys.argv) >= 2 else 2
    channel = sys.argv[2] if len(sys.argv) > 2 else "LVI_COMMAND"
    for ch, msg in events(sys.argv[1]):
        if ch != channel:
            continue
        utime, seq, state_seq, _sess, _wall, _psess, n = struct.unpack_from(">qqqqqqi", msg, 8)
        if seq < 0:
            continue  # a hello, not a command
        tau = struct.unpack_from(">%dd" % n, msg, 8 + 52)
        print(utime, seq, state_seq, " ".join(float.hex(t) for t in tau))
    return 0


if __name__ == "__main__":
    sys.exit(main())
