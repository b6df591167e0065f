"""The SENSOR_TRAJ kind of the firmware-in-the-loop link: the reference as a trajectory
choice with its start (the firmware computes Section 4's circle), its vector (the same
bytes the loop crate's Rust test holds), its refusals, that a corrupted byte costs exactly
that frame, and that the driver sends it for the default circle only."""

from __future__ import annotations

import struct
import zlib

import pytest

from omrctl.studies.fil.codec import (
    TRAJ_CIRCLE,
    DecodeError,
    FrameReader,
    Kind,
    SensorFrame,
    SensorTrajFrame,
    TickFrame,
    cobs_decode,
    cobs_encode,
    decode,
    encode,
)
from omrctl.studies.fil.loopback import _explicit

# firmware/fil/src/wire.rs, SENSOR_TRAJ_VECTOR: seq 0x0102, enc (7, -8, 9), gyro 0.5,
# fix (1, 2, -3), the circle, k = 1234
VECTOR = "0502020107010106f8ffffff090101010101033f010103803f01010240010640c001d2040105b84a8f9000"


def _traj(seq: int = 0x0102, k: int = 1234) -> SensorTrajFrame:
    return SensorTrajFrame(seq, (7, -8, 9), 0.5, (1.0, 2.0, -3.0), TRAJ_CIRCLE, k)


def test_the_vector_is_the_firmware_s() -> None:
    assert encode(_traj()).hex() == VECTOR
    assert decode(bytes.fromhex(VECTOR)[:-1]) == _traj()


def test_the_layout_is_34_body_bytes_31_fewer_than_sensor_22_without_a_fix() -> None:
    payload = cobs_decode(encode(_traj())[:-1])
    assert payload[0] == Kind.SENSOR_TRAJ == 0x02
    assert len(payload) == 3 + 34 + 4
    assert struct.unpack_from("<3ifB3fBI", payload, 3) == (7, -8, 9, 0.5, 1, 1.0, 2.0, -3.0, 1, 1234)
    explicit = SensorFrame(1, (7, -8, 9), 0.5, None, (0.5, 0, 0), (0, 0.2, 0), (-0.08, 0, 0))
    assert len(cobs_decode(encode(explicit)[:-1])) - len(payload) == 31
    none = SensorTrajFrame(1, (0, 0, 0), 0.0, None, TRAJ_CIRCLE, 7)
    assert decode(encode(none)[:-1]) == none
    payload = cobs_decode(encode(none)[:-1])
    assert len(payload) == 3 + 22 + 4
    assert struct.unpack_from("<3ifBBI", payload, 3) == (0, 0, 0, 0.0, 0, 1, 7)


def _recrc(head: bytes) -> bytes:
    return cobs_encode(head + struct.pack("<I", zlib.crc32(head)))


def test_unknown_choices_and_fix_flags_are_refused_by_name() -> None:
    body = _traj().body()
    head = struct.pack("<BH", Kind.SENSOR_TRAJ, 1)
    for t in (0, 2, 255):
        with pytest.raises(DecodeError, match=f"unknown trajectory choice traj={t}"):
            decode(_recrc(head + body[:29] + bytes([t]) + body[30:]))
    for flag in (0, 2):
        with pytest.raises(DecodeError, match=f"fix_valid must be 1 in a body of 34 bytes, got {flag}"):
            decode(_recrc(head + body[:16] + bytes([flag]) + body[17:]))
    short = SensorTrajFrame(1, (0, 0, 0), 0.0, None, TRAJ_CIRCLE, 7).body()
    with pytest.raises(DecodeError, match="fix_valid must be 0 in a body of 22 bytes, got 1"):
        decode(_recrc(head + short[:16] + b"\x01" + short[17:]))
    with pytest.raises(DecodeError, match="SENSOR_TRAJ: body of 33 bytes, expected 22 or 34"):
        decode(_recrc(head + body[:-1]))
    with pytest.raises(ValueError, match="k must be a u32"):
        SensorTrajFrame(1, (0, 0, 0), 0.0, None, TRAJ_CIRCLE, -1)


@pytest.mark.parametrize("fix", [(1.0, 2.0, -3.0), None])
def test_any_corrupted_byte_costs_exactly_one_frame(fix: tuple[float, float, float] | None) -> None:
    def traj(k: int) -> SensorTrajFrame:
        return SensorTrajFrame(k, (7, -8, 9), 0.5, fix, TRAJ_CIRCLE, k)

    periods = [encode(traj(k)) + b"\x00" + encode(TickFrame(k)) for k in range(5)]
    n = len(encode(traj(2)))
    for pos in range(n):  # the delimiter included: the extra 0x00 keeps the TICK
        for mask in {0x01, 0x80, 0xFF, periods[2][pos]} - {0}:  # the byte's own value makes a 0x00
            bad = bytearray(periods[2])
            bad[pos] ^= mask
            reader = FrameReader()
            got = [f for f, _ in reader.feed(b"".join(periods[:2]) + bytes(bad) + b"".join(periods[3:]))]
            assert [f.seq for f in got if isinstance(f, TickFrame)] == list(range(5)), (pos, mask)
            assert [f.k for f in got if isinstance(f, SensorTrajFrame)] == [0, 1, 3, 4], (pos, mask)
            assert reader.errors >= 1


def test_the_loopback_reads_it_as_the_circle() -> None:
    s = _explicit(_traj(k=2500))
    want = SensorFrame(
        0, (0, 0, 0), 0.0, None, (0.5 * 0.5403023058681398, 0.5 * 0.8414709848078965, 0.0), (0, 0, 0), (0, 0, 0)
    )
    assert s.q_d == want.q_d and s.enc == (7, -8, 9) and s.fix == (1.0, 2.0, -3.0)
