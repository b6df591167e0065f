"""Hooks of the closed loop: how the controller sees the plant, and what the plant gets.

**Sensors** live in :mod:`omrctl.sensors` (one framework: true state, noise, delay,
stale values, encoders, gyro, pose fixes); the names the loop has always offered here
(:class:`TrueState`, :class:`Noisy`, :class:`Delayed`, :class:`Held`, :class:`RowNoise`)
are re-exported, e.g. ``Delayed(1, Noisy(SensorNoise(1e-3, 1e-2, seed=0)))``.

**Actuators.**  An actuator is a callable ``actuate(t, u) -> u_applied``: what reaches the
wheels when the controller commands u (:class:`SupplyLimit`, or a fault).  Where it gives
less than commanded (in magnitude), the sample counts as "at the limit" in the metrics.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from ..sensors import Delayed, Held, NoiseModel, Noisy, RowNoise, Sensor, TrueState

__all__ = [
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


class Actuator(Protocol):
    """``actuate(t, u) -> u_applied``."""

    def __call__(self, t: float, u: Any) -> Any: ...


class SupplyLimit:
    """The supply clips each wheel voltage to ±``volts``."""

    def __init__(self, volts: float) -> None:
        if not volts > 0.0:
            raise ValueError(f"SupplyLimit: volts must be > 0, got {volts}")
        self.volts = float(volts)

    def __call__(self, t: float, u: Any) -> Any:
        return np.clip(u, -self.volts, self.volts)

    def __repr__(self) -> str:
        return f"SupplyLimit({self.volts:g})"
