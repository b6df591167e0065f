"""Firmware in the loop, the host side: the firmware's control loop (on QEMU's
``mps2-an386`` board, or its x86 stand-in ``omrctl-fil-device``) closed through MuJoCo,
one frame each way per control period (``omrctl fil``,
``scripts/fil``; docs/fil.md).

* :mod:`omrctl.studies.fil.codec` -- the frames: COBS, CRC-32, the kinds SENSOR, TICK, COMMAND
  (host -> firmware), ACTUATOR, HELLO (firmware -> host);
* :mod:`omrctl.studies.fil.driver` -- the lockstep loop on MuJoCo through the sensor models;
* :mod:`omrctl.studies.fil.faults` -- dropped frames, corrupted bytes, stalls, warm and cold resets;
* :mod:`omrctl.studies.fil.verdict` -- funnel held, watchdog, wire sanity, firmware alive, replay;
* :mod:`omrctl.studies.fil.record` -- metrics.json, the figures and the GIF, the replay tool;
* :mod:`omrctl.studies.fil.link` -- the TCP link and the firmware processes;
* :mod:`omrctl.studies.fil.loopback` -- a Python model of the firmware's loop, for the host's tests;
* :mod:`omrctl.studies.fil.wire` -- the wire log ``wire.bin`` the replay tool reads.

The link (the layout is fixed; docs/firmware.md has the one full copy): every frame is
``COBS(header | body | crc) 0x00``, header ``kind u8, seq u16``, crc CRC-32/IEEE of header
and body, little endian.  A receiver drops any chunk that does not decode, has the wrong
length for its kind or fails its CRC, so one corrupted byte costs one frame.  The host
writes, each period, ``SENSOR 0x00 TICK`` (SENSOR or SENSOR_TRAJ) (the extra 0x00 keeps a corrupted SENSOR frame
from swallowing the TICK; faults touch SENSOR frames only) and reads one ACTUATOR frame;
the firmware writes HELLO after every boot.  Without a valid SENSOR frame for 50 periods
the firmware's outputs are zero (its watchdog).
"""

from __future__ import annotations

from .codec import (
    ActuatorFrame,
    CommandFrame,
    Frame,
    FrameReader,
    HelloFrame,
    SensorFrame,
    SensorTrajFrame,
    TickFrame,
    decode,
    encode,
)
from .faults import FaultPlan
from .verdict import Verdict

__all__ = [
    "ActuatorFrame",
    "CommandFrame",
    "FaultPlan",
    "FilConfig",
    "Frame",
    "FrameReader",
    "HelloFrame",
    "SensorFrame",
    "SensorTrajFrame",
    "TickFrame",
    "Verdict",
    "decode",
    "encode",
    "run_lockstep",
]


def __getattr__(name: str) -> object:
    # the driver and the command line need MuJoCo's package only when used
    if name in ("FilConfig", "run_lockstep"):
        from . import driver

        return getattr(driver, name)
    raise AttributeError(f"module 'omrctl.studies.fil' has no attribute {name!r}")
