"""The closed-loop layer: the loop, written once, its results, metrics and recordings,
and the baseline controllers it can close instead of the core's.

* :mod:`omrctl.loop.engine`: the sampled loop :func:`run` over N >= 1 rows, one
  controller or banks on row slices, a plant (:class:`PlantLike`, or the scalar fast
  path), failures;
* :mod:`omrctl.loop.record`: observers, a trace :class:`Recorder` and :class:`Accumulate`
  (the streaming :class:`omrctl.loop.metrics.MetricsAccumulator`);
* :mod:`omrctl.loop.result`: :func:`simulate` (one recorded run) and :class:`SimResult`;
* :mod:`omrctl.loop.metrics`: the figures of merit of a run;
* :mod:`omrctl.loop.baselines`: the PID and computed-torque baselines;
* :mod:`omrctl.loop.log`: the robot log format, logs of simulated runs, playback.

The hooks the loop calls are the world's: sensors (:mod:`omrctl.world.sensors`,
``measure(t, plant)``) and actuators (:mod:`omrctl.world.actuators`, ``actuate(t, u)``);
their names are re-exported here.  The evaluation (:mod:`omrctl.studies.eval`), the fault
runs (:mod:`omrctl.studies.faults`), the soak run and the benchmarks all drive this loop.
"""

from ..world.actuators import Actuator, SupplyLimit
from ..world.sensors import Delayed, Held, NoiseModel, Noisy, RowNoise, Sensor, TrueState
from .engine import OUTPUTS, VECTOR_OUTPUTS, Block, Loop, Observer, run
from .protocols import BankController, Controller, Disturbance, PlantLike, StepOutput
from .record import STATE_FIELDS, Accumulate, Recorder
from .result import SimResult, metrics_of, simulate

__all__ = [
    "run",
    "simulate",
    "SimResult",
    "metrics_of",
    "Loop",
    "Block",
    "Observer",
    "Recorder",
    "Accumulate",
    "OUTPUTS",
    "VECTOR_OUTPUTS",
    "STATE_FIELDS",
    "PlantLike",
    "Controller",
    "BankController",
    "StepOutput",
    "Disturbance",
    "Sensor",
    "Actuator",
    "NoiseModel",
    "TrueState",
    "Noisy",
    "Delayed",
    "Held",
    "RowNoise",
    "SupplyLimit",
]
