"""What the plant gets: the actuator hook of the closed loop (how the controller sees
the plant is :mod:`omrctl.world.sensors`).

An actuator is a callable ``actuate(t, u) -> u_applied``: what reaches the
wheels when the controller commands u (:class:`SupplyLimit`, or a fault).  Where it gives
less than commanded (in magnitude), the sample counts as "at the limit" in the metrics.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

__all__ = ["Actuator", "SupplyLimit"]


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
