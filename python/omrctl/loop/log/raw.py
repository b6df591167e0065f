"""Logs from simulated runs: the raw sensor signals a robot would log, and playback.

:func:`raw_sample` is the one place where a simulated robot's state becomes the raw
signals of a log: the wheel encoders' wrapping counters (from the actual wheel angles,
so a slipping wheel shows), the rate gyro's reading, and a noisy pose fix every few
samples.  :class:`RawTap` calls it at every control instant as the closed loop's sensor
hook (it passes the state on unchanged), and :func:`log_of_run` joins its samples with
the run's voltages, reference and controller outputs into a :class:`~omrctl.loop.log.Log`.

:class:`Playback` is an open-loop "controller" that plays the voltages of a log (an
excitation profile from ``omrctl identify plan``) under a zero-order hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..._omrctl import Output
from ...core._typing import FloatArray
from .format import Log

__all__ = ["Playback", "RawTap", "SensorSpec", "log_of_run", "raw_sample"]


@dataclass(frozen=True)
class SensorSpec:
    """The simulated robot's raw sensors (defaults: the project's sensor models'
    defaults, :class:`omrctl.world.sensors.WheelEncoders` and :class:`omrctl.world.sensors.Gyro`).

    Attributes:
        counts_per_rev: encoder counts per wheel revolution.
        counter_bits: width of the wrapping encoder counters (0: no wrap).
        gyro_bias: constant rate bias of the gyro [rad/s].
        gyro_noise_density: white rate noise density [rad/s/sqrt(Hz)]; one sample at
            rate f has standard deviation ``density sqrt(f)``.
        fix_every: a pose fix every this many samples (0: none).
        fix_sigma: standard deviations of a fix's (x, y, theta) [m, m, rad].
    """

    counts_per_rev: int = 8192
    counter_bits: int = 16
    gyro_bias: float = 1e-3
    gyro_noise_density: float = 1e-4
    fix_every: int = 20
    fix_sigma: tuple[float, float, float] = (2e-3, 2e-3, 2e-3)


def raw_sample(
    spec: SensorSpec,
    rng: np.random.Generator,
    k: int,
    rate_hz: float,
    wheel_angles: FloatArray,
    xi: FloatArray,
    xi_dot: FloatArray,
) -> tuple[FloatArray, float, FloatArray]:
    """Sample k's raw signals from the wheel angles (3,) [rad] and the state (3,):
    the counters ``floor(angle / q) mod 2^bits`` (``q = 2 pi / counts_per_rev``), the
    gyro rate ``theta_dot + bias + noise`` [rad/s] and the pose fix ``xi + noise`` (NaN
    at samples without a fix)."""
    q = 2.0 * math.pi / spec.counts_per_rev
    counts = np.floor(np.asarray(wheel_angles, dtype=np.float64) / q)
    if spec.counter_bits:
        counts = np.mod(counts, float(1 << spec.counter_bits))
    gyro = (
        float(xi_dot[2]) + spec.gyro_bias + spec.gyro_noise_density * math.sqrt(rate_hz) * float(rng.standard_normal())
    )
    fix = np.full(3, np.nan)
    if spec.fix_every and k % spec.fix_every == 0:
        fix = np.asarray(xi, dtype=np.float64) + np.asarray(spec.fix_sigma) * rng.standard_normal(3)
    return counts, gyro, fix


class RawTap:
    """The closed loop's sensor hook that records :func:`raw_sample` at every control
    instant and passes on ``inner(t, plant)`` (default the true state).

    The wheel angles are the plant's actual wheels: ``wheel_angles()`` (MuJoCo's bank;
    for its one-row view, the bank's row), else ``wheel_speeds()`` integrated by the
    trapezoidal rule (plant (11), which cannot slip)."""

    def __init__(self, spec: SensorSpec, rate_hz: float, *, seed: int | None = None, inner: Any = None) -> None:
        self.spec = spec
        self.rate_hz = float(rate_hz)
        self.rng = np.random.default_rng(seed)
        self.inner = inner
        self.t: list[float] = []
        self.counts: list[FloatArray] = []
        self.gyro: list[float] = []
        self.fix: list[FloatArray] = []
        self._angle = np.zeros(3)
        self._omega = np.zeros(3)

    def _angles(self, plant: Any) -> FloatArray:
        bank = getattr(plant, "bank", None)
        if bank is not None and callable(getattr(bank, "wheel_angles", None)):
            out: FloatArray = np.asarray(bank.wheel_angles()[plant.row], dtype=np.float64)
            return out
        if callable(getattr(plant, "wheel_angles", None)):
            return np.asarray(plant.wheel_angles(), dtype=np.float64).reshape(-1)[:3]
        omega = np.asarray(plant.wheel_speeds(), dtype=np.float64).reshape(-1)[:3]
        if self.t:
            self._angle = self._angle + 0.5 * (self._omega + omega) / self.rate_hz
        self._omega = omega
        return self._angle

    def __call__(self, t: float, plant: Any) -> Any:
        xi = np.asarray(plant.xi, dtype=np.float64).reshape(-1)[:3]
        xd = np.asarray(plant.xi_dot, dtype=np.float64).reshape(-1)[:3]
        counts, gyro, fix = raw_sample(self.spec, self.rng, len(self.t), self.rate_hz, self._angles(plant), xi, xd)
        self.t.append(float(t))
        self.counts.append(counts)
        self.gyro.append(gyro)
        self.fix.append(fix)
        return self.inner(t, plant) if self.inner is not None else (plant.xi, plant.xi_dot)


def log_of_run(tap: RawTap, result: Any, *, closed_loop: bool = True, **meta: str) -> Log:
    """The log of a run (a :class:`omrctl.loop.SimResult`) whose sensor was ``tap``:
    its voltages and the tap's raw signals, and with ``closed_loop`` the reference and
    the controller's outputs."""
    n = int(result.t.size)
    outputs: dict[str, FloatArray] = {}
    if closed_loop:
        for name, _, _ in Output.schema():
            if name not in ("u", "dt") and hasattr(result, name):
                outputs[name] = np.asarray(getattr(result, name), dtype=np.float64)
    spec = tap.spec
    return Log(
        t=np.asarray(result.t, dtype=np.float64),
        u=np.asarray(result.u, dtype=np.float64),
        counts=np.array(tap.counts[:n], dtype=np.int64),
        gyro=np.array(tap.gyro[:n]),
        counts_per_rev=spec.counts_per_rev,
        counter_bits=spec.counter_bits,
        pose=np.array(tap.fix[:n]) if spec.fix_every else None,
        reference=np.asarray(result.xi_d, dtype=np.float64) if closed_loop else None,
        outputs=outputs,
        meta=dict(meta),
    )


def _blank_output() -> dict[str, Any]:
    """Every output of the core's table but ``u``: NaN (flags False), for an open loop."""
    blank: dict[str, Any] = {}
    for name, kind, _ in Output.schema():
        blank[name] = False if kind == "flag" else (math.nan,) * 3 if kind == "vec3" else math.nan
    return blank


class Playback:
    """An open-loop controller that plays the voltages ``u`` (n, 3) given at times ``t``
    (n,): at time t it applies the last ``u_k`` with ``t_k <= t`` (zero-order hold; zero
    before the first and after the last sample's interval).  Its other outputs are NaN."""

    def __init__(self, t: FloatArray, u: FloatArray) -> None:
        self.t = np.asarray(t, dtype=np.float64)
        self.u = np.asarray(u, dtype=np.float64)
        self.end = float(self.t[-1] + (self.t[-1] - self.t[-2])) if self.t.size > 1 else float(self.t[-1])
        self._blank = _blank_output()

    @classmethod
    def of(cls, log: Log) -> Playback:
        """The voltages of a log, time shifted to start at 0."""
        return cls(log.t - log.t[0], log.u)

    def voltage(self, t: float) -> tuple[float, float, float]:
        """u(t) under the zero-order hold."""
        k = int(np.searchsorted(self.t, t + 1e-12, side="right")) - 1
        if k < 0 or t >= self.end:
            return (0.0, 0.0, 0.0)
        v = self.u[k]
        return (float(v[0]), float(v[1]), float(v[2]))

    def step(self, t: float, *_: Any) -> SimpleNamespace:
        return SimpleNamespace(**{**self._blank, "u": self.voltage(t)})
