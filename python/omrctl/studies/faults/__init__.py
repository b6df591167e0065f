"""Faults with the robot in the loop: what the controller does, and whether tracking
recovers (``scripts/faults.py`` runs :func:`main`; docs/RELIABILITY.md, "Faults").

* :mod:`~omrctl.studies.faults.hooks`: the faults, as closed-loop hooks;
* :mod:`~omrctl.studies.faults.runs`: one run with a fault (:func:`run`), its figures of merit;
* :mod:`~omrctl.studies.faults.study`: every fault, the table and the failures;
* :mod:`~omrctl.studies.faults.figures`: the plots (the ``plot`` extra).
"""

from .hooks import (
    BrownOut,
    Fault,
    Glitch,
    HoldOnError,
    MassChange,
    MissedDeadlines,
    Push,
    Reboot,
    Replaceable,
    Restart,
    StaleSensor,
    StalledWheel,
    WheelStops,
    all_faults,
    cold_restart,
    flip_bit,
    service_faults,
)
from .runs import XI0, FreezeAbove, Trace, identical, recovered, run, summarise, verdict
from .study import HEADER, PRESETS, fmt_row, main, study

__all__ = [
    "Fault",
    "Replaceable",
    "WheelStops",
    "MassChange",
    "Push",
    "StaleSensor",
    "Restart",
    "cold_restart",
    "all_faults",
    "HoldOnError",
    "MissedDeadlines",
    "Glitch",
    "BrownOut",
    "StalledWheel",
    "Reboot",
    "flip_bit",
    "service_faults",
    "XI0",
    "Trace",
    "FreezeAbove",
    "run",
    "summarise",
    "recovered",
    "identical",
    "HEADER",
    "PRESETS",
    "fmt_row",
    "verdict",
    "study",
    "main",
]
