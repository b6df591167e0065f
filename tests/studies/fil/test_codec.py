"""The frame codec of the firmware-in-the-loop link: COBS, the CRC, the kinds, and that a
corrupted byte costs exactly one frame (and the extra 0x00 before a TICK protects it)."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from omrctl.studies.fil.codec import (
    ActuatorFrame,
    CommandFrame,
    DecodeError,
    FrameReader,
    HelloFrame,
    Kind,
    SensorFrame,
    Status,
    TickFrame,
    cobs_decode,
    cobs_encode,
    decode,
    encode,
)
from omrctl.studies.fil.wire import Record, read_wire

# Cheshire and Baker's examples (as the COBS literature lists them), delimiter left off
COBS_VECTORS = [
    (b"\x00", b"\x01\x01"),
    (b"\x00\x00", b"\x01\x01\x01"),
    (b"\x00\x11\x00", b"\x01\x02\x11\x01"),
    (b"\x11\x22\x00\x33", b"\x03\x11\x22\x02\x33"),
    (b"\x11\x22\x33\x44", b"\x05\x11\x22\x33\x44"),
    (b"\x11\x00\x00\x00", b"\x02\x11\x01\x01\x01"),
    (bytes(range(1, 255)), b"\xff" + bytes(range(1, 255))),
    (bytes(range(0, 255)), b"\x01\xff" + bytes(range(1, 255))),
    (bytes(range(1, 256)), b"\xff" + bytes(range(1, 255)) + b"\x02\xff"),
]


@pytest.mark.parametrize(("raw", "coded"), COBS_VECTORS)
def test_cobs_matches_the_published_examples(raw: bytes, coded: bytes) -> None:
    assert cobs_encode(raw) == coded
    assert cobs_decode(coded) == raw


@given(st.binary(max_size=700))
def test_cobs_round_trips_and_never_emits_a_zero(data: bytes) -> None:
    coded = cobs_encode(data)
    assert 0 not in coded
    assert cobs_decode(coded) == data


def test_cobs_decode_rejects_a_code_past_the_end() -> None:
    with pytest.raises(DecodeError, match="past the frame's end"):
        cobs_decode(b"\x05\x11\x22")


def test_the_crc_is_crc32_ieee() -> None:
    """The standard check value of CRC-32/IEEE (zlib's), which the core's crc.rs computes."""
    assert zlib.crc32(b"123456789") == 0xCBF43926


def _sensor(seq: int = 7) -> SensorFrame:
    return SensorFrame(seq, (1, -2, 2**31 + 5), 0.125, (0.1, 0.2, 0.3), (0.5, 0.0, 0.0), (0.0, 0.2, 0.0), (-0.08, 0, 0))


FRAMES = [
    _sensor(),
    SensorFrame(0xFFFF, (0, 0, 0), -1.5, None, (0, 0, 0), (0, 0, 0), (0, 0, 0)),
    TickFrame(3),
    CommandFrame(4, 1),
    ActuatorFrame(9, 7, (32767, -32767, 0), 1 << Status.HOLD, 0.5, 3, 1),
    HelloFrame(0, 1, 1, 0, 2),
]


@pytest.mark.parametrize("frame", FRAMES, ids=lambda f: type(f).__name__)
def test_every_kind_round_trips(frame: object) -> None:
    wire = encode(frame)  # type: ignore[arg-type]
    assert wire.endswith(b"\x00") and 0 not in wire[:-1]
    assert decode(wire[:-1]) == frame


def test_the_layout_is_the_spec_s() -> None:
    """Header kind u8, seq u16; body sizes 65 / 0 / 1 / 18 / 4; CRC u32 LE of header|body."""
    sizes = {Kind.SENSOR: 65, Kind.TICK: 0, Kind.COMMAND: 1, Kind.ACTUATOR: 18, Kind.HELLO: 4}
    for frame in FRAMES:
        payload = cobs_decode(encode(frame)[:-1])  # type: ignore[arg-type]
        kind, seq = struct.unpack_from("<BH", payload)
        assert kind == frame.kind and seq == frame.seq  # type: ignore[union-attr]
        assert len(payload) == 3 + sizes[Kind(kind)] + 4
        assert struct.unpack("<I", payload[-4:])[0] == zlib.crc32(payload[:-4])


def test_sensor_fields_are_carried_as_i32_and_f32() -> None:
    f = _sensor()
    assert f.enc == (1, -2, -(2**31) + 5)  # a counter's low 32 bits, two's complement
    assert f.ddq_d[0] == struct.unpack("<f", struct.pack("<f", -0.08))[0] != -0.08
    payload = cobs_decode(encode(f)[:-1])
    assert struct.unpack_from("<3ifB", payload, 3) == (1, -2, -(2**31) + 5, 0.125, 1)


def test_decode_names_what_is_wrong() -> None:
    good = cobs_decode(encode(TickFrame(1))[:-1])
    bad_crc = good[:-1] + bytes([good[-1] ^ 1])
    with pytest.raises(DecodeError, match="crc"):
        decode(cobs_encode(bad_crc))
    head = struct.pack("<BH", 0x03, 1) + b"\x00"  # a TICK with a one-byte body
    with pytest.raises(DecodeError, match="TICK: body of 1 bytes"):
        decode(cobs_encode(head + struct.pack("<I", zlib.crc32(head))))
    head = struct.pack("<BH", 0x42, 1)
    with pytest.raises(DecodeError, match="unknown kind 0x42"):
        decode(cobs_encode(head + struct.pack("<I", zlib.crc32(head))))
    with pytest.raises(DecodeError, match="exceeds 96"):
        decode(cobs_encode(bytes(97)))


def _stream(n: int, extra_zero: bool = True) -> list[bytes]:
    sep = b"\x00" if extra_zero else b""
    return [encode(_sensor(k)) + sep + encode(TickFrame(k)) for k in range(n)]


def test_any_corrupted_byte_costs_exactly_one_frame() -> None:
    """Every byte of one SENSOR frame, with several masks: the reader loses that frame
    and nothing else (its TICK included)."""
    periods = _stream(6)
    sensor_len = len(encode(_sensor(3)))
    for pos in range(sensor_len - 1):
        for mask in (0x01, 0x80, 0xFF, periods[3][pos]):  # the last one makes a 0x00
            bad = bytearray(periods[3])
            bad[pos] ^= mask
            reader = FrameReader()
            got = [f for f, _ in reader.feed(b"".join(periods[:3]) + bytes(bad) + b"".join(periods[4:]))]
            assert len(got) == 2 * 6 - 1, (pos, mask)
            assert [f.seq for f in got if isinstance(f, TickFrame)] == list(range(6))
            assert 3 not in [f.seq for f in got if isinstance(f, SensorFrame)]
            assert reader.errors >= 1


def test_the_extra_zero_keeps_the_tick_when_a_delimiter_is_hit() -> None:
    """Ablation: the SENSOR frame's own delimiter corrupted. With the extra 0x00 before
    the TICK only the SENSOR frame is lost; without it the TICK goes with it."""
    for extra, ticks_left in ((True, 3), (False, 2)):
        periods = _stream(3, extra_zero=extra)
        bad = bytearray(periods[1])
        bad[len(encode(_sensor(1))) - 1] ^= 0x5A  # the delimiter
        got = [f for f, _ in FrameReader().feed(periods[0] + bytes(bad) + periods[2])]
        assert sum(isinstance(f, TickFrame) for f in got) == ticks_left, extra


def test_reader_skips_empty_frames_and_keeps_partial_ones() -> None:
    wire = encode(TickFrame(1))
    reader = FrameReader()
    assert reader.feed(b"\x00\x00" + wire[:3]) == []
    assert reader.pending == wire[:3]
    got = reader.feed(wire[3:])
    assert [f for f, _ in got] == [TickFrame(1)] and got[0][1] == wire
    assert reader.errors == 0


def test_actuator_volts_and_sanity() -> None:
    a = ActuatorFrame(0, 0, (32767, -16384, 0), 0, 0.0, 0, 0)
    assert a.volts(12.0) == (12.0, -16384 * 12.0 / 32767, 0.0)
    assert a.sane()
    assert not ActuatorFrame(0, 0, (-32768, 0, 0), 0, 0.0, 0, 0).sane()
    assert not ActuatorFrame(0, 0, (0, 0, 0), 0, float("nan"), 0, 0).sane()
    assert ActuatorFrame(0, 0, (0, 0, 0), 1 << Status.STALE, 0.0, 0, 0).has(Status.STALE)


GOLDEN = Path(__file__).resolve().parents[2] / "data" / "fil_wire_standin.bin"
"""A wire log of the firmware loop's stand-in (Case 2, 131 periods, 5 % of the SENSOR
frames corrupted, a warm reset before period 120), kept as golden vectors of the
firmware's own encoder."""


def test_the_firmware_s_bytes_decode_and_re_encode_bit_for_bit() -> None:
    records = read_wire(GOLDEN)
    assert [r for r, _ in records].count(Record.RESET) == 1
    back = b"".join(d for r, d in records if r is Record.FROM_FIRMWARE)
    reader = FrameReader()
    frames = reader.feed(back)
    assert reader.errors == 0 and reader.pending == b""
    assert b"".join(raw for _, raw in frames) == back
    assert all(encode(f) == raw for f, raw in frames)
    hellos = [(i, f.boot, f.version, f.case) for i, (f, _) in enumerate(frames) if isinstance(f, HelloFrame)]
    assert hellos == [(0, 0, 1, 2), (121, 1, 1, 2)]
    acts = [f for f, _ in frames if isinstance(f, ActuatorFrame)]
    assert len(acts) == 131 and all(a.sane() for a in acts)
    assert [a.has(Status.WARM) for a in acts] == [False] * 120 + [True] * 11
    assert acts[120].has(Status.EST_REJECT)  # a warm boot re-anchors on its first frame
    # the host's corrupted frames are the firmware's frame errors
    sent = FrameReader()
    mine = sent.feed(b"".join(d for r, d in records if r is Record.TO_FIRMWARE))
    assert sent.errors == acts[119].frame_errors > 0
    assert sum(isinstance(f, TickFrame) for f, _ in mine) == 131
    assert sum(isinstance(f, SensorFrame) for f, _ in mine) == 131 - sent.errors
