"""omrctl.studies.fil.wire: the wire log's records, written and read back, and a damaged log
refused with the byte where it breaks."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest

from omrctl.studies.fil.wire import Record, WireLog, read_wire


def test_records_are_type_length_and_bytes_and_read_back_in_order(tmp_path: Path) -> None:
    log = WireLog(tmp_path / "sub" / "wire.bin")
    log.write(Record.TO_FIRMWARE, b"\x01\x02\x00")
    log.write(Record.FROM_FIRMWARE, b"")  # nothing read: no record
    log.write(Record.FROM_FIRMWARE, b"\xff" * 300)
    log.reset()
    log.close()
    data = (tmp_path / "sub" / "wire.bin").read_bytes()
    assert data[:8] == b"\x00\x03\x00\x00\x00\x01\x02\x00"  # [type u8][len u32 LE][bytes]
    assert data[8:13] == b"\x01" + struct.pack("<I", 300)
    assert data[-6:] == b"\x02\x01\x00\x00\x00\x00"  # a reset: one byte, 0
    assert read_wire(log.path) == [
        (Record.TO_FIRMWARE, b"\x01\x02\x00"),
        (Record.FROM_FIRMWARE, b"\xff" * 300),
        (Record.RESET, b"\x00"),
    ]
    assert [int(r) for r in Record] == [0, 1, 2]


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"\x00\x01\x00\x00\x00\x07\x01\x00", "truncated record header at byte 6"),
        (b"\x00\x05\x00\x00\x00\x07", r"bad record \(type 0, length 5\) at byte 0"),
        (b"\x00\x01\x00\x00\x00\x07\x03\x01\x00\x00\x00\x00", r"bad record \(type 3, length 1\) at byte 6"),
    ],
)
def test_a_damaged_log_is_refused_where_it_breaks(data: bytes, message: str, tmp_path: Path) -> None:
    path = tmp_path / "wire.bin"
    path.write_bytes(data)
    with pytest.raises(ValueError, match=f"wire.bin: {message}"):
        read_wire(path)


def test_an_empty_log_has_no_records(tmp_path: Path) -> None:
    (tmp_path / "wire.bin").write_bytes(b"")
    assert read_wire(tmp_path / "wire.bin") == []
