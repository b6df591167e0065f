"""What the controller is told about the robot: every sensor model, behind one hook
(the closed loop's ``sensor=``; :mod:`omrctl.loop` re-exports the common ones).

A sensor is called as ``sensor(t, plant) -> (xi_m, xi_dot_m)`` (also ``sensor.measure(t,
plant)``) at the control instant t, on any plant with ``xi`` and ``xi_dot``
(:class:`omrctl.world.plant.Plant`, :class:`omrctl.world.plant.PlantBank`,
:class:`omrctl.world.mujoco.MujocoPlant`).  The measurement has the plant's own form: arrays
(N, 3) from a plant of rows, arrays (3,) from a plant whose state is one 3-vector.
Sensors keep state between calls (counts, integrated heading); they start afresh at the
first call, after :meth:`reset`, or when t goes backwards.

* :class:`TrueState` -- the plant's own state (a perfect motion-capture system).
* :class:`WheelEncoders` -- quantised wheel angles, differentiated: wheel speeds as an
  encoder reports them.  They read the plant's *actual* wheels (``wheel_angles()`` if the
  plant has it, else ``wheel_speeds()`` integrated), so a wheel that spins shows.
* :class:`Gyro` -- heading integrated from a rate gyro with bias and white noise.
* :class:`EncoderOdometry` -- the usual on-board estimate: velocity through the forward
  kinematics ``xi_dot = r H^-1(theta) omega`` (Algorithm 1, line 4; (7)) from the encoders,
  heading from the gyro, position integrated (dead reckoning) or taken from the truth.
* :class:`Delayed` -- any sensor, a fixed number of samples late.
* :class:`Noisy` -- a noise model (:class:`omrctl.world.plant.SensorNoise`, :class:`RowNoise`)
  applied to what an inner sensor gives (default :class:`PlantState`, the plant's values
  in its own form); :class:`Held` -- a sensor frozen over a time window.

Raw signals, for an on-board estimator (:class:`omrctl.world.estimation.EstimatedState`):

* :class:`EncoderCounts` -- the three wrapping encoder counters, from the actual wheel
  angles (a spinning or stalled wheel shows).
* :class:`RateGyro` -- the z rate with white noise, a bias and a scale error.
* :class:`PoseFixes` -- absolute pose fixes at a rate, with latency, noise and dropouts.

They compose: ``Delayed(1, EncoderOdometry(gyro=Gyro(bias=0.002)))``.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any, Literal, Protocol

import numpy as np
import numpy.typing as npt

from .checks import nonnegative, positive
from .plant import DelayLine, PlantParams, Vec3, velocity_from_wheel_speeds

__all__ = [
    "Delayed",
    "EncoderCounts",
    "EncoderOdometry",
    "Gyro",
    "Held",
    "Measurement",
    "NoiseModel",
    "Noisy",
    "PlantState",
    "PoseFixes",
    "RateGyro",
    "RowNoise",
    "Sensor",
    "TrueState",
    "WheelEncoders",
    "as_noise_model",
]

FloatArray = npt.NDArray[np.float64]
Measurement = tuple[FloatArray, FloatArray]
"""``(xi_m, xi_dot_m)``, each of shape (N, 3), or (3,) for a one-vector plant."""


class Sensor(Protocol):
    """The sensor hook of the closed loop: ``sensor(t, plant)``."""

    def __call__(self, t: float, plant: Any) -> Measurement: ...


class _Geometry(Protocol):
    @property
    def r(self) -> float: ...
    @property
    def l(self) -> float: ...


def _rows(x: Any) -> FloatArray:
    """A plant's (N, 3) state (scalar plants give tuples: one row)."""
    a = np.asarray(x, dtype=np.float64)
    return np.array(a.reshape(1, 3) if a.ndim == 1 else a)


def _form(plant: Any, xi_m: FloatArray, xi_dot_m: FloatArray) -> Measurement:
    """The measurement in the plant's own form: rows, or one 3-vector."""
    if np.ndim(plant.xi) == 1:
        return xi_m[0].copy(), xi_dot_m[0].copy()
    return xi_m, xi_dot_m


class _Measures:
    """``sensor(t, plant)`` is ``sensor.measure(t, plant)``."""

    def measure(self, t: float, plant: Any) -> Measurement:
        raise NotImplementedError

    def __call__(self, t: float, plant: Any) -> Measurement:
        return self.measure(t, plant)


class TrueState(_Measures):
    """The plant's state as it is: copies of ``plant.xi`` and ``plant.xi_dot``."""

    def measure(self, t: float, plant: Any) -> Measurement:
        return _form(plant, _rows(plant.xi), _rows(plant.xi_dot))

    def reset(self) -> None:
        """Nothing to forget."""

    def __repr__(self) -> str:
        return "TrueState()"


class _Clocked:
    """Start afresh at the first call, after reset(), or when time goes backwards."""

    def __init__(self) -> None:
        self._t: float | None = None

    def reset(self) -> None:
        """Forget everything; the next call initialises."""
        self._t = None

    def _tick(self, t: float) -> float | None:
        """The time since the previous call, or None if this call starts afresh."""
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"t must be finite, got {t!r}")
        prev = self._t
        self._t = t
        if prev is None or t < prev:
            return None
        return t - prev


class WheelEncoders(_Clocked):
    """Incremental wheel encoders: counts ``floor(angle / q)``, ``q = 2 pi / counts_per_rev``,
    and the speed ``(c_k - c_{k-w}) q / (t_k - t_{k-w})`` over the last ``window``
    samples (w; fewer at the start).  The first call reports zero speed.

    The angle is the plant's ``wheel_angles()`` (MuJoCo: the wheel joints) where it
    exists; otherwise ``wheel_speeds()`` integrated between calls by the trapezoidal
    rule (plant (11): ``omega = r^-1 H xi_dot``, no slip by construction).

    Args:
        counts_per_rev: counts per wheel revolution, after quadrature and gearing.
        window: samples the speed is differenced over (1 = the last interval).
    """

    def __init__(self, counts_per_rev: int = 8192, window: int = 1) -> None:
        super().__init__()
        if isinstance(counts_per_rev, bool) or int(counts_per_rev) != counts_per_rev or counts_per_rev < 1:
            raise ValueError(f"counts_per_rev must be a positive integer, got {counts_per_rev!r}")
        if isinstance(window, bool) or int(window) != window or window < 1:
            raise ValueError(f"window must be a positive integer, got {window!r}")
        self.counts_per_rev = int(counts_per_rev)
        self.window = int(window)
        self.quantum = 2.0 * math.pi / self.counts_per_rev
        self._angle = np.zeros((0, 3))
        self._omega_prev = np.zeros((0, 3))
        self._hist: deque[tuple[float, FloatArray]] = deque(maxlen=self.window + 1)

    def _true_angle(self, dt: float | None, plant: Any) -> FloatArray:
        angles = getattr(plant, "wheel_angles", None)
        if callable(angles):
            return _rows(angles())
        speeds = getattr(plant, "wheel_speeds", None)
        if not callable(speeds):
            raise TypeError("WheelEncoders: the plant has neither wheel_angles() nor wheel_speeds()")
        omega = _rows(speeds())
        if dt is None or self._angle.shape != omega.shape:
            self._angle = np.zeros_like(omega)
        else:
            self._angle = self._angle + 0.5 * (self._omega_prev + omega) * dt
        self._omega_prev = omega
        return self._angle

    def speeds(self, t: float, plant: Any) -> FloatArray:
        """Measured wheel speeds (N, 3) [rad/s] at time t."""
        dt = self._tick(t)
        counts = np.floor(self._true_angle(dt, plant) / self.quantum)
        if dt is None:
            self._hist.clear()
        self._hist.append((float(t), counts))
        t0, c0 = self._hist[0]
        span = float(t) - t0
        if span <= 0.0:
            still: FloatArray = np.zeros_like(counts)  # typed here: numpy 1.x's stubs give Any
            return still
        out: FloatArray = (counts - c0) * (self.quantum / span)
        return out


class Gyro(_Clocked):
    """Heading from a rate gyro on the chassis, integrated from the true heading at the
    first call.

    Between calls the reading is the true rate (trapezoid of ``theta_dot`` at both
    ends) plus ``bias`` plus white noise of density ``noise_density``: the mean over an
    interval dt has standard deviation ``noise_density / sqrt(dt)``, so the heading
    random-walks by ``noise_density sqrt(t)`` and drifts by ``bias t``.

    Args:
        bias: constant rate bias [rad/s].
        noise_density: rate noise density [rad/s/sqrt(Hz)].
        seed: random seed or generator (one independent stream per row).
    """

    def __init__(
        self,
        bias: float = 1e-3,
        noise_density: float = 1e-4,
        seed: int | np.random.Generator | None = None,
    ) -> None:
        super().__init__()
        if not math.isfinite(bias):
            raise ValueError(f"bias must be finite, got {bias!r}")
        self.bias = float(bias)
        self.noise_density = nonnegative("noise_density", noise_density)
        self._rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self._heading = np.zeros(0)
        self._rate_prev = np.zeros(0)

    def heading(self, t: float, plant: Any) -> FloatArray:
        """Integrated heading (N,) [rad] at time t."""
        dt = self._tick(t)
        xi, xi_dot = _rows(plant.xi), _rows(plant.xi_dot)
        rate = xi_dot[:, 2]
        if dt is None or self._heading.shape != rate.shape:
            self._heading = xi[:, 2].copy()
        elif dt > 0.0:
            noise = self._rng.standard_normal(rate.shape) * (self.noise_density / math.sqrt(dt))
            self._heading = self._heading + (0.5 * (self._rate_prev + rate) + self.bias + noise) * dt
        self._rate_prev = rate.copy()
        return self._heading.copy()


class EncoderOdometry(_Clocked, _Measures):
    """On-board state estimate from wheel encoders and a gyro.

    ``xi_dot_m = r H^-1(theta_m) omega_m`` with the encoders' ``omega_m`` and the
    gyro's heading ``theta_m`` (the true heading if ``gyro`` is None); the pose is
    ``(x_m, y_m, theta_m)`` with ``x_m, y_m`` integrated from ``xi_dot_m``
    (trapezoid, from the true start) or, with ``position="true"``, the true position
    (an external localisation of the position only).

    Args:
        robot: the geometry r, l the estimate assumes (the user's nominal robot;
            default Section 4's).
        encoders: the wheel encoders.
        gyro: the heading source; None for the true heading.
        position: ``"odometry"`` or ``"true"``.
    """

    def __init__(
        self,
        robot: _Geometry | None = None,
        encoders: WheelEncoders | None = None,
        gyro: Gyro | None = None,
        position: Literal["odometry", "true"] = "odometry",
    ) -> None:
        super().__init__()
        if position not in ("odometry", "true"):
            raise ValueError(f"position must be 'odometry' or 'true', got {position!r}")
        geo = robot if robot is not None else PlantParams()
        self.r = positive("robot.r", geo.r)
        self.l = positive("robot.l", geo.l)
        self.encoders = encoders if encoders is not None else WheelEncoders()
        self.gyro = gyro
        self.position = position
        self._pos = np.zeros((0, 2))
        self._vel_prev = np.zeros((0, 2))

    def reset(self) -> None:
        super().reset()
        self.encoders.reset()
        if self.gyro is not None:
            self.gyro.reset()

    def measure(self, t: float, plant: Any) -> Measurement:
        dt = self._tick(t)
        xi = _rows(plant.xi)
        omega = self.encoders.speeds(t, plant)
        theta = self.gyro.heading(t, plant) if self.gyro is not None else xi[:, 2].copy()
        xi_dot_m = np.empty_like(xi)
        for i in range(xi.shape[0]):
            xi_dot_m[i] = velocity_from_wheel_speeds(float(theta[i]), omega[i], self.r, self.l)
        if self.position == "true":
            pos = xi[:, 0:2].copy()
        elif dt is None or self._pos.shape != (xi.shape[0], 2):
            pos = xi[:, 0:2].copy()
        else:
            pos = self._pos + 0.5 * (self._vel_prev + xi_dot_m[:, 0:2]) * dt
        self._pos = pos
        self._vel_prev = xi_dot_m[:, 0:2].copy()
        xi_m = np.empty_like(xi)
        xi_m[:, 0:2] = pos
        xi_m[:, 2] = theta
        return _form(plant, xi_m, xi_dot_m)


class Delayed(_Measures):
    """What ``inner`` measured ``steps`` samples earlier (the first measurement until
    then); ``Delayed(1)`` is the one-sample delay of a loop that computes u from the
    previous sample.  ``inner`` is any sensor (default: the true state)."""

    def __init__(self, steps: int = 1, inner: Sensor | None = None) -> None:
        if isinstance(steps, bool) or int(steps) != steps or steps < 0:
            raise ValueError(f"steps must be an integer >= 0, got {steps!r}")
        self.steps = int(steps)
        self.inner: Sensor = inner if inner is not None else TrueState()
        self._line: DelayLine[Measurement] = DelayLine(self.steps)
        self._t: float | None = None

    def reset(self) -> None:
        """Empty the line and reset the wrapped sensor."""
        self._line = DelayLine(self.steps)
        self._t = None
        reset = getattr(self.inner, "reset", None)
        if callable(reset):
            reset()

    def measure(self, t: float, plant: Any) -> Measurement:
        if self._t is not None and float(t) < self._t:
            self._line = DelayLine(self.steps)
        self._t = float(t)
        xi_m, xd_m = self.inner(t, plant)
        return self._line.push((np.array(xi_m, dtype=np.float64), np.array(xd_m, dtype=np.float64)))


class EncoderCounts:
    """Three wrapping incremental counters of row ``row``: ``floor(angle / q) mod 2^32``,
    ``q = 2 pi / counts_per_rev``, from the plant's ``wheel_angles()`` (MuJoCo: the wheel
    joints; else ``wheel_speeds()`` integrated as :class:`WheelEncoders` does).  ``offset`` starts the
    counters anywhere in their range (a counter near its wrap tests the wrap handling)."""

    def __init__(self, counts_per_rev: int = 2048, offset: int = 0, row: int = 0) -> None:
        if isinstance(counts_per_rev, bool) or int(counts_per_rev) != counts_per_rev or counts_per_rev < 1:
            raise ValueError(f"counts_per_rev must be a positive integer, got {counts_per_rev!r}")
        self.counts_per_rev = int(counts_per_rev)
        self.quantum = 2.0 * math.pi / self.counts_per_rev
        self.offset = int(offset)
        self.row = int(row)
        self._angles = WheelEncoders(self.counts_per_rev)

    def reset(self) -> None:
        """Start the angle integration afresh."""
        self._angles.reset()

    def read(self, t: float, plant: Any) -> tuple[int, int, int]:
        """The counters at time t."""
        enc = self._angles
        a = enc._true_angle(enc._tick(t), plant)[self.row]
        c = [(math.floor(float(x) / self.quantum) + self.offset) % (1 << 32) for x in a]
        return c[0], c[1], c[2]


class RateGyro:
    """A z rate gyro on row ``row``: ``(1 + scale) theta_dot + bias + sigma n``, n standard
    normal and independent per sample.

    Args:
        sigma: standard deviation of one sample [rad/s].
        bias: constant bias [rad/s].
        scale: scale-factor error [-].
        seed: random seed or generator.
    """

    def __init__(
        self,
        sigma: float = 0.005,
        bias: float = 0.01,
        scale: float = 0.0,
        seed: int | np.random.Generator | None = None,
        row: int = 0,
    ) -> None:
        self.sigma = nonnegative("sigma", sigma)
        if not (math.isfinite(bias) and math.isfinite(scale)):
            raise ValueError(f"bias and scale must be finite, got {bias!r}, {scale!r}")
        self.bias = float(bias)
        self.scale = float(scale)
        self._rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.row = int(row)

    def read(self, plant: Any) -> float:
        """One reading now."""
        rate = float(_rows(plant.xi_dot)[self.row, 2])
        return (1.0 + self.scale) * rate + self.bias + self.sigma * float(self._rng.standard_normal())


class PoseFixes:
    """Absolute pose fixes of row ``row`` (a camera, lidar or motion capture): every
    ``1 / rate_hz`` seconds one fix of the pose ``latency`` seconds earlier (the sample
    nearest that instant), with white noise ``sigma = (x, y, theta)`` and each fix lost
    with probability ``dropout``.  :meth:`read` gives ``((x, y, theta), age)`` or None."""

    def __init__(
        self,
        rate_hz: float = 50.0,
        latency: float = 0.02,
        sigma: tuple[float, float, float] = (0.002, 0.002, 0.002),
        dropout: float = 0.0,
        seed: int | np.random.Generator | None = None,
        row: int = 0,
    ) -> None:
        self.period = 1.0 / positive("rate_hz", rate_hz)
        self.latency = nonnegative("latency", latency)
        self.sigma = np.array([nonnegative("sigma", s) for s in sigma])
        if not 0.0 <= dropout <= 1.0:
            raise ValueError(f"dropout must lie in [0, 1], got {dropout!r}")
        self.dropout = float(dropout)
        self._rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.row = int(row)
        self._past: deque[tuple[float, FloatArray]] = deque()
        self._next = 0.0

    def read(self, t: float, plant: Any) -> tuple[FloatArray, float] | None:
        """The fix that arrives at t, if any."""
        t = float(t)
        self._past.append((t, _rows(plant.xi)[self.row].copy()))
        while len(self._past) > 1 and self._past[1][0] <= t - self.latency:
            self._past.popleft()
        if t + 1e-12 < self._next:
            return None
        self._next = max(self._next + self.period, t)
        if self._rng.random() < self.dropout:
            return None
        t_m, xi = self._past[0]
        return xi + self.sigma * self._rng.standard_normal(3), t - t_m


NoiseModel = Callable[[Any, Any], tuple[Any, Any]]
"""``noise(xi, xi_dot) -> (xi_measured, xi_dot_measured)``, e.g.
:class:`omrctl.world.plant.SensorNoise` or :class:`omrctl.world.plant.WheelSpeedNoise` (3-vectors),
:class:`RowNoise` (rows)."""


class PlantState:
    """The plant's ``xi`` and ``xi_dot`` exactly as the plant gives them (tuples from the
    scalar plant, arrays of rows from a bank): the inner sensor of :class:`Noisy`, so that
    a noise model sees the plant's own form; :class:`TrueState` copies into arrays."""

    def __call__(self, t: float, plant: Any) -> Any:
        return plant.xi, plant.xi_dot

    def __repr__(self) -> str:
        return "PlantState()"


_PLANT = PlantState()


class Noisy:
    """``noise`` applied to what ``inner`` measures (default: the plant's state as it
    gives it)."""

    def __init__(self, noise: NoiseModel, inner: Sensor = _PLANT) -> None:
        self.noise = noise
        self.inner = inner

    def __call__(self, t: float, plant: Any) -> Any:
        xi, xi_dot = self.inner(t, plant)
        return self.noise(xi, xi_dot)


class Held:
    """What ``inner`` measured at the start of ``[start, start + length)``, repeated over
    that window (a sensor that returns a stale value); outside it, ``inner``."""

    def __init__(self, start: float, length: float, inner: Sensor = _PLANT) -> None:
        self.start = float(start)
        self.length = float(length)
        self.inner = inner
        self._held: Any = None

    def __call__(self, t: float, plant: Any) -> Any:
        m = self.inner(t, plant)
        if self.start <= t < self.start + self.length:
            if self._held is None:
                self._held = m
            return self._held
        return m


class RowNoise:
    """White measurement noise on rows, one draw per run index shared by ``groups``
    blocks of ``runs`` rows (so that every controller of a batch sees the same noise).

    ``sigma`` holds the six standard deviations of (xi, xi_dot); the generator is seeded
    with ``seed`` (a sequence of ints, see :func:`numpy.random.default_rng`).
    """

    def __init__(self, sigma: Sequence[float], runs: int, groups: int, seed: Sequence[int]) -> None:
        self.sigma = np.asarray(sigma, dtype=np.float64)
        if self.sigma.shape != (6,):
            raise ValueError(f"RowNoise: sigma must have 6 entries, got {self.sigma.shape}")
        self.runs = int(runs)
        self.groups = int(groups)
        self.rng = np.random.default_rng(list(seed))

    def __call__(self, xi: FloatArray, xi_dot: FloatArray) -> tuple[FloatArray, FloatArray]:
        d = np.tile(self.rng.standard_normal((self.runs, 6)) * self.sigma, (self.groups, 1))
        return xi + d[:, :3], xi_dot + d[:, 3:]


def as_noise_model(sensor: Sensor, plant: Any, row: int = 0) -> Callable[[Vec3, Vec3], tuple[Vec3, Vec3]]:
    """``sensor`` as the ``noise=`` model of :func:`omrctl.simulate`, which passes the
    true state but not the time or the plant: the model reads row ``row`` of ``plant``
    (e.g. the :class:`omrctl.world.mujoco.MujocoPlant` behind a ``SingleRobot``) at ``plant.t``."""

    def noise(xi: Vec3, xi_dot: Vec3) -> tuple[Vec3, Vec3]:
        xm, xdm = sensor(float(plant.t), plant)
        a, b = np.atleast_2d(xm)[row], np.atleast_2d(xdm)[row]
        return (float(a[0]), float(a[1]), float(a[2])), (float(b[0]), float(b[1]), float(b[2]))

    return noise
