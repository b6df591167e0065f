"""The sensing axis (the ``"sensing"`` group): what the controller is told on MuJoCo.

Four sensing modes (:data:`MODES`) on the MuJoCo robot, each a condition of its own so
that every mode runs on the same draws (run i of every mode is the same robot, start pose
and sensor noise; a mode's tail error is paired run for run with the true-state run's):

* ``"true"`` -- the plant's own state;
* ``"fixes"`` -- :class:`omrctl.EstimatorBank` on the robot's raw signals: the three
  wrapping encoder counters from the MuJoCo wheel joints, the rate gyro, the voltages
  applied over the last interval (the model predictor), and pose fixes;
* ``"none"`` -- the same estimator without the pose fixes;
* ``"odometry"`` -- the naive dead reckoning of :class:`omrctl.world.sensors.EncoderOdometry`:
  differenced encoder angles through the forward kinematics, the gyro heading integrated,
  the position integrated; no filter, no fixes.

The sensors are the same in every mode (:data:`COUNTS_PER_REV`, :data:`GYRO_SIGMA`,
:data:`GYRO_BIAS`, :data:`FIX_RATE_HZ`, :data:`FIX_SIGMA`, :data:`FIX_LATENCY`).  Slip
events (:data:`EVENTS`, over ``[t0, t0 + EVENT_LENGTH)`` at half the run) change every row
of the batch alike: ``"stall"`` brakes wheel :data:`STALL_WHEEL` (a joint damping of
:data:`STALL_DAMPING`, as :class:`omrctl.studies.estimation_study.Event` does), ``"low_mu"``
drops the floor's friction to :data:`LOW_MU` (a low-friction patch met in time).

Per-run figures besides :data:`omrctl.studies.eval.jobs.METRICS` (:data:`SENSING_METRICS`,
NaN where they do not apply) are kept by :class:`Watched`.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ..._omrctl import Estimator, EstimatorBank, EstimatorParams, RobotModel
from ...core._typing import FloatArray
from ...world.sensors import EncoderOdometry, Gyro, Sensor, TrueState, WheelEncoders

__all__ = [
    "MODES",
    "EVENTS",
    "SENSING_METRICS",
    "COUNTS_PER_REV",
    "GYRO_SIGMA",
    "GYRO_BIAS",
    "FIX_RATE_HZ",
    "FIX_SIGMA",
    "FIX_LATENCY",
    "EVENT_LENGTH",
    "STALL_WHEEL",
    "STALL_DAMPING",
    "LOW_MU",
    "SETTLE",
    "SLIP_MIN",
    "Sensing",
    "EventPlant",
    "OnBoard",
    "Watched",
    "sensing_key",
    "install",
]

Mode = Literal["true", "fixes", "none", "odometry"]
EventKind = Literal["", "low_mu", "stall"]

MODES: tuple[Mode, ...] = ("true", "fixes", "none", "odometry")
"""The sensing modes, in the order of the report."""

EVENTS: tuple[EventKind, ...] = ("low_mu", "stall")
"""The slip events."""

COUNTS_PER_REV = 2048
"""Encoder counts per wheel revolution."""

GYRO_SIGMA = 0.005
"""Gyro noise, one sample [rad/s]."""

GYRO_BIAS = 0.01
"""Gyro bias [rad/s]."""

FIX_RATE_HZ = 50.0
"""Pose-fix rate [Hz]."""

FIX_SIGMA: tuple[float, float, float] = (0.002, 0.002, 0.002)
"""Pose-fix noise (m, m, rad)."""

FIX_LATENCY = 0.02
"""Age of a pose fix when it arrives [s]."""

EVENT_LENGTH = 1.0
"""Duration of a slip event [s]."""

STALL_WHEEL = 1
"""The braked wheel (0-based, as the counters)."""

STALL_DAMPING = 100.0
"""Joint damping of the braked wheel [N m s/rad]: MuJoCo integrates it implicitly, so the
wheel all but stops."""

LOW_MU = 0.1
"""Floor friction on the low-μ patch (the floor's own is 1)."""

SETTLE = 1.0
"""The velocity error's RMS and the false-flag share are taken after this time [s]
(before it, the start-of-run wheel spin of docs/estimator.md §7)."""

SLIP_MIN = 0.05
"""A wheel slips in an event when its slip speed exceeds this [m/s] (the velocity
estimate's tolerance): below it there is nothing the estimator must flag."""

SENSING_METRICS = (
    "vel_err_rms",
    "vel_err_event",
    "slip_event",
    "flag_delay",
    "false_flags",
    "drift_xy",
    "drift_theta",
    "bias_end",
    "est_failed",
)
"""Per-run sensing figures: ``vel_err_rms`` the RMS of ``|xi_dot_m,xy - xi_dot_xy|`` [m/s]
after :data:`SETTLE`; ``vel_err_event`` its maximum over the event [m/s]; ``slip_event``
the largest wheel slip speed during the event (``MujocoPlant.slip``) [m/s]; ``flag_delay``
the time from the event's start to the first sample the estimator flags the braked wheel
(stall) or any wheel (low μ) during the event [s] (inf: never); ``false_flags`` the share
of samples after :data:`SETTLE` and before any event with some wheel flagged;
``drift_xy`` [m] and ``drift_theta`` [rad] the pose error at the end of the run;
``bias_end`` the gyro-bias estimate at the end [rad/s]; ``est_failed`` 1 if an estimator
update was refused.  The estimator's flags and bias are NaN in the other modes, the event
figures NaN without an event."""


@dataclass(frozen=True)
class Sensing:
    """A condition's sensing: the mode and an optional slip event starting at ``t0``."""

    mode: Mode
    event: EventKind = ""
    t0: float = math.inf

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"Sensing.mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        if self.event not in ("", *EVENTS):
            raise ValueError(f"Sensing.event must be '' or one of {', '.join(EVENTS)}, got {self.event!r}")

    @property
    def window(self) -> tuple[float, float]:
        """The event's interval [t0, t1) (empty without an event)."""
        if not self.event:
            return math.inf, math.inf
        return self.t0, self.t0 + EVENT_LENGTH

    def describe(self) -> str:
        """One line for the conditions table."""
        what = {
            "true": "the true state",
            "fixes": "the estimator (encoders, gyro, voltages, pose fixes)",
            "none": "the estimator without pose fixes",
            "odometry": "naive odometry (EncoderOdometry: differenced encoders, gyro heading, dead reckoning)",
        }[self.mode]
        t0, t1 = self.window
        if self.event == "stall":
            what += f"; wheel {STALL_WHEEL + 1} braked on [{t0:g}, {t1:g}) s"
        elif self.event == "low_mu":
            what += f"; floor μ = {LOW_MU:g} on [{t0:g}, {t1:g}) s"
        return what


def sensing_key(mode: str, event: str = "") -> str:
    """The condition key of a mode and event, e.g. ``sn_fixes`` or ``sn_stall_fixes``."""
    return f"sn_{event}_{mode}" if event else f"sn_{mode}"


class EventPlant:
    """A MuJoCo bank that applies a slip event to every row over its window and keeps
    the voltages of its last :meth:`advance` (``last_u``, None before the first), for the
    estimator's model predictor.  Everything else is the wrapped plant's."""

    def __init__(self, plant: Any, sensing: Sensing) -> None:
        self._plant = plant
        self.sensing = sensing
        self.last_u: FloatArray | None = None
        models: dict[int, Any] = {}
        for i in range(int(plant.n)):
            m = plant.model(i)
            models[id(m)] = m
        self._models = list(models.values())
        m0 = self._models[0]
        self._dof = int(m0.joint(f"wheel{STALL_WHEEL + 1}").dofadr[0])
        self._floor = int(m0.geom("floor").id)
        self._damp0 = [float(m.dof_damping[self._dof]) for m in self._models]
        self._mu0 = [float(m.geom_friction[self._floor, 0]) for m in self._models]

    @property
    def xi(self) -> FloatArray:
        out: FloatArray = self._plant.xi
        return out

    @xi.setter
    def xi(self, value: Any) -> None:
        self._plant.xi = value

    @property
    def xi_dot(self) -> FloatArray:
        out: FloatArray = self._plant.xi_dot
        return out

    @xi_dot.setter
    def xi_dot(self, value: Any) -> None:
        self._plant.xi_dot = value

    def _apply(self, on: bool) -> None:
        for m, damp, mu in zip(self._models, self._damp0, self._mu0, strict=True):
            if self.sensing.event == "stall":
                m.dof_damping[self._dof] = STALL_DAMPING if on else damp
            elif self.sensing.event == "low_mu":
                m.geom_friction[self._floor, 0] = LOW_MU if on else mu

    def advance(self, u: Any, dt: float) -> None:
        t0, t1 = self.sensing.window
        self._apply(t0 <= float(self._plant.t) < t1)
        self.last_u = np.array(np.broadcast_to(np.asarray(u, dtype=np.float64), (int(self._plant.n), 3)))
        self._plant.advance(u, dt)

    def reset(self, *args: Any, **kwargs: Any) -> None:
        self.last_u = None
        self._apply(False)
        self._plant.reset(*args, **kwargs)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._plant, name)


def _shared(rng: np.random.Generator, runs: int, groups: int, shape: tuple[int, ...] = ()) -> FloatArray:
    """Standard normal draws per run, the same for every group of rows (every controller
    of a batch sees the same sensor noise)."""
    d = rng.standard_normal((runs, *shape))
    out: FloatArray = np.tile(d, (groups,) + (1,) * len(shape))
    return out


class OnBoard:
    """The estimator bank on the raw signals of every row (modes ``"fixes"`` and
    ``"none"``): a sensor hook of the closed loop on an :class:`EventPlant`.

    Each row's estimator starts at that row's true start pose (an :class:`omrctl.Estimator`
    with ``pose_0`` the start pose, restored into the bank's row).  The gyro and the fixes'
    noise are drawn per run and shared by the ``groups`` blocks of ``runs`` rows.
    """

    def __init__(self, fixes: bool, runs: int, groups: int, seed: int, params: EstimatorParams | None = None) -> None:
        self.fixes = fixes
        self.runs, self.groups = int(runs), int(groups)
        self.params = params if params is not None else EstimatorParams()
        self.model = RobotModel.paper()
        self.quantum = 2.0 * math.pi / COUNTS_PER_REV
        self._rng = np.random.default_rng([seed, 11])
        self.bank: EstimatorBank | None = None
        self._past: deque[tuple[float, FloatArray]] = deque()
        self._next_fix = 0.0
        self.last: dict[str, Any] = {}
        self.errors: list[str | None] = []

    def _start(self, xi: FloatArray) -> EstimatorBank:
        n = xi.shape[0]
        bank = EstimatorBank(n, self.params, self.model)
        for i in range(n):
            est = Estimator(self.params.replace(pose_0=[float(v) for v in xi[i]]), self.model)
            bank.restore(i, est.snapshot())
        self.errors = [None] * n
        self._past.clear()
        self._next_fix = 0.0
        return bank

    def _fix(self, t: float, xi: FloatArray) -> FloatArray | None:
        """The fixes (N, 4) that arrive at t, or None."""
        self._past.append((t, xi.copy()))
        while len(self._past) > 1 and self._past[1][0] <= t - FIX_LATENCY + 1e-9:
            self._past.popleft()
        if not self.fixes or t + 1e-12 < self._next_fix:
            return None
        self._next_fix = max(self._next_fix + 1.0 / FIX_RATE_HZ, t)
        t_m, pose = self._past[0]
        noise = _shared(self._rng, self.runs, self.groups, (3,)) * np.asarray(FIX_SIGMA)
        out: FloatArray = np.column_stack([pose + noise, np.full(pose.shape[0], t - t_m)])
        return out

    def __call__(self, t: float, plant: Any) -> tuple[FloatArray, FloatArray]:
        xi = np.asarray(plant.xi, dtype=np.float64)
        if self.bank is None or t <= 0.0:
            self.bank = self._start(xi)
        angles = np.nan_to_num(np.asarray(plant.wheel_angles(), dtype=np.float64), nan=0.0, posinf=0.0, neginf=0.0)
        counts = np.floor(angles / self.quantum).astype(np.int64) % (1 << 32)
        rate = np.nan_to_num(np.asarray(plant.xi_dot, dtype=np.float64)[:, 2])
        gyro = rate + GYRO_BIAS + GYRO_SIGMA * _shared(self._rng, self.runs, self.groups)
        fix = self._fix(float(t), np.nan_to_num(xi))
        out = self.bank.update(float(t), counts, gyro, u=getattr(plant, "last_u", None), pose_fix=fix)
        for i, e in enumerate(out["errors"]):
            if e is not None and self.errors[i] is None:
                self.errors[i] = f"estimator: {e}"
        self.last = out
        return np.asarray(out["xi"], dtype=np.float64), np.asarray(out["xi_dot"], dtype=np.float64)


class Watched:
    """A sensor with the per-run figures of :data:`SENSING_METRICS` kept beside it (what
    it told the controller against the plant's true state at the same instant)."""

    def __init__(self, inner: Sensor, sensing: Sensing, n: int) -> None:
        self.inner = inner
        self.sensing = sensing
        self.n = n
        self._sq = np.zeros(n)
        self._count = 0
        self._event_max = np.full(n, np.nan if not sensing.event else 0.0)
        self._event_slip = self._event_max.copy()
        self._first_flag = np.full(n, math.inf)
        self._flagged = np.zeros(n)
        self._flag_samples = 0
        self._drift_xy = np.full(n, np.nan)
        self._drift_theta = np.full(n, np.nan)

    def _flags(self, t: float, t0: float, t1: float, err: FloatArray) -> None:
        last = getattr(self.inner, "last", None)
        if not last:
            return
        flags = np.asarray(last["slipping"], dtype=bool)
        if t0 <= t < t1:
            hit = flags[:, STALL_WHEEL] if self.sensing.event == "stall" else flags.any(axis=1)
            new = hit & np.isinf(self._first_flag)
            self._first_flag[new] = t - t0
        elif SETTLE <= t < t0:
            self._flagged += flags.any(axis=1)
            self._flag_samples += 1

    def __call__(self, t: float, plant: Any) -> tuple[FloatArray, FloatArray]:
        xi_m, xd_m = self.inner(t, plant)
        xi, xd = np.asarray(plant.xi, dtype=np.float64), np.asarray(plant.xi_dot, dtype=np.float64)
        err = np.linalg.norm(np.asarray(xd_m)[:, :2] - xd[:, :2], axis=1)
        t0, t1 = self.sensing.window
        if t >= SETTLE:
            self._sq += err**2
            self._count += 1
        if t0 <= t < t1:
            np.fmax(self._event_max, err, out=self._event_max)
            np.fmax(self._event_slip, np.abs(np.asarray(plant.slip())).max(axis=1), out=self._event_slip)
        self._flags(float(t), t0, t1, err)
        self._drift_xy = np.linalg.norm(np.asarray(xi_m)[:, :2] - xi[:, :2], axis=1)
        self._drift_theta = np.abs(np.asarray(xi_m)[:, 2] - xi[:, 2])
        return xi_m, xd_m

    def metrics(self) -> dict[str, FloatArray]:
        """The per-run figures (:data:`SENSING_METRICS`), one per row."""
        n = self.n
        on_board = isinstance(self.inner, OnBoard)
        last = getattr(self.inner, "last", {}) if on_board else {}
        errors = self.inner.errors if isinstance(self.inner, OnBoard) else [None] * n
        nan = np.full(n, np.nan)
        return {
            "vel_err_rms": np.sqrt(self._sq / self._count) if self._count else nan,
            "vel_err_event": self._event_max.copy(),
            "slip_event": self._event_slip.copy(),
            "flag_delay": self._first_flag.copy() if on_board and self.sensing.event else nan,
            "false_flags": self._flagged / self._flag_samples if on_board and self._flag_samples else nan,
            "drift_xy": self._drift_xy.copy(),
            "drift_theta": self._drift_theta.copy(),
            "bias_end": np.asarray(last["gyro_bias"], dtype=np.float64).copy() if last else nan,
            "est_failed": np.array([float(e is not None) for e in errors]),
        }


def install(sensing: Sensing, plant: Any, runs: int, groups: int, seed: int, rate_hz: float) -> tuple[Any, Watched]:
    """The plant (an :class:`EventPlant` around ``plant``) and the sensor of a sensing
    condition for a batch of ``groups`` blocks of ``runs`` rows."""
    wrapped = EventPlant(plant, sensing)
    inner: Sensor
    if sensing.mode == "true":
        inner = TrueState()
    elif sensing.mode == "odometry":
        gyro = Gyro(GYRO_BIAS, GYRO_SIGMA * math.sqrt(1.0 / rate_hz), seed=np.random.default_rng([seed, 13]))
        inner = EncoderOdometry(encoders=WheelEncoders(COUNTS_PER_REV), gyro=gyro, position="odometry")
    else:
        inner = OnBoard(sensing.mode == "fixes", runs, groups, seed)
    return wrapped, Watched(inner, sensing, runs * groups)
