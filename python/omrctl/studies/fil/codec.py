"""The frames of the firmware-in-the-loop link (docs/firmware.md, "The link"): COBS
delimiting, the CRC-32 and the six kinds.

A frame on the wire is ``COBS(payload) 0x00``; ``payload = header | body | crc`` with the
header ``kind u8, seq u16`` and ``crc = CRC-32/IEEE(header | body)`` (zlib's), all little
endian.  :func:`encode` builds one, :class:`FrameReader` splits a byte stream into frames
and drops (and counts) every chunk that is not one valid frame, so one corrupted byte
costs at most the frame it lands in.
"""

from __future__ import annotations

import math
import struct
import zlib
from dataclasses import dataclass
from enum import IntEnum
from typing import Final

__all__ = [
    "COBS_OVERHEAD",
    "DUTY_FULL",
    "LINK_VERSION",
    "MAX_PAYLOAD",
    "ActuatorFrame",
    "CommandFrame",
    "DecodeError",
    "Frame",
    "FrameReader",
    "HelloFrame",
    "Kind",
    "SensorFrame",
    "SensorTrajFrame",
    "Status",
    "TickFrame",
    "cobs_decode",
    "cobs_encode",
    "decode",
    "encode",
]

MAX_PAYLOAD: Final = 96
"""Largest payload (header, body and CRC) a receiver accepts [bytes]."""

COBS_OVERHEAD: Final = 1
"""COBS adds one byte per started 254 bytes: one for every payload of this link."""

DUTY_FULL: Final = 32767
"""A duty of +-1 in Q15: ``u_i = duty_i * u_max / DUTY_FULL`` volts."""

LINK_VERSION: Final = 2
"""The link version a HELLO reports: 2 since SENSOR_TRAJ (a version-1 firmware drops it)."""

TRAJ_CIRCLE: Final = 1
"""SENSOR_TRAJ choice: Section 4's circle ``Circle()`` (``0.5 [cos 0.4t, sin 0.4t, 0]``),
computed on board in f32 at ``t = k / 1000``."""

OP_FORGET_SNAPSHOT: Final = 1
"""COMMAND op: forget the kept snapshot, so the next reset is a cold start."""


class Kind(IntEnum):
    """The frame kinds: 0x0_ host -> firmware, 0x8_ firmware -> host."""

    SENSOR = 0x01
    SENSOR_TRAJ = 0x02
    TICK = 0x03
    COMMAND = 0x04
    ACTUATOR = 0x81
    HELLO = 0x82


class Status(IntEnum):
    """Bit numbers of the ACTUATOR frame's status word."""

    HOLD = 0
    RAMP = 1
    TRACTION_LIMITED = 2
    EST_REJECT = 3
    CTL_REJECT = 4
    WARM = 5
    STALE = 6


class DecodeError(ValueError):
    """A chunk of the stream that is not one valid frame (the message says why)."""


_HEADER = struct.Struct("<BH")
_CRC = struct.Struct("<I")
_SENSOR = struct.Struct("<3if B3f 3f3f3f")
_SENSOR_TRAJ = struct.Struct("<3if B3f BI")
_SENSOR_TRAJ_NO_FIX = struct.Struct("<3if B BI")
_ACTUATOR = struct.Struct("<H3hHfHH")
_HELLO = struct.Struct("<BBBB")
_COMMAND = struct.Struct("<B")


def _f32(x: float) -> float:
    """x rounded to the nearest f32 (what the frame carries)."""
    return float(struct.unpack("<f", struct.pack("<f", x))[0])


def _vec3(v: tuple[float, float, float]) -> tuple[float, float, float]:
    return (_f32(v[0]), _f32(v[1]), _f32(v[2]))


def _i32(c: int) -> int:
    """A counter (any integer) as the two's-complement i32 of its low 32 bits."""
    c &= 0xFFFF_FFFF
    return c - (1 << 32) if c >= 1 << 31 else c


@dataclass(frozen=True)
class SensorFrame:
    """0x01 SENSOR: the raw sensors and the reference of one period.

    ``enc`` are the cumulative encoder counters (kept as i32, wrapping), ``gyro`` the yaw
    rate [rad/s], ``fix`` a pose fix (x, y, theta) or None, and ``q_d, dq_d, ddq_d`` the
    reference xi_d, xi_d_dot, xi_d_ddot at this period's time (13).  Floats are stored as
    the f32 the frame carries."""

    seq: int
    enc: tuple[int, int, int]
    gyro: float
    fix: tuple[float, float, float] | None
    q_d: tuple[float, float, float]
    dq_d: tuple[float, float, float]
    ddq_d: tuple[float, float, float]

    kind = Kind.SENSOR

    def __post_init__(self) -> None:
        object.__setattr__(self, "enc", (_i32(self.enc[0]), _i32(self.enc[1]), _i32(self.enc[2])))
        object.__setattr__(self, "gyro", _f32(self.gyro))
        if self.fix is not None:
            object.__setattr__(self, "fix", _vec3(self.fix))
        for name in ("q_d", "dq_d", "ddq_d"):
            object.__setattr__(self, name, _vec3(getattr(self, name)))

    def body(self) -> bytes:
        fix = self.fix if self.fix is not None else (0.0, 0.0, 0.0)
        return _SENSOR.pack(*self.enc, self.gyro, int(self.fix is not None), *fix, *self.q_d, *self.dq_d, *self.ddq_d)

    @classmethod
    def parse(cls, seq: int, body: bytes) -> SensorFrame:
        v = _SENSOR.unpack(body)
        if v[4] not in (0, 1):
            raise DecodeError(f"SENSOR: fix_valid must be 0 or 1, got {v[4]}")
        fix = (v[5], v[6], v[7]) if v[4] == 1 else None
        return cls(
            seq, (v[0], v[1], v[2]), v[3], fix, (v[8], v[9], v[10]), (v[11], v[12], v[13]), (v[14], v[15], v[16])
        )


@dataclass(frozen=True)
class SensorTrajFrame:
    """0x02 SENSOR_TRAJ: the raw sensors of one period and a trajectory choice ``traj``
    (:data:`TRAJ_CIRCLE`) with ``k``, the periods since its start; the firmware computes
    the reference at ``t = k`` ms itself, so the frame is 31 bytes shorter than SENSOR's,
    and 12 more without a fix (the fix's bytes are there exactly when ``fix_valid`` is 1)."""

    seq: int
    enc: tuple[int, int, int]
    gyro: float
    fix: tuple[float, float, float] | None
    traj: int
    k: int

    kind = Kind.SENSOR_TRAJ

    def __post_init__(self) -> None:
        object.__setattr__(self, "enc", (_i32(self.enc[0]), _i32(self.enc[1]), _i32(self.enc[2])))
        object.__setattr__(self, "gyro", _f32(self.gyro))
        if self.fix is not None:
            object.__setattr__(self, "fix", _vec3(self.fix))
        if not 0 <= self.k <= 0xFFFF_FFFF:
            raise ValueError(f"SENSOR_TRAJ: k must be a u32, got {self.k}")

    def body(self) -> bytes:
        if self.fix is None:
            return _SENSOR_TRAJ_NO_FIX.pack(*self.enc, self.gyro, 0, self.traj, self.k)
        return _SENSOR_TRAJ.pack(*self.enc, self.gyro, 1, *self.fix, self.traj, self.k)

    @classmethod
    def parse(cls, seq: int, body: bytes) -> SensorTrajFrame:
        with_fix = len(body) == _SENSOR_TRAJ.size
        v = (_SENSOR_TRAJ if with_fix else _SENSOR_TRAJ_NO_FIX).unpack(body)
        if v[4] != int(with_fix):
            raise DecodeError(
                f"SENSOR_TRAJ: fix_valid must be {int(with_fix)} in a body of {len(body)} bytes, got {v[4]}"
            )
        fix = (v[5], v[6], v[7]) if with_fix else None
        traj, k = v[-2], v[-1]
        if traj != TRAJ_CIRCLE:
            raise DecodeError(f"SENSOR_TRAJ: unknown trajectory choice traj={traj}")
        return cls(seq, (v[0], v[1], v[2]), v[3], fix, traj, k)


@dataclass(frozen=True)
class TickFrame:
    """0x03 TICK: one control period in lockstep mode (empty body)."""

    seq: int
    kind = Kind.TICK

    def body(self) -> bytes:
        return b""

    @classmethod
    def parse(cls, seq: int, body: bytes) -> TickFrame:
        return cls(seq)


@dataclass(frozen=True)
class CommandFrame:
    """0x04 COMMAND: ``op`` 1 = forget the kept snapshot (the next reset starts cold)."""

    seq: int
    op: int = OP_FORGET_SNAPSHOT
    kind = Kind.COMMAND

    def body(self) -> bytes:
        return _COMMAND.pack(self.op)

    @classmethod
    def parse(cls, seq: int, body: bytes) -> CommandFrame:
        return cls(seq, _COMMAND.unpack(body)[0])


@dataclass(frozen=True)
class ActuatorFrame:
    """0x81 ACTUATOR, one per period: the PWM duties in Q15 and the diagnostics.

    ``seq_echo`` is the seq of the last valid SENSOR frame used, ``duty`` the Q15 duties
    (``u_i = duty_i u_max / 32767`` V), ``status`` the :class:`Status` bits, ``xi_ratio``
    ``max_i |xi_i| / rho_i`` of the step (0 when held), ``frame_errors`` and ``wd_trips``
    cumulative counters."""

    seq: int
    seq_echo: int
    duty: tuple[int, int, int]
    status: int
    xi_ratio: float
    frame_errors: int
    wd_trips: int
    kind = Kind.ACTUATOR

    def body(self) -> bytes:
        return _ACTUATOR.pack(self.seq_echo, *self.duty, self.status, self.xi_ratio, self.frame_errors, self.wd_trips)

    @classmethod
    def parse(cls, seq: int, body: bytes) -> ActuatorFrame:
        v = _ACTUATOR.unpack(body)
        return cls(seq, v[0], (v[1], v[2], v[3]), v[4], v[5], v[6], v[7])

    def has(self, bit: Status) -> bool:
        """Whether status bit ``bit`` is set."""
        return bool(self.status >> int(bit) & 1)

    def volts(self, u_max: float) -> tuple[float, float, float]:
        """The wheel voltages the duties stand for: ``duty_i u_max / 32767`` [V]."""
        d = self.duty
        return (d[0] * u_max / DUTY_FULL, d[1] * u_max / DUTY_FULL, d[2] * u_max / DUTY_FULL)

    def sane(self) -> bool:
        """Duties within +-32767 and a finite, non-negative ``xi_ratio``."""
        return (
            all(-DUTY_FULL <= d <= DUTY_FULL for d in self.duty)
            and math.isfinite(self.xi_ratio)
            and (self.xi_ratio >= 0.0)
        )


@dataclass(frozen=True)
class HelloFrame:
    """0x82 HELLO, once after every boot: ``boot`` 0 cold / 1 warm, ``version`` :data:`LINK_VERSION`,
    ``impl`` 0 Rust / 1 C, ``case`` the paper case whose recommended preset it runs."""

    seq: int
    boot: int
    version: int
    impl: int
    case: int
    kind = Kind.HELLO

    def body(self) -> bytes:
        return _HELLO.pack(self.boot, self.version, self.impl, self.case)

    @classmethod
    def parse(cls, seq: int, body: bytes) -> HelloFrame:
        v = _HELLO.unpack(body)
        return cls(seq, v[0], v[1], v[2], v[3])


Frame = SensorFrame | SensorTrajFrame | TickFrame | CommandFrame | ActuatorFrame | HelloFrame

_PARSERS: dict[int, tuple[tuple[int, ...], type[Frame]]] = {
    Kind.SENSOR: ((_SENSOR.size,), SensorFrame),
    Kind.SENSOR_TRAJ: ((_SENSOR_TRAJ_NO_FIX.size, _SENSOR_TRAJ.size), SensorTrajFrame),
    Kind.TICK: ((0,), TickFrame),
    Kind.COMMAND: ((_COMMAND.size,), CommandFrame),
    Kind.ACTUATOR: ((_ACTUATOR.size,), ActuatorFrame),
    Kind.HELLO: ((_HELLO.size,), HelloFrame),
}


def cobs_encode(data: bytes) -> bytes:
    """Consistent overhead byte stuffing (Cheshire and Baker's canonical form): ``data``
    without any 0x00 (the delimiter is not included)."""
    out = bytearray()
    segments = data.split(b"\x00")
    last = len(segments) - 1
    for i, seg in enumerate(segments):
        while len(seg) >= 0xFE:
            out.append(0xFF)
            out += seg[:0xFE]
            seg = seg[0xFE:]
            if not seg and i == last:  # a full block at the end: no empty block follows
                return bytes(out)
        out.append(len(seg) + 1)
        out += seg
    return bytes(out)


def cobs_decode(data: bytes) -> bytes:
    """The inverse of :func:`cobs_encode`; raises :class:`DecodeError` on a malformed chunk."""
    out = bytearray()
    i, n = 0, len(data)
    while i < n:
        code = data[i]
        if code == 0:
            raise DecodeError("COBS: a zero byte inside a frame")
        end = i + code
        if end > n:
            raise DecodeError("COBS: a code byte points past the frame's end")
        block = data[i + 1 : end]
        if 0 in block:
            raise DecodeError("COBS: a zero byte inside a frame")
        out += block
        i = end
        if code != 0xFF and i < n:
            out.append(0)
    return bytes(out)


def encode(frame: Frame) -> bytes:
    """One frame as it goes on the wire: COBS(header | body | crc) followed by 0x00."""
    head = _HEADER.pack(int(frame.kind), frame.seq & 0xFFFF) + frame.body()
    return cobs_encode(head + _CRC.pack(zlib.crc32(head))) + b"\x00"


def decode(chunk: bytes) -> Frame:
    """The frame of one delimited chunk (without its 0x00); raises :class:`DecodeError`
    naming what is wrong: COBS, length, kind or CRC."""
    payload = cobs_decode(chunk)
    if len(payload) > MAX_PAYLOAD:
        raise DecodeError(f"payload of {len(payload)} bytes exceeds {MAX_PAYLOAD}")
    if len(payload) < _HEADER.size + _CRC.size:
        raise DecodeError(f"payload of {len(payload)} bytes is shorter than header and crc")
    head, crc = payload[: -_CRC.size], _CRC.unpack(payload[-_CRC.size :])[0]
    if zlib.crc32(head) != crc:
        raise DecodeError("crc mismatch")
    kind, seq = _HEADER.unpack(head[: _HEADER.size])
    if kind not in _PARSERS:
        raise DecodeError(f"unknown kind 0x{kind:02x}")
    sizes, cls = _PARSERS[kind]
    body = head[_HEADER.size :]
    if len(body) not in sizes:
        expected = " or ".join(str(n) for n in sizes)
        raise DecodeError(f"{Kind(kind).name}: body of {len(body)} bytes, expected {expected}")
    return cls.parse(seq, body)


class FrameReader:
    """Splits a byte stream at 0x00 into frames: :meth:`feed` returns the valid frames
    completed by the new bytes, in order, with the raw bytes of each (delimiter
    included); empty chunks are skipped, invalid ones counted in :attr:`errors` (the
    last reason in :attr:`last_error`)."""

    def __init__(self) -> None:
        self._buf = bytearray()
        self.errors = 0
        self.last_error = ""

    def feed(self, data: bytes) -> list[tuple[Frame, bytes]]:
        self._buf += data
        out: list[tuple[Frame, bytes]] = []
        while True:
            end = self._buf.find(0)
            if end < 0:
                return out
            chunk = bytes(self._buf[:end])
            del self._buf[: end + 1]
            if not chunk:
                continue
            try:
                out.append((decode(chunk), chunk + b"\x00"))
            except (DecodeError, struct.error) as exc:
                self.errors += 1
                self.last_error = str(exc)

    @property
    def pending(self) -> bytes:
        """Bytes received after the last delimiter (an unfinished frame)."""
        return bytes(self._buf)
