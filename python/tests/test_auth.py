"""lvictl.sign / verify / auth_check: the C++ suite's known answer (tests/lcm/wire_auth_test.cc,
from CPython's hashlib), hashlib itself as a second oracle, and the failure reasons."""
import hashlib
import os

import pytest

import lvictl

KEY = bytes(range(32))
BODY = bytes((i * 7 + 3) % 256 for i in range(100))
KNOWN = "9458579717329024e47b6cb26c80415e1cae073faf5562fef8f2d543f7ca33d3"


def test_known_answer():
    signed = lvictl.sign("PUMA560_COMMAND", BODY + bytes(32), KEY)
    assert signed[:100] == BODY
    assert signed[100:].hex() == KNOWN
    assert lvictl.verify("PUMA560_COMMAND", signed, KEY)
    assert lvictl.auth_check("PUMA560_COMMAND", signed, KEY) == "ok"


def test_matches_hashlib_on_other_inputs():
    for n in (8, 57, 300):
        body = os.urandom(n)
        key = os.urandom(32)
        mac = hashlib.blake2b(b"LVI_STATE\x00" + body, key=key, digest_size=32).digest()
        assert lvictl.sign("LVI_STATE", body + bytes(32), key)[n:] == mac



def test_alternating_keys_each_get_their_own_mac():
    """The Authenticators are kept per key (at most 8): many keys in turn, more than are kept,
    and back again; every MAC is hashlib's under the key of that call, and verify accepts it
    under that key only."""
    keys = [bytes([k]) * 32 for k in range(12)]
    for key in keys + keys[::-1] + keys[::3]:
        mac = hashlib.blake2b(b"LVI_STATE\x00" + BODY, key=key, digest_size=32).digest()
        signed = lvictl.sign("LVI_STATE", BODY + bytes(32), key)
        assert signed[100:] == mac
        assert lvictl.verify("LVI_STATE", signed, key)
        assert not lvictl.verify("LVI_STATE", signed, keys[(keys.index(key) + 1) % len(keys)])

def test_failures_are_named(tmp_path):
    signed = lvictl.sign("LVI_STATE", BODY + bytes(32), KEY)
    assert lvictl.auth_check("LVI_COMMAND", signed, KEY) == "bad_mac"  # bound to the channel
    other = bytes([KEY[0] ^ 1]) + KEY[1:]
    assert not lvictl.verify("LVI_STATE", signed, other)
    assert lvictl.auth_check("LVI_STATE", BODY + bytes(32), KEY) == "unsigned"
    assert lvictl.auth_check("LVI_STATE", b"short", KEY) == "too_short"
    for bit in range(0, 8 * len(signed), 97):
        b = bytearray(signed)
        b[bit // 8] ^= 1 << (bit % 8)
        assert lvictl.auth_check("LVI_STATE", bytes(b), KEY) == "bad_mac"


def test_bad_keys(tmp_path):
    with pytest.raises(ValueError, match="key: expected 32 bytes, got 31"):
        lvictl.sign("LVI_STATE", BODY + bytes(32), KEY[:31])
    with pytest.raises(FileNotFoundError):
        lvictl.verify("LVI_STATE", BODY, tmp_path / "none")
    loose = tmp_path / "loose"
    loose.write_bytes(KEY)
    loose.chmod(0o644)
    with pytest.raises(ValueError, match="loose"):  # group/other may read it: refused, as the CLIs do
        lvictl.verify("LVI_STATE", BODY, loose)
    with pytest.raises(ValueError, match="at least 40 bytes"):
        lvictl.sign("LVI_STATE", b"abc", KEY)
