"""The on-board estimator in the closed loop: :class:`EstimatedState` is a sensor (the
hook ``sensor(t, plant) -> (xi_m, xi_dot_m)`` of :mod:`omrctl.world.sensors`) that reads the raw
signals -- :class:`~omrctl.world.sensors.EncoderCounts`, :class:`~omrctl.world.sensors.RateGyro`,
optionally :class:`~omrctl.world.sensors.PoseFixes` -- and gives the controller what
:class:`omrctl.Estimator` makes of them, in place of the true state.

The model predictor needs the voltages applied over the last interval: wrap the plant in
:class:`LastVoltage` (it passes every call through and keeps the last ``u`` of
``advance``) and give the same wrapper to the loop and to the sensor.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from .. import _omrctl
from ..core._typing import FloatArray
from .sensors import EncoderCounts, PoseFixes, RateGyro

__all__ = ["EstimatedState", "LastVoltage", "EstimateLog"]


class LastVoltage:
    """A plant that remembers the voltages of its last :meth:`advance` (``last_u``, zero
    before the first); everything else is the wrapped plant's."""

    def __init__(self, plant: Any) -> None:
        self._plant = plant
        self.last_u: FloatArray | None = None

    def advance(self, u: Any, dt: float) -> None:
        self.last_u = np.array(u, dtype=np.float64).reshape(-1)[:3].copy()
        self._plant.advance(u, dt)

    def reset(self, *args: Any, **kwargs: Any) -> None:
        self.last_u = None
        self._plant.reset(*args, **kwargs)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._plant, name)


@dataclass
class EstimateLog:
    """What the estimator reported at each sample (lists, one entry per sample)."""

    t: list[float] = field(default_factory=list)
    xi: list[FloatArray] = field(default_factory=list)
    xi_dot: list[FloatArray] = field(default_factory=list)
    xi_true: list[FloatArray] = field(default_factory=list)
    xi_dot_true: list[FloatArray] = field(default_factory=list)
    slip: list[FloatArray] = field(default_factory=list)
    slipping: list[tuple[bool, bool, bool]] = field(default_factory=list)
    gyro_bias: list[float] = field(default_factory=list)
    fixes_accepted: int = 0
    fixes_rejected: int = 0

    def arrays(self) -> dict[str, npt.NDArray[Any]]:
        """Every list as an array."""
        return {
            "t": np.asarray(self.t),
            "xi": np.asarray(self.xi),
            "xi_dot": np.asarray(self.xi_dot),
            "xi_true": np.asarray(self.xi_true),
            "xi_dot_true": np.asarray(self.xi_dot_true),
            "slip": np.asarray(self.slip),
            "slipping": np.asarray(self.slipping, dtype=bool),
            "gyro_bias": np.asarray(self.gyro_bias),
        }


class EstimatedState:
    """ξ̂ and ξ̂̇ from :class:`omrctl.Estimator` on the raw sensor signals of row 0.

    Args:
        estimator: the estimator (its ``pose_0`` should be the start pose).
        encoders, gyro, fixes: the raw signals; ``fixes`` None for none.
        use_voltage: pass the plant's ``last_u`` (a :class:`LastVoltage`) as ``u``.
        log: keep an :class:`EstimateLog` (``self.log``).
    """

    def __init__(
        self,
        estimator: _omrctl.Estimator,
        encoders: EncoderCounts | None = None,
        gyro: RateGyro | None = None,
        fixes: PoseFixes | None = None,
        *,
        use_voltage: bool = True,
        log: bool = True,
    ) -> None:
        self.estimator = estimator
        self.encoders = encoders if encoders is not None else EncoderCounts()
        self.gyro = gyro if gyro is not None else RateGyro(seed=0)
        self.fixes = fixes
        self.use_voltage = use_voltage
        self.log: EstimateLog | None = EstimateLog() if log else None

    def __call__(self, t: float, plant: Any) -> tuple[FloatArray, FloatArray]:
        counts = self.encoders.read(t, plant)
        gyro = self.gyro.read(plant)
        u = getattr(plant, "last_u", None) if self.use_voltage else None
        fix = self.fixes.read(t, plant) if self.fixes is not None else None
        o = self.estimator.update(t, counts, gyro, u=u, pose_fix=fix)
        xi, xd = np.asarray(o.xi), np.asarray(o.xi_dot)
        if self.log is not None:
            lg = self.log
            lg.t.append(float(t))
            lg.xi.append(xi)
            lg.xi_dot.append(xd)
            lg.xi_true.append(np.asarray(plant.xi, dtype=np.float64).reshape(-1, 3)[0].copy())
            lg.xi_dot_true.append(np.asarray(plant.xi_dot, dtype=np.float64).reshape(-1, 3)[0].copy())
            lg.slip.append(np.asarray(o.slip))
            lg.slipping.append(o.slipping)
            lg.gyro_bias.append(float(o.gyro_bias))
            lg.fixes_accepted += int(o.fix_accepted)
            lg.fixes_rejected += int(o.fix_rejected)
        if np.ndim(plant.xi) == 1:
            return xi, xd
        return xi.reshape(1, 3), xd.reshape(1, 3)
