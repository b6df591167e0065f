"""N robots in MuJoCo behind the plant interface of :class:`omrctl.world.plant.PlantBank`.

State: ``xi`` (N, 3) is the chassis frame's ``[x_p, y_p, theta]`` with the yaw unwrapped
across steps, and ``xi_dot`` (N, 3) its world-frame velocity.  MuJoCo's free joint gives
the linear velocity in the world frame and the angular velocity in the *body* frame;
``theta_dot`` is the world z component of the latter, rotated by the body's attitude.

``advance(u, dt)`` holds the voltages u (N, 3) over dt (zero-order hold) and splits dt
into the fewest equal physics steps no longer than :attr:`ModelOptions.timestep`.
A disturbance ``d(t)`` (a generalised world force [N, N, N m] per row) is applied to the
chassis at its centre and re-evaluated at every physics step.

Each row has its own :class:`mujoco.MjData`; rows with the same constants and options
share one :class:`mujoco.MjModel`.  A row whose state stops being finite reads as NaN
until it is reset (MuJoCo's automatic reset is disabled in the model, so a blow-up is
never hidden by a silent restart).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco  # type: ignore[import-untyped]
import numpy as np
import numpy.typing as npt

from ..plant import PHI, PlantParams, wheel_speeds
from .model import ModelOptions, RobotConstants, mass_properties, mjcf
from .slip import SlipTracker

__all__ = ["MujocoPlant", "SingleRobot"]

FloatArray = npt.NDArray[np.float64]
Disturbance = Callable[[float], "npt.ArrayLike"]

_SETTLE_TIME = 0.4
"""Seconds a fresh model rests on the floor, motors off, to find its resting height."""


@dataclass(frozen=True)
class _Layout:
    """Addresses in one model and its resting pose."""

    model: mujoco.MjModel
    chassis: int
    wheel_qpos: tuple[int, int, int]
    wheel_dof: tuple[int, int, int]
    contact_roller_dof: tuple[int, int, int]
    roller_radius: float
    rest_z: float
    rest_quat: tuple[float, float, float, float]


def _robot_key(robot: RobotConstants) -> tuple[float, ...]:
    return (
        float(robot.m),
        float(robot.J),
        float(robot.r),
        float(robot.l),
        *(float(v) for v in robot.a),
        *(float(v) for v in robot.b),
        float(getattr(robot, "mu", 1.0)),
    )


def _layout(robot: RobotConstants, options: ModelOptions) -> _Layout:
    model = mujoco.MjModel.from_xml_string(mjcf(robot, options))
    n_rollers = options.rollers
    bottom = min(range(n_rollers), key=lambda k: math.cos(2.0 * math.pi * k / n_rollers))
    wq, wd, rd = [], [], []
    for i in (1, 2, 3):
        jw = model.joint(f"wheel{i}")
        wq.append(int(jw.qposadr[0]))
        wd.append(int(jw.dofadr[0]))
        rd.append(int(model.joint(f"wheel{i}_roller{bottom + 1}").dofadr[0]))
    chassis = int(model.body("chassis").id)
    # rest: motors off, let the contacts settle, keep height and tilt
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    mujoco.mj_step(model, data, nstep=max(1, round(_SETTLE_TIME / model.opt.timestep)))
    q = data.qpos[3:7]
    yaw = math.atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] ** 2 + q[3] ** 2))
    # remove the yaw the settling left, keep roll and pitch
    cy, sy = math.cos(-0.5 * yaw), math.sin(-0.5 * yaw)
    w0, x0, y0, z0 = (float(v) for v in q)
    rest = (cy * w0 - sy * z0, cy * x0 - sy * y0, cy * y0 + sy * x0, cy * z0 + sy * w0)
    return _Layout(
        model=model,
        chassis=chassis,
        wheel_qpos=(wq[0], wq[1], wq[2]),
        wheel_dof=(wd[0], wd[1], wd[2]),
        contact_roller_dof=(rd[0], rd[1], rd[2]),
        roller_radius=mass_properties(robot, options).rollers.semi_minor,
        rest_z=float(data.qpos[2]),
        rest_quat=rest,
    )


def _yaw_and_rate(qpos: FloatArray, qvel: FloatArray) -> tuple[float, float]:
    """Yaw of the free joint's quaternion (w, x, y, z) and the world z angular rate."""
    w, x, y, z = qpos[3], qpos[4], qpos[5], qpos[6]
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    # third row of R(q) times the body-frame angular velocity
    rate = 2.0 * (x * z - w * y) * qvel[3] + 2.0 * (y * z + w * x) * qvel[4] + (1.0 - 2.0 * (x * x + y * y)) * qvel[5]
    return float(yaw), float(rate)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class MujocoPlant:
    """N omnidirectional robots simulated by MuJoCo (the plant interface of
    :class:`omrctl.world.plant.PlantBank`).

    Args:
        params: one robot's constants for all rows, or one per row (anything with
            ``m, J, r, l, a, b``; default the paper's :class:`PlantParams`).
        n: number of rows when ``params`` is a single set.
        options: engine options for all rows, or one per row.
        disturbance: ``d(t)`` -> generalised world force on the chassis, broadcast
            to (N, 3) [N, N, N m].
        record_every: if set, keep the generalised positions of every row every
            ``record_every`` seconds (for :func:`omrctl.view.render.render_clip`).
        track_slip: keep :attr:`max_slip`, :attr:`max_slip_late` and :attr:`slip_time`
            after every :meth:`advance`.

    Attributes:
        n: number of rows.
        t: time [s].
        params: the robot constants of each row (what baselines' nominal models read).
        options: the engine options of each row.
        max_slip: with ``track_slip``, the largest ``|slip()|`` over the wheels and the
            samples since :meth:`reset`, per row (N,) [m/s] (a dead row keeps its last).
        max_slip_late, slip_time: with ``track_slip``, the largest slip after the first
            second and the time with some wheel slipping (:mod:`omrctl.world.mujoco.slip`),
            sampled at the end of every :meth:`advance`.
    """

    def __init__(
        self,
        params: RobotConstants | Sequence[RobotConstants] | None = None,
        n: int | None = None,
        *,
        options: ModelOptions | Sequence[ModelOptions] = ModelOptions(),
        disturbance: Disturbance | None = None,
        record_every: float | None = None,
        track_slip: bool = False,
    ) -> None:
        plist: list[RobotConstants]
        if params is None:
            params = PlantParams()
        if isinstance(params, Sequence):
            plist = list(params)
            if n is not None and n != len(plist):
                raise ValueError(f"n = {n} does not match len(params) = {len(plist)}")
        else:
            plist = [params] * (1 if n is None else int(n))
        if not plist:
            raise ValueError("params: MujocoPlant needs at least one robot")
        olist = [options] * len(plist) if isinstance(options, ModelOptions) else list(options)
        if len(olist) != len(plist):
            raise ValueError(f"options: need 1 or {len(plist)} entries, got {len(olist)}")
        if record_every is not None and not (record_every > 0.0 and math.isfinite(record_every)):
            raise ValueError(f"record_every must be positive, got {record_every!r}")
        self.n: int = len(plist)
        self.params: tuple[RobotConstants, ...] = tuple(plist)
        self.options: tuple[ModelOptions, ...] = tuple(olist)
        self.disturbance = disturbance
        self.record_every = record_every
        self.track_slip = bool(track_slip)
        self._slips = SlipTracker(self.n)
        cache: dict[tuple[object, ...], _Layout] = {}
        self._rows: list[_Layout] = []
        for p, o in zip(plist, olist, strict=True):
            key = (*_robot_key(p), o)
            if key not in cache:
                cache[key] = _layout(p, o)
            self._rows.append(cache[key])
        self._models: list[mujoco.MjModel] = [lay.model for lay in cache.values()]
        self._data: list[mujoco.MjData] = [mujoco.MjData(lay.model) for lay in self._rows]
        self._r = np.array([float(p.r) for p in plist])
        self._l = np.array([float(p.l) for p in plist])
        self._dead = np.zeros(self.n, dtype=np.bool_)
        self.t: float = 0.0
        self._xi = np.zeros((self.n, 3))
        self._xi_dot = np.zeros((self.n, 3))
        self._next_record = 0.0
        self.recorded_t: list[float] = []
        self.recorded_qpos: list[list[FloatArray]] = [[] for _ in range(self.n)]
        self.reset()

    # ------------------------------------------------------------------ state

    @property
    def xi(self) -> FloatArray:
        """Pose (N, 3): x_p, y_p [m] and the unwrapped heading theta [rad]."""
        return self._xi

    @xi.setter
    def xi(self, value: npt.ArrayLike) -> None:
        self._assign(np.broadcast_to(np.asarray(value, dtype=np.float64), (self.n, 3)), self._xi_dot)

    @property
    def xi_dot(self) -> FloatArray:
        """World-frame velocity (N, 3) [m/s, m/s, rad/s]."""
        return self._xi_dot

    @xi_dot.setter
    def xi_dot(self, value: npt.ArrayLike) -> None:
        self._assign(self._xi, np.broadcast_to(np.asarray(value, dtype=np.float64), (self.n, 3)))

    def _assign(self, xi: FloatArray, xi_dot: FloatArray) -> None:
        """Put every row whose (xi, xi_dot) differs from its current one at that state
        (rows left alone keep their full MuJoCo state)."""
        changed = ~(
            ((xi == self._xi) | (np.isnan(xi) & np.isnan(self._xi))).all(axis=1)
            & ((xi_dot == self._xi_dot) | (np.isnan(xi_dot) & np.isnan(self._xi_dot))).all(axis=1)
        )
        new_xi, new_xd = self._xi.copy(), self._xi_dot.copy()
        for i in np.flatnonzero(changed).tolist():
            self._place(i, xi[i], xi_dot[i])
            new_xi[i], new_xd[i] = self._read(i, float(xi[i, 2]))
            if not self._dead[i]:
                new_xi[i, 2] = xi[i, 2]
        self._xi, self._xi_dot = new_xi, new_xd

    def reset(self, xi0: npt.ArrayLike = 0.0, xi_dot0: npt.ArrayLike = 0.0, t0: float = 0.0) -> None:
        """Every row at rest on the floor at pose ``xi0`` with velocity ``xi_dot0``
        (broadcast to (N, 3)); wheels turn as (5) says, the contact rollers too."""
        xi = np.broadcast_to(np.asarray(xi0, dtype=np.float64), (self.n, 3))
        xd = np.broadcast_to(np.asarray(xi_dot0, dtype=np.float64), (self.n, 3))
        if not (np.isfinite(xi).all() and np.isfinite(xd).all()):
            raise ValueError("reset: xi0 and xi_dot0 must be finite")
        self.t = float(t0)
        new_xi, new_xd = np.empty((self.n, 3)), np.empty((self.n, 3))
        for i in range(self.n):
            self._place(i, xi[i], xd[i])
            self._data[i].time = self.t
            new_xi[i], new_xd[i] = self._read(i, float(xi[i, 2]))
            new_xi[i, 2] = xi[i, 2]
        self._xi, self._xi_dot = new_xi, new_xd
        self.recorded_t = []
        self.recorded_qpos = [[] for _ in range(self.n)]
        self._next_record = self.t
        self._slips.reset(self.t)
        self._record()

    def _place(self, i: int, xi: FloatArray, xd: FloatArray) -> None:
        lay, d = self._rows[i], self._data[i]
        m = lay.model
        mujoco.mj_resetData(m, d)
        self._dead[i] = not (np.isfinite(xi).all() and np.isfinite(xd).all())
        if self._dead[i]:
            d.qpos[:] = np.nan
            d.qvel[:] = np.nan
            return
        th = float(xi[2])
        ch, sh = math.cos(0.5 * th), math.sin(0.5 * th)
        w0, x0, y0, z0 = lay.rest_quat
        d.qpos[0:3] = (xi[0], xi[1], lay.rest_z)
        d.qpos[3:7] = (ch * w0 - sh * z0, ch * x0 - sh * y0, ch * y0 + sh * x0, ch * z0 + sh * w0)
        d.qvel[0:2] = xd[0:2]
        d.qvel[5] = xd[2]
        p = self.params[i]
        omega = wheel_speeds(th, xd, float(p.r), float(p.l))
        for k in range(3):
            d.qvel[lay.wheel_dof[k]] = omega[k]
            ang = th + PHI[k]
            lateral = math.cos(ang) * xd[0] + math.sin(ang) * xd[1]  # n_i . v
            d.qvel[lay.contact_roller_dof[k]] = -lateral / lay.roller_radius
        mujoco.mj_forward(m, d)

    def _read(self, i: int, theta_prev: float) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        d = self._data[i]
        if self._dead[i]:
            nan = math.nan
            return (nan, nan, nan), (nan, nan, nan)
        qpos, qvel = d.qpos, d.qvel
        yaw, rate = _yaw_and_rate(qpos, qvel)
        th = theta_prev + _wrap(yaw - theta_prev)
        return (float(qpos[0]), float(qpos[1]), th), (float(qvel[0]), float(qvel[1]), rate)

    # ------------------------------------------------------------------ stepping

    def advance(self, u: npt.ArrayLike, dt: float) -> None:
        """Hold the wheel voltages u ((N, 3) or (3,)) [V] over dt [s]."""
        volts = np.broadcast_to(np.asarray(u, dtype=np.float64), (self.n, 3))
        if not np.isfinite(volts).all():
            rows = np.flatnonzero(~np.isfinite(volts).all(axis=1)).tolist()
            raise ValueError(f"u: voltages must be finite (rows {rows})")
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"dt must be positive and finite, got {dt!r}")
        steps = [max(1, math.ceil(dt / o.timestep - 1e-9)) for o in self.options]
        for i, lay in enumerate(self._rows):  # rows sharing a model share its options
            lay.model.opt.timestep = dt / steps[i]
        alive = [i for i in range(self.n) if not self._dead[i]]
        for i in alive:
            self._data[i].ctrl[:] = volts[i]
        if self.disturbance is None:
            for i in alive:
                mujoco.mj_step(self._rows[i].model, self._data[i], nstep=steps[i])
        else:
            self._advance_disturbed(alive, steps, dt)
        self.t += dt
        new_xi, new_xd = np.empty((self.n, 3)), np.empty((self.n, 3))
        for i in range(self.n):
            d = self._data[i]
            if not self._dead[i] and not (
                np.isfinite(d.qpos).all()
                and np.isfinite(d.qvel).all()
                and d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0
            ):
                self._dead[i] = True
            new_xi[i], new_xd[i] = self._read(i, float(self._xi[i, 2]))
        self._xi, self._xi_dot = new_xi, new_xd
        if self.track_slip:
            self._track_slip(dt)
        self._record()

    def _track_slip(self, dt: float) -> None:
        """Updates the slip figures of every row after a step of dt."""
        omega = self.wheel_speeds()
        self._slips.update(self.t, dt, self._slip(omega), omega * self._r[:, None])

    @property
    def max_slip(self) -> FloatArray:
        """With ``track_slip``: the largest ``|slip()|`` over the wheels and the samples since
        :meth:`reset`, per row (N,) [m/s] (:class:`omrctl.world.mujoco.slip.SlipTracker`)."""
        return self._slips.max_slip

    @property
    def max_slip_late(self) -> FloatArray:
        """With ``track_slip``: the same after the first ``SLIP_SETTLE`` = 1 s (N,) [m/s]."""
        return self._slips.max_slip_late

    @property
    def slip_time(self) -> FloatArray:
        """With ``track_slip``: the time with some wheel slipping by more than 10 % of its rim
        speed (and more than the contacts' creep), per row (N,) [s]."""
        return self._slips.slip_time

    def _advance_disturbed(self, alive: list[int], steps: list[int], dt: float) -> None:
        """Physics step by physics step, d(t) re-evaluated at the start of each."""
        assert self.disturbance is not None
        k_max = max(steps[i] for i in alive) if alive else 0
        for k in range(k_max):
            # rows with fewer steps (a longer timestep) are stepped at their own times
            for i in alive:
                if k >= steps[i]:
                    continue
                h = dt / steps[i]
                force = np.broadcast_to(np.asarray(self.disturbance(self.t + k * h), dtype=np.float64), (self.n, 3))
                lay, d = self._rows[i], self._data[i]
                d.xfrc_applied[lay.chassis, 0:2] = force[i, 0:2]
                d.xfrc_applied[lay.chassis, 5] = force[i, 2]
                mujoco.mj_step(lay.model, d)
        for i in alive:
            self._data[i].xfrc_applied[self._rows[i].chassis] = 0.0

    def _record(self) -> None:
        if self.record_every is None or self.t + 1e-12 < self._next_record:
            return
        self.recorded_t.append(self.t)
        for i in range(self.n):
            self.recorded_qpos[i].append(np.array(self._data[i].qpos))
        self._next_record += self.record_every

    # ------------------------------------------------------------------ readings

    def wheel_speeds(self) -> FloatArray:
        """Actual wheel joint speeds omega (N, 3) [rad/s] (not H xi_dot / r: they
        differ by the slip)."""
        out = np.empty((self.n, 3))
        for i, (lay, d) in enumerate(zip(self._rows, self._data, strict=True)):
            out[i] = d.qvel[list(lay.wheel_dof)]
        return out

    def wheel_angles(self) -> FloatArray:
        """Actual wheel joint angles (N, 3) [rad], unbounded (what an encoder counts)."""
        out = np.empty((self.n, 3))
        for i, (lay, d) in enumerate(zip(self._rows, self._data, strict=True)):
            out[i] = d.qpos[list(lay.wheel_qpos)]
        return out

    def slip(self) -> FloatArray:
        """Slip speed of each wheel (N, 3) [m/s]: rim speed ``r omega_i`` minus the speed
        of the wheel centre along its rolling direction, ``(H(theta) xi_dot)_i`` (5)."""
        return self._slip(self.wheel_speeds())

    def _slip(self, omega: FloatArray) -> FloatArray:
        """:meth:`slip` from the wheel speeds omega (N, 3)."""
        out = np.empty((self.n, 3))
        for i in range(self.n):
            kin = wheel_speeds(float(self._xi[i, 2]), self._xi_dot[i], float(self._r[i]), float(self._l[i]))
            out[i] = self._r[i] * (omega[i] - np.asarray(kin))
        return out

    def model(self, i: int = 0) -> mujoco.MjModel:
        """Row i's MuJoCo model (shared by the rows with the same constants and options)."""
        return self._rows[i].model

    def data(self, i: int = 0) -> mujoco.MjData:
        """Row i's MuJoCo data (its full state)."""
        return self._data[i]

    def single(self, i: int = 0, *, record_slip: bool = False) -> SingleRobot:
        """Row i seen as a scalar plant (:class:`SingleRobot`)."""
        return SingleRobot(self, i, record_slip=record_slip)


class SingleRobot:
    """One row of a :class:`MujocoPlant` with the scalar interface of
    :class:`omrctl.world.plant.Plant` (tuples of floats), so :func:`omrctl.simulate` drives
    it.  A disturbance belongs to the :class:`MujocoPlant`, not to ``simulate``.

    With ``record_slip=True`` it keeps the row's wheel slip (3,) [m/s] after every
    :meth:`advance` in :attr:`slips` (cleared by :meth:`reset`)."""

    def __init__(self, bank: MujocoPlant, row: int = 0, *, record_slip: bool = False) -> None:
        if not 0 <= row < bank.n:
            raise ValueError(f"row must be in [0, {bank.n}), got {row}")
        self.bank = bank
        self.row = row
        self.params = bank.params[row]
        self.h = None
        self.record_slip = record_slip
        self.slips: list[FloatArray] = []

    @property
    def t(self) -> float:
        return self.bank.t

    @property
    def xi(self) -> tuple[float, float, float]:
        x = self.bank.xi[self.row]
        return (float(x[0]), float(x[1]), float(x[2]))

    @property
    def xi_dot(self) -> tuple[float, float, float]:
        x = self.bank.xi_dot[self.row]
        return (float(x[0]), float(x[1]), float(x[2]))

    def reset(
        self, xi0: npt.ArrayLike = (0.0, 0.0, 0.0), xi_dot0: npt.ArrayLike = (0.0, 0.0, 0.0), t0: float = 0.0
    ) -> None:
        self.bank.reset(xi0, xi_dot0, t0)
        self.slips = []

    def advance(self, u: npt.ArrayLike, dt: float) -> None:
        volts = np.zeros((self.bank.n, 3))
        volts[self.row] = np.asarray(u, dtype=np.float64)
        self.bank.advance(volts, dt)
        if self.record_slip:
            self.slips.append(self.bank.slip()[self.row].copy())

    def wheel_speeds(self) -> tuple[float, float, float]:
        w = self.bank.wheel_speeds()[self.row]
        return (float(w[0]), float(w[1]), float(w[2]))
