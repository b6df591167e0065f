"""Measurement models on 3-vectors: white noise, the encoder path, a delay line."""

from __future__ import annotations

from typing import Generic, TypeVar

import numpy as np

from ...core._typing import Vec3, Vec3Like
from .kinematics import velocity_from_wheel_speeds, wheel_speeds
from .params import PlantParams, vec3

__all__ = ["SensorNoise", "WheelSpeedNoise", "DelayLine"]


class SensorNoise:
    """Additive white Gaussian noise on the measured pose and velocity.

    ``noise(xi, xi_dot) -> (xi_meas, xi_dot_meas)``; standard deviations per axis
    (scalars broadcast).  Fits ``simulate(..., noise=SensorNoise(...))``.
    """

    def __init__(
        self,
        sigma_xi: float | Vec3Like = 0.0,
        sigma_xi_dot: float | Vec3Like = 0.0,
        seed: int | np.random.Generator | None = None,
        block: int = 4096,
    ) -> None:
        self.sigma_xi = vec3(sigma_xi, "sigma_xi")
        self.sigma_xi_dot = vec3(sigma_xi_dot, "sigma_xi_dot")
        self._rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self._block = int(block)
        self._buf: list[list[float]] = []
        self._i = 0
        self._scale = np.array(self.sigma_xi + self.sigma_xi_dot)

    def _draw(self) -> list[float]:
        if self._i >= len(self._buf):
            self._buf = (self._rng.standard_normal((self._block, 6)) * self._scale).tolist()
            self._i = 0
        row = self._buf[self._i]
        self._i += 1
        return row

    def __call__(self, xi: Vec3, xi_dot: Vec3) -> tuple[Vec3, Vec3]:
        n = self._draw()
        return (
            (xi[0] + n[0], xi[1] + n[1], xi[2] + n[2]),
            (xi_dot[0] + n[3], xi_dot[1] + n[4], xi_dot[2] + n[5]),
        )


class WheelSpeedNoise:
    """Encoder path of Algorithm 1 (lines 2-4): noisy wheel speeds mapped back.

    The measured velocity is ``r H^-1(theta) (omega + n)`` with
    ``omega = r^-1 H xi_dot`` (5) and ``n ~ N(0, sigma_omega^2)`` per wheel [rad/s];
    the pose is passed through (optionally with its own noise ``sigma_xi``).
    """

    def __init__(
        self,
        params: PlantParams | None = None,
        sigma_omega: float | Vec3Like = 0.0,
        sigma_xi: float | Vec3Like = 0.0,
        seed: int | np.random.Generator | None = None,
    ) -> None:
        p = params if params is not None else PlantParams()
        self.r, self.l = p.r, p.l
        self._inner = SensorNoise(sigma_xi, sigma_omega, seed)

    def __call__(self, xi: Vec3, xi_dot: Vec3) -> tuple[Vec3, Vec3]:
        omega = wheel_speeds(xi[2], xi_dot, self.r, self.l)
        xi_m, omega_m = self._inner(xi, omega)
        return xi_m, velocity_from_wheel_speeds(xi[2], omega_m, self.r, self.l)


_T = TypeVar("_T")


class DelayLine(Generic[_T]):
    """Fixed delay of ``steps`` samples: ``push(x)`` returns the value pushed
    ``steps`` calls earlier (the first value is repeated until the line fills).

    ``DelayLine(1)`` is the one-sample measurement delay of a sampled loop.
    """

    def __init__(self, steps: int) -> None:
        if steps < 0:
            raise ValueError("steps must be >= 0")
        self.steps = int(steps)
        self._buf: list[_T] = []
        self._i = 0

    def push(self, x: _T) -> _T:
        if self.steps == 0:
            return x
        if not self._buf:
            self._buf = [x] * self.steps
        out = self._buf[self._i]
        self._buf[self._i] = x
        self._i = (self._i + 1) % self.steps
        return out
