"""Baseline controllers for comparisons: world-frame PID and computed torque.

Both follow the step interface of :class:`omrctl.Controller` and
:class:`omrctl.ControllerBank` (``step(t, xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot)``),
so :func:`omrctl.simulate` and the evaluation suite drive them exactly as they
drive the adaptive controller.  Each exists as a vectorised bank of N rows
(:class:`PIDBank`, :class:`ComputedTorqueBank`, inputs of shape (N, 3)) and as a single
controller wrapping a bank of one row (:class:`PID`, :class:`ComputedTorque`, inputs of
length 3).

**From a generalised force to wheel voltages.**  The plant (11) is
``M xi_ddot = H^T f + h(xi, xi_dot)`` with wheel forces ``f_i = (a_i u_i - b_i omega_i)/r``
and ``omega = r^-1 H xi_dot``.  A wanted generalised force F is produced by the wheel
forces ``f = H^-T F`` (H^-1 in closed form (7)), and those by the voltages

    u_i = (r f_i + b_i omega_i) / a_i.

:meth:`RobotModel.voltage_for` evaluates this; the model is the plant's own
(:class:`omrctl.world.plant.PlantRows`, on the plant's kinematics), not a copy of it.

* :class:`PIDBank`: one PID per world axis (x_p, y_p, theta) on e = xi - xi_d (13),
  with the reference acceleration fed forward, giving a wanted acceleration
  ``a = xi_d_ddot - K_p e - K_i int e dt - K_d e_dot``.  It is mapped through the
  *nominal* robot (Section 4's constants, whatever the real robot is), ``F = M a`` and
  the voltage law above, so each axis is a double integrator with unit gain when the
  robot is nominal.  The friction term ``b_i omega_i`` is included because it is known
  to the same accuracy as ``a_i``; h is not modelled.  Anti-windup: conditional
  integration, the integrator holds on the step after one where the voltage limit acted.
* :class:`ComputedTorqueBank`: ``u = B^-1 (xi_d_ddot - K_d e_dot - K_p e - eta)`` with
  the *true* ``B = r^-1 M^-1 H^T I_a`` and ``eta = M^-1 (h - r^-2 H^T I_b H xi_dot)``
  (24) of each row's robot.  It knows everything except external disturbances, so it is
  an upper bound for any adaptive law.  ``use_eta=False`` drops h (friction is still
  compensated), to show what modelling h is worth.

Both apply the core's voltage limit D5 (direction-preserving uniform scaling,
``u <- kappa u`` with ``kappa = min(1, u_max / max_i |u_i|)``), the one function the numpy
oracle of the step uses too (:func:`omrctl.core.saturation.saturate`).

Gains come from a closed-loop bandwidth omega [rad/s]: :meth:`PIDGains.from_bandwidth`
places the three poles of each axis ``e''' + K_d e'' + K_p e' + K_i e = 0`` at -omega
(``K_p = 3 omega^2``, ``K_i = omega^3``, ``K_d = 3 omega``);
:meth:`PDGains.from_bandwidth` places the two poles of ``e'' + K_d e' + K_p e = 0`` at
-omega (``K_p = omega^2``, ``K_d = 2 omega``).  How omega is chosen is the evaluation
suite's business (:func:`omrctl.evaluate.tune_bandwidth`).

Outputs have the fields of :class:`omrctl.Output` / :class:`omrctl.BankOutput`.  Those
without a meaning here are filled so that the closed-loop tools still work: ``u_a`` and
``u_s`` are zero (there is no blend), ``switch`` is 0 (there is no switch; it must be
finite for :func:`omrctl.loop.metrics.compute_metrics`), and ``s``, ``eps``, ``s_hat`` and
``det`` are NaN.  ``rho`` is the prescribed funnel (15) the run is judged against
(:class:`Funnel`, :mod:`omrctl.core.funnel`'s, not used for control) and
``funnel_violated`` is ``|e_i| >= rho_i``; ``eta_hat`` is the eta the law used (zero for
the PID); ``gain_capped`` is False (there is no sliding-mode gain).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from .._omrctl import Output, Params
from ..core.funnel import Funnel
from ..core.saturation import saturate
from ..world.plant import ArrayNonlinearity, PlantParams, PlantRows, section4_h_array

__all__ = [
    "Funnel",
    "RobotModel",
    "PIDGains",
    "PDGains",
    "BaselineBankOutput",
    "BaselineOutput",
    "PIDBank",
    "ComputedTorqueBank",
    "PID",
    "ComputedTorque",
    "limit_voltage",
]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


def _gain_rows(rows: Sequence[Sequence[float]], n: int, name: str) -> FloatArray:
    """Per-row gains (N, 3) from one row of 3 or N of them."""
    a = np.asarray(rows, dtype=np.float64)
    if a.shape not in ((1, 3), (n, 3)):
        raise ValueError(f"{name}: need 1 or {n} gain sets, got {a.shape[0]}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return np.array(np.broadcast_to(a, (n, 3)))


def limit_voltage(u: FloatArray, u_max: float) -> tuple[FloatArray, BoolArray]:
    """Scale each row of u (N, 3) uniformly so that ``max_i |u_i| <= u_max`` (the
    direction is kept): the core's limit D5, :func:`omrctl.core.saturation.saturate`.
    Returns the limited u and the rows where the limit acted."""
    limited, _, sat = saturate(u, u_max)
    return limited, sat


_U_MAX: float = Params.paper(1).u_max
"""The default voltage limit [V]: the core's (its parameter table's ``u_max``)."""

RobotModel = PlantRows
"""The robot model the baselines invert: the plant's :class:`~omrctl.world.plant.PlantRows`
(``RobotModel.of(plant_params)``)."""


def _bandwidth(omega: float) -> float:
    if not omega > 0.0:
        raise ValueError(f"omega must be positive, got {omega}")
    return float(omega)


@dataclass(frozen=True)
class PIDGains:
    """Per-axis PID gains (x_p, y_p, theta) in acceleration units: K_p [1/s^2],
    K_i [1/s^3], K_d [1/s]."""

    kp: tuple[float, float, float]
    ki: tuple[float, float, float]
    kd: tuple[float, float, float]

    @classmethod
    def from_bandwidth(cls, omega: float) -> PIDGains:
        """Triple pole at -omega on every axis: K_p = 3 w^2, K_i = w^3, K_d = 3 w."""
        w = _bandwidth(omega)
        return cls((3 * w * w,) * 3, (w**3,) * 3, (3 * w,) * 3)


@dataclass(frozen=True)
class PDGains:
    """Per-axis PD gains of the computed-torque law: K_p [1/s^2], K_d [1/s]."""

    kp: tuple[float, float, float]
    kd: tuple[float, float, float]

    @classmethod
    def from_bandwidth(cls, omega: float) -> PDGains:
        """Double pole at -omega on every axis: K_p = w^2, K_d = 2 w."""
        w = _bandwidth(omega)
        return cls((w * w,) * 3, (2 * w,) * 3)


_SCHEMA = Output.schema()
_ROW: dict[str, Callable[[Any], Any]] = {"vec3": lambda v: v, "scalar": float, "flag": bool}
"""How one row of a bank output's field becomes a single output's, by the table's kind."""


@dataclass(frozen=True)
class BaselineBankOutput:
    """One bank step of a baseline: the fields of :class:`omrctl.BankOutput`.

    ``ok`` is all True and ``error`` all None: the baselines have no rejected steps (a
    non-finite result shows up as non-finite ``u``).
    """

    # <bank-outputs> generated by scripts/gen-outputs from the core's output table
    u: FloatArray
    u_a: FloatArray
    u_s: FloatArray
    switch: FloatArray
    s: FloatArray
    eps: FloatArray
    e: FloatArray
    rho: FloatArray
    det: FloatArray
    s_hat: FloatArray
    eta_hat: FloatArray
    dt: FloatArray
    force_scale: FloatArray
    saturated: BoolArray
    traction_limited: BoolArray
    funnel_violated: BoolArray
    gain_capped: BoolArray
    # </bank-outputs>
    ok: BoolArray
    error: list[str | None]

    def __len__(self) -> int:
        return int(self.u.shape[0])

    def row(self, i: int) -> BaselineOutput:
        """Row i as a single controller's output."""
        return BaselineOutput(**{name: _ROW[kind](getattr(self, name)[i]) for name, kind, _ in _SCHEMA})


@dataclass(frozen=True)
class BaselineOutput:
    """One step of a single baseline controller: the fields of :class:`omrctl.Output`."""

    # <outputs> generated by scripts/gen-outputs from the core's output table
    u: FloatArray
    u_a: FloatArray
    u_s: FloatArray
    switch: float
    s: FloatArray
    eps: FloatArray
    e: FloatArray
    rho: FloatArray
    det: float
    s_hat: FloatArray
    eta_hat: FloatArray
    dt: float
    force_scale: float
    saturated: bool
    traction_limited: bool
    funnel_violated: bool
    gain_capped: bool
    # </outputs>


class _WorldFrameBank:
    """Shared machinery: input shapes, step times, the funnel report and the limit.

    All rows share the time t of a step (a scalar), as in a synchronous Monte Carlo.
    """

    def __init__(self, n: int, funnel: Funnel, u_max: float) -> None:
        if n < 1:
            raise ValueError("n must be >= 1")
        if not u_max > 0.0:
            raise ValueError("u_max must be positive")
        self.n = int(n)
        self.funnel = funnel
        self.u_max = float(u_max)
        self._t_prev: float | None = None
        self._t_0 = 0.0
        # the outputs without a meaning here (read-only, shared by every step)
        nan3 = np.full((self.n, 3), np.nan)
        zero3 = np.zeros((self.n, 3))
        zero = np.zeros(self.n)
        nan = np.full(self.n, np.nan)
        one = np.ones(self.n)
        ok = np.ones(self.n, dtype=np.bool_)
        false = np.zeros(self.n, dtype=np.bool_)
        for a in (nan3, zero3, zero, one, nan, ok, false):
            a.setflags(write=False)
        self._nan3, self._zero3, self._zero, self._nan, self._ok = nan3, zero3, zero, nan, ok
        self._one = one
        self._false = false

    def __len__(self) -> int:
        return self.n

    def reset(self) -> None:
        """Back to the initial state (no history)."""
        self._t_prev = None

    def _inputs(self, args: Sequence[npt.ArrayLike]) -> list[FloatArray]:
        out = []
        for a in args:
            v = np.asarray(a, dtype=np.float64)
            if v.shape != (self.n, 3):
                raise ValueError(f"inputs must have shape ({self.n}, 3), got {v.shape}")
            out.append(v)
        return out

    def _time(self, t: float) -> tuple[float, float]:
        """(t, dt); dt is 0 on the first step."""
        ts = float(t)
        if not math.isfinite(ts):
            raise ValueError("t must be finite")
        if self._t_prev is None:
            self._t_0 = ts
            dt = 0.0
        elif ts <= self._t_prev:
            raise ValueError("time must increase from one step to the next")
        else:
            dt = ts - self._t_prev
        self._t_prev = ts
        return ts, dt

    def step(
        self,
        t: float,
        xi: npt.ArrayLike,
        xi_dot: npt.ArrayLike,
        xi_d: npt.ArrayLike,
        xi_d_dot: npt.ArrayLike,
        xi_d_ddot: npt.ArrayLike,
    ) -> BaselineBankOutput:
        """One step of every row at time t; vectors have shape (N, 3)."""
        x, xd, r, rd, rdd = self._inputs((xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot))
        ts, dt = self._time(t)
        e = x - r
        e_dot = xd - rd
        return self._law(ts, dt, x, xd, e, e_dot, rdd)

    def _law(
        self, ts: float, dt: float, x: FloatArray, xd: FloatArray, e: FloatArray, e_dot: FloatArray, rdd: FloatArray
    ) -> BaselineBankOutput:
        """The control law of one step: state x, xd; error e, e_dot; reference
        acceleration rdd (all (N, 3)); t and the interval since the last step."""
        raise NotImplementedError

    def _output(self, ts: float, dt: float, e: FloatArray, u: FloatArray, eta: FloatArray) -> BaselineBankOutput:
        limited, sat = limit_voltage(u, self.u_max)
        rho = np.broadcast_to(self.funnel.rho(ts - self._t_0), (self.n, 3))
        return BaselineBankOutput(
            u=limited,
            u_a=self._zero3,
            u_s=self._zero3,
            switch=self._zero,
            s=self._nan3,
            eps=self._nan3,
            e=e,
            rho=rho,
            det=self._nan,
            s_hat=self._nan3,
            eta_hat=eta,
            dt=np.full(self.n, dt),
            force_scale=self._one,
            saturated=sat,
            traction_limited=self._false,
            funnel_violated=np.any(np.abs(e) >= rho, axis=1),
            gain_capped=self._false,
            ok=self._ok,
            error=[None] * self.n,
        )


class PIDBank(_WorldFrameBank):
    """N world-frame PID controllers with reference-acceleration feed-forward, mapped to
    voltages through the nominal robot (see the module docstring).

    Args:
        gains: per-axis gains, shared by all rows or one set per row.
        n: number of rows.
        nominal: the robot the mapping assumes (default Section 4's).
        funnel: the funnel reported in ``rho`` (not used for control).
        u_max: voltage limit [V].
    """

    def __init__(
        self,
        gains: PIDGains | Sequence[PIDGains],
        n: int = 1,
        *,
        nominal: PlantParams | None = None,
        funnel: Funnel | None = None,
        u_max: float = _U_MAX,
    ) -> None:
        super().__init__(n, funnel if funnel is not None else Funnel(), u_max)
        g = [gains] if isinstance(gains, PIDGains) else list(gains)
        self._kp = _gain_rows([x.kp for x in g], self.n, "kp")
        self._ki = _gain_rows([x.ki for x in g], self.n, "ki")
        self._kd = _gain_rows([x.kd for x in g], self.n, "kd")
        self.model = RobotModel.of(nominal if nominal is not None else PlantParams(), self.n)
        self._integral: FloatArray = np.zeros((self.n, 3))
        self._held: BoolArray = np.zeros(self.n, dtype=np.bool_)

    def reset(self) -> None:
        """Zero the integrators and forget the step history."""
        super().reset()
        self._integral = np.zeros((self.n, 3))
        self._held = np.zeros(self.n, dtype=np.bool_)

    def _law(
        self, ts: float, dt: float, x: FloatArray, xd: FloatArray, e: FloatArray, e_dot: FloatArray, rdd: FloatArray
    ) -> BaselineBankOutput:
        if dt > 0.0:
            self._integral = self._integral + np.where(self._held[:, None], 0.0, e * dt)
        acc = rdd - self._kp * e - self._ki * self._integral - self._kd * e_dot
        u = self.model.voltage_for(x, xd, self.model.mass_times(acc))
        out = self._output(ts, dt, e, u, np.zeros((self.n, 3)))
        self._held = out.saturated
        return out


class ComputedTorqueBank(_WorldFrameBank):
    """N computed-torque controllers with each row's true robot model.

    Args:
        gains: per-axis PD gains, shared by all rows or one set per row.
        model: the true constants of each row's robot (``RobotModel.of(plant_params)``).
        h: the true nonlinearity of (11), vectorised; used when ``use_eta`` is True.
        use_eta: cancel h (True, the full computed torque) or leave it (False).
        funnel: the funnel reported in ``rho`` (not used for control).
        u_max: voltage limit [V].
    """

    def __init__(
        self,
        gains: PDGains | Sequence[PDGains],
        model: RobotModel,
        *,
        h: ArrayNonlinearity | None = section4_h_array,
        use_eta: bool = True,
        funnel: Funnel | None = None,
        u_max: float = _U_MAX,
    ) -> None:
        super().__init__(len(model), funnel if funnel is not None else Funnel(), u_max)
        g = [gains] if isinstance(gains, PDGains) else list(gains)
        self._kp = _gain_rows([x.kp for x in g], self.n, "kp")
        self._kd = _gain_rows([x.kd for x in g], self.n, "kd")
        self.model = model
        self.h = h if use_eta else None

    def _law(
        self, ts: float, dt: float, x: FloatArray, xd: FloatArray, e: FloatArray, e_dot: FloatArray, rdd: FloatArray
    ) -> BaselineBankOutput:
        acc = rdd - self._kp * e - self._kd * e_dot
        # u = B^-1 (acc - eta): voltage_for compensates the friction part of eta, and h
        # is taken off the wanted force.
        force = self.model.mass_times(acc)
        eta = -self.model.damping_accel(x, xd)
        if self.h is not None:
            hv = self.h(x, xd)
            force = force - hv
            eta = eta + self.model.mass_inv_times(hv)
        u = self.model.voltage_for(x, xd, force)
        return self._output(ts, dt, e, u, eta)


class _Single:
    """A bank of one row behind the single-controller step signature."""

    _bank: PIDBank | ComputedTorqueBank

    def step(
        self,
        t: float,
        xi: npt.ArrayLike,
        xi_dot: npt.ArrayLike,
        xi_d: npt.ArrayLike,
        xi_d_dot: npt.ArrayLike,
        xi_d_ddot: npt.ArrayLike,
    ) -> BaselineOutput:
        """One step; vectors of length 3."""
        args: list[Any] = [
            np.asarray(v, dtype=np.float64).reshape(1, 3) for v in (xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot)
        ]
        return self._bank.step(t, *args).row(0)

    def reset(self) -> None:
        """Back to the initial state."""
        self._bank.reset()


class PID(_Single):
    """A single :class:`PIDBank` controller (same arguments, without ``n``)."""

    def __init__(
        self,
        gains: PIDGains,
        *,
        nominal: PlantParams | None = None,
        funnel: Funnel | None = None,
        u_max: float = _U_MAX,
    ) -> None:
        self._bank = PIDBank(gains, 1, nominal=nominal, funnel=funnel, u_max=u_max)


class ComputedTorque(_Single):
    """A single :class:`ComputedTorqueBank` controller for the robot ``plant``."""

    def __init__(
        self,
        gains: PDGains,
        plant: PlantParams | None = None,
        *,
        h: ArrayNonlinearity | None = section4_h_array,
        use_eta: bool = True,
        funnel: Funnel | None = None,
        u_max: float = _U_MAX,
    ) -> None:
        model = RobotModel.of(plant if plant is not None else PlantParams())
        self._bank = ComputedTorqueBank(gains, model, h=h, use_eta=use_eta, funnel=funnel, u_max=u_max)
