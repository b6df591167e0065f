"""The stalled loopback run (a 0.2 s stall of the SENSOR frames at 0.8 s), run once for the
tests of the verdict and of the record."""

from __future__ import annotations

import pytest

import omrctl
from omrctl.studies.fil.driver import FilConfig, FilTrace, robot_model, run_lockstep
from omrctl.studies.fil.faults import FaultPlan
from omrctl.studies.fil.loopback import LoopbackDevice, LoopbackLink

STALL = FilConfig(duration=1.6, faults=FaultPlan(stalls=((0.8, 0.2),)))


def run(config: FilConfig, *, watchdog: bool = True) -> FilTrace:
    """A lockstep run of ``config`` on the loopback device."""
    est = omrctl.EstimatorParams(pose_0=list(config.xi0), counts_per_rev=config.counts_per_rev)
    dev = LoopbackDevice(config.params(), est, robot_model(), watchdog=watchdog)
    return run_lockstep(LoopbackLink(dev), config, progress=False)


@pytest.fixture(scope="session")
def stalled() -> FilTrace:
    """STALL on the loopback device. Tests must not change it."""
    return run(STALL)
