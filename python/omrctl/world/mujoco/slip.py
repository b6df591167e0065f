"""Wheel slip figures of N robots, accumulated step by step (what
:class:`omrctl.world.mujoco.MujocoPlant` keeps with ``track_slip``).  Numpy only: the
report reads the constants without importing MuJoCo."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["SLIP_FLOOR", "SLIP_SETTLE", "SLIP_SHARE", "SlipTracker"]

FloatArray = npt.NDArray[np.float64]

SLIP_SHARE = 0.1
"""A wheel *slips* (:attr:`SlipTracker.slip_time`) when its slip speed exceeds this share of
its rim speed ``|r omega_i|`` ..."""

SLIP_FLOOR = 0.005
"""... and this speed [m/s]: below it the slip is the contacts' creep (a few mm/s at most
while the wheels roll), which is any share of a rim speed near zero."""

SLIP_SETTLE = 1.0
"""Seconds after :meth:`SlipTracker.reset` from which :attr:`SlipTracker.max_slip_late`
counts (the start's transient is over)."""


class SlipTracker:
    """The slip figures of ``n`` rows since :meth:`reset`.

    Attributes:
        max_slip: the largest slip speed over the wheels and the samples, per row (N,) [m/s].
        max_slip_late: the same after the first :data:`SLIP_SETTLE` seconds (N,) [m/s].
        slip_time: the time with some wheel slipping by more than :data:`SLIP_SHARE` of its
            rim speed and more than :data:`SLIP_FLOOR`, per row (N,) [s].

    A NaN sample (a dead row) changes nothing.
    """

    def __init__(self, n: int) -> None:
        self.n = int(n)
        self.reset(0.0)

    def reset(self, t0: float) -> None:
        """Clears the figures; the settling time counts from ``t0`` [s]."""
        self.max_slip: FloatArray = np.zeros(self.n)
        self.max_slip_late: FloatArray = np.zeros(self.n)
        self.slip_time: FloatArray = np.zeros(self.n)
        self._t0 = float(t0)

    def update(self, t: float, dt: float, slip: FloatArray, rim_speed: FloatArray) -> None:
        """One sample at time ``t`` ending a step of ``dt`` [s]: each wheel's slip speed and
        rim speed ``r omega_i`` (N, 3) [m/s]."""
        s = np.abs(slip)
        worst = s.max(axis=1)
        np.fmax(self.max_slip, worst, out=self.max_slip)
        if t > self._t0 + SLIP_SETTLE + 1e-9:
            np.fmax(self.max_slip_late, worst, out=self.max_slip_late)
        bound = np.maximum(SLIP_SHARE * np.abs(rim_speed), SLIP_FLOOR)
        self.slip_time += np.where((s > bound).any(axis=1), dt, 0.0)
