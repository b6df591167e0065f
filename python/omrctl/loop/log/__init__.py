"""Robot logs: the documented format (docs/log-format.md), its checked reader and
writer, logs of simulated runs, and open-loop playback of a log's voltages."""

from __future__ import annotations

from .format import (
    COLUMNS,
    MAGIC,
    OUTPUT_COLUMNS,
    Column,
    Log,
    LogError,
    read_log,
    read_profile,
    write_log,
    write_profile,
)
from .raw import Playback, RawTap, SensorSpec, log_of_run, raw_sample

__all__ = [
    "COLUMNS",
    "Column",
    "Log",
    "LogError",
    "MAGIC",
    "OUTPUT_COLUMNS",
    "Playback",
    "RawTap",
    "SensorSpec",
    "log_of_run",
    "raw_sample",
    "read_log",
    "read_profile",
    "write_log",
    "write_profile",
]
