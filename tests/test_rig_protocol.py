"""The rig protocol (framing, CRC-8, grammar), the servo law and the precession programs.

Independent truths: the CRC-8/SMBUS standard check value, hand-worked lines, the closed-form
programs of thesis section 9.2.2 (6.43 rad/s for 0.8 s; 0.4 s / 2 s / 0.4 s), and the firmware's
integer profile against the exact one.
"""
from __future__ import annotations

import numpy as np
import pytest

from mfmlab.rig import programs
from mfmlab.rig.emulator import program_mrad, pulse_us_for
from mfmlab.rig.protocol import (ErrorCode, ProtocolError, crc8, encode_reply, encode_request, frame,
                                 parse_reply, parse_request)


def test_crc8_standard_check_value():
    """CRC-8/SMBUS (poly 0x07, init 0): check value of '123456789' is 0xF4; empty input gives 0."""
    assert crc8(b"123456789") == 0xF4
    assert crc8(b"") == 0
    assert crc8("PING 1") == crc8(b"PING 1")


def test_crc8_detects_every_single_byte_change_and_swap():
    """A CRC-8 detects every burst of <= 8 bits, so every one-byte substitution of a request is
    caught; adjacent swaps of distinct bytes are caught too for these lines (XOR would miss them)."""
    for payload in [b"PING 17", b"SERVO 3 -1350", b"RUN 65535 2"]:
        c = crc8(payload)
        for i in range(len(payload)):
            for v in range(256):
                if v != payload[i]:
                    assert crc8(payload[:i] + bytes([v]) + payload[i + 1:]) != c
            if i + 1 < len(payload) and payload[i] != payload[i + 1]:
                swapped = payload[:i] + payload[i + 1:i + 2] + payload[i:i + 1] + payload[i + 2:]
                assert crc8(swapped) != c


def test_request_roundtrip_and_grammar():
    """encode_request -> parse_request is the identity; the wire form is 'CMD SEQ ARGS*HH\\n'."""
    raw = encode_request("SERVO", 42, -1350)
    assert raw == b"SERVO 42 -1350*%02X\n" % crc8(b"SERVO 42 -1350")
    req = parse_request(raw)
    assert (req.command, req.seq, req.args) == ("SERVO", 42, (-1350,))
    assert parse_request(raw[:-1] + b"\r\n").seq == 42       # a CR before the LF is allowed
    assert parse_request(encode_request("PING", 0)).command == "PING"


@pytest.mark.parametrize("line, code", [
    (b"PING 1*00", ErrorCode.CHECKSUM),                 # wrong checksum
    (b"PING 1", ErrorCode.CHECKSUM),                    # no checksum
    (b"PING 1* F", ErrorCode.CHECKSUM),                 # not two hex digits
    (b"P" * 65, ErrorCode.TOOLONG),
    (b"PING 1\x80*00", ErrorCode.CHARSET),
    (b"PING\t1*00", ErrorCode.CHARSET),
    (frame("PING")[:-1], ErrorCode.SYNTAX),             # no sequence number
    (frame("PING  1")[:-1], ErrorCode.SYNTAX),          # empty field
    (frame("PING 65536")[:-1], ErrorCode.SYNTAX),       # seq out of range
    (frame("PING -1")[:-1], ErrorCode.SYNTAX),
    (frame("PING 1 2")[:-1], ErrorCode.SYNTAX),         # PING takes no argument
    (frame("RUN 1")[:-1], ErrorCode.SYNTAX),            # RUN needs one
    (frame("RUN 1 x")[:-1], ErrorCode.SYNTAX),
    (frame("JUMP 1")[:-1], ErrorCode.UNKNOWN),
    (frame("ping 1")[:-1], ErrorCode.UNKNOWN),          # commands are upper case
    (frame("RUN 1 3")[:-1], ErrorCode.RANGE),
    (frame("SERVO 1 2701")[:-1], ErrorCode.RANGE),
])
def test_bad_requests_have_their_error_code(line, code):
    """Each malformed line maps to one ErrorCode (the firmware answers the same; see the conformance suite)."""
    with pytest.raises(ProtocolError) as e:
        parse_request(line)
    assert e.value.code == code


def test_request_limits_are_enforced_on_the_host():
    """The host refuses to build a request the rig would reject: bad command, arity, seq, length."""
    for args in [("JUMP", 1), ("RUN", 1), ("PING", 70000), ("PING", -1)]:
        with pytest.raises(ValueError):
            encode_request(*args)
    assert len(encode_request("SERVO", 65535, -2700)) - 1 <= 64


def test_reply_parsing():
    """OK/ERR replies: seq, words, key=value fields, error code; '-' seq; garbage raises."""
    r = parse_reply(encode_reply(True, 7, "ST=RUN2", "A=-1286", "P=1262"))
    assert r.ok and r.seq == 7 and r.fields == {"ST": "RUN2", "A": "-1286", "P": "1262"}
    e = parse_reply(encode_reply(False, None, "1", "bad", "checksum"))
    assert (e.ok, e.seq, e.code, e.text) == (False, None, ErrorCode.CHECKSUM, "bad checksum")
    for bad in [b"OK 7 PONG*00\n", b"HELLO 7*%02X\n" % crc8(b"HELLO 7"), b"ERR 7 x*%02X\n" % crc8(b"ERR 7 x")]:
        with pytest.raises(ProtocolError):
            parse_reply(bad)


def test_pulse_width_law():
    """1000 / 1500 / 2000 us at -2.7 / 0 / +2.7 rad, linear; the inverse recovers the angle;
    the firmware's integer rounding is within 0.5 us of the exact law."""
    assert programs.pulse_width_us(-2.7) == pytest.approx(1000.0)
    assert programs.pulse_width_us(0.0) == pytest.approx(1500.0)
    assert programs.pulse_width_us(2.7) == pytest.approx(2000.0)
    a = np.linspace(-2.7, 2.7, 541)
    assert np.allclose(programs.angle_from_pulse(programs.pulse_width_us(a)), a)
    mrad = np.arange(-2700, 2701)
    fw = np.array([pulse_us_for(int(m)) for m in mrad])
    assert np.max(np.abs(fw - programs.pulse_width_us(mrad / 1000))) <= 0.5
    with pytest.raises(ValueError, match="servo range"):
        programs.pulse_width_us(2.8)


def test_programs_match_thesis_timing():
    """Program 1: 6.43 rad/s for 0.8 s (5.144 rad swept, 2.87 rad/s at the gimbal, thesis 9.2.2);
    program 2: 0.4 s sweeps separated by 2 s waits, period 4.8 s; the angle is the integral of the rate."""
    assert programs.GEAR_RATIO * programs.SERVO_RATE == pytest.approx(2.87)
    assert programs.program_angle(1, 1.3) - programs.program_angle(1, 0.5) == pytest.approx(6.43 * 0.8)
    assert programs.program_angle(1, 0.0) == pytest.approx(-2.572)
    assert programs.program_angle(2, 2.4) - programs.program_angle(2, 2.0) == pytest.approx(6.43 * 0.4)
    assert programs.program_angle(2, 4.4) == pytest.approx(programs.program_angle(2, 2.4))
    assert programs.program_angle(2, 4.8) == pytest.approx(programs.program_angle(2, 0.0))
    assert programs.program_angle(2, 7.3) == pytest.approx(programs.program_angle(2, 2.5))
    t = np.linspace(0, 9.6, 96001)
    for p in (1, 2):
        integral = programs.program_angle(p, 0.0) + np.concatenate(
            [[0], np.cumsum(0.5 * (programs.program_rate(p, t[1:]) + programs.program_rate(p, t[:-1])) * np.diff(t))])
        assert np.max(np.abs(integral - programs.program_angle(p, t))) < 2e-3
    with pytest.raises(ValueError, match="programs 1 and 2"):
        programs.program_angle(3, 0.0)


def test_firmware_integer_profile_tracks_the_exact_one():
    """The firmware's per-frame integer profile (mrad) is within 1 mrad of the exact program at
    every 20 ms frame over two program-2 periods and the whole of program 1."""
    for p, t_end in ((1, 2000), (2, 9600)):
        ms = np.arange(0, t_end + 1, 20)
        fw = np.array([program_mrad(p, int(m)) for m in ms]) / 1000
        assert np.max(np.abs(fw - programs.program_angle(p, ms / 1000))) <= 1e-3
