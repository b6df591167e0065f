"""The wire log ``wire.bin`` of a firmware-in-the-loop run, the input of the replay tool.

Records ``[type u8][len u32 LE][bytes]``: type 0 the bytes written to the firmware
(after fault injection), type 1 the bytes read from it (one record per frame, delimiter
included, in the order read; their concatenation is the stream exactly), type 2 a reset
(body one byte, 0 = the firmware was reset).
"""

from __future__ import annotations

import struct
from enum import IntEnum
from pathlib import Path
from typing import BinaryIO

__all__ = ["Record", "WireLog", "read_wire"]

_HEAD = struct.Struct("<BI")


class Record(IntEnum):
    """The record types of ``wire.bin``."""

    TO_FIRMWARE = 0
    FROM_FIRMWARE = 1
    RESET = 2


class WireLog:
    """Appends records to ``path`` (buffered; :meth:`close` flushes)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh: BinaryIO = self.path.open("wb")

    def write(self, kind: Record, data: bytes) -> None:
        if data:
            self._fh.write(_HEAD.pack(int(kind), len(data)) + data)

    def reset(self) -> None:
        """A reset of the firmware."""
        self._fh.write(_HEAD.pack(int(Record.RESET), 1) + b"\x00")

    def close(self) -> None:
        self._fh.close()


def read_wire(path: str | Path) -> list[tuple[Record, bytes]]:
    """The records of a wire log; raises ValueError on a truncated or unknown record."""
    data = Path(path).read_bytes()
    out: list[tuple[Record, bytes]] = []
    i = 0
    while i < len(data):
        if i + _HEAD.size > len(data):
            raise ValueError(f"{path}: truncated record header at byte {i}")
        kind, n = _HEAD.unpack_from(data, i)
        i += _HEAD.size
        if kind not in (0, 1, 2) or i + n > len(data):
            raise ValueError(f"{path}: bad record (type {kind}, length {n}) at byte {i - _HEAD.size}")
        out.append((Record(kind), data[i : i + n]))
        i += n
    return out
