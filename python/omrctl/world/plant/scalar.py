"""One robot on Python floats: the fast path of a single closed-loop run."""

from __future__ import annotations

import math

from ...core._typing import Vec3, Vec3Like
from .dynamics import Accel, RowConstants, build_accel, kinetic_energy, rk4, row_constants, substeps_for
from .kinematics import wheel_speeds
from .options import PlantOptions
from .params import PlantParams
from .unknown import Disturbance, Nonlinearity, component_terms, section4_h

__all__ = ["Plant"]


class Plant:
    """Single OMR, state (xi, xi_dot), integrated with RK4 under zero-order hold.

    The state is six Python floats and the dynamics (:mod:`omrctl.world.plant.dynamics`) run
    on :mod:`math`: one 20 s run at 1 kHz is 80 000 evaluations, where numpy's per-call
    cost on 3-vectors would dominate.  :class:`PlantBank` evaluates the same description
    on N rows.  ``n`` is 1; ``xi`` and ``xi_dot`` are tuples.

    Args:
        params: physical constants (Section 4 defaults).
        h: unknown nonlinearity of (11); ``None`` for h = 0.  Section 4's is the default.
        disturbance: optional external force ``d(t)`` added to (11).  It can be set later
            (``plant.disturbance = d``).
        options: unmodelled dynamics beyond (11) (:class:`PlantOptions`; default none).
        xi0, xi_dot0: initial pose [m, m, rad] and velocity [m/s, m/s, rad/s].
        t0: initial time [s].
        max_step: upper bound on the internal RK4 step [s] (default 1 ms).
    """

    __slots__ = (
        "params",
        "h",
        "_disturbance",
        "options",
        "max_step",
        "t",
        "_x",
        "_y",
        "_th",
        "_vx",
        "_vy",
        "_w",
        "_accel",
        "_k",
    )
    n = 1

    def __init__(
        self,
        params: PlantParams | None = None,
        *,
        h: Nonlinearity | None = section4_h,
        disturbance: Disturbance | None = None,
        options: PlantOptions | None = None,
        xi0: Vec3Like = (0.0, 0.0, 0.0),
        xi_dot0: Vec3Like = (0.0, 0.0, 0.0),
        t0: float = 0.0,
        max_step: float = 1e-3,
    ) -> None:
        if not max_step > 0.0:
            raise ValueError("max_step must be positive")
        self.params: PlantParams = params if params is not None else PlantParams()
        self.h: Nonlinearity | None = h
        self.options: PlantOptions = options if options is not None else PlantOptions()
        self.max_step: float = float(max_step)
        self._k: RowConstants = row_constants(self.params, self.options)
        self._disturbance: Disturbance | None = disturbance
        self._accel: Accel = self._build()
        self.t: float = 0.0
        self._x = self._y = self._th = 0.0
        self._vx = self._vy = self._w = 0.0
        self.reset(xi0, xi_dot0, t0)

    def _build(self) -> Accel:
        hc, dc = component_terms(self.h, self._disturbance, None)
        return build_accel(self._k, self.options, h=hc, d=dc, sin=math.sin, cos=math.cos, tanh=math.tanh)

    @property
    def disturbance(self) -> Disturbance | None:
        """External force ``d(t)`` added to (11), or None."""
        return self._disturbance

    @disturbance.setter
    def disturbance(self, d: Disturbance | None) -> None:
        self._disturbance = d
        self._accel = self._build()

    def with_params(self, params: PlantParams) -> Plant:
        """A copy with other constants (same h, disturbance, options, state and time)."""
        new = Plant(params, h=self.h, disturbance=self._disturbance, options=self.options, max_step=self.max_step)
        new.reset(self.xi, self.xi_dot, self.t)
        return new

    def reset(
        self,
        xi0: Vec3Like = (0.0, 0.0, 0.0),
        xi_dot0: Vec3Like = (0.0, 0.0, 0.0),
        t0: float = 0.0,
    ) -> None:
        """Set the state (xi, xi_dot) and the time."""
        self._x, self._y, self._th = (float(v) for v in xi0)
        self._vx, self._vy, self._w = (float(v) for v in xi_dot0)
        self.t = float(t0)

    @property
    def xi(self) -> Vec3:
        """Pose xi = (x_p, y_p, theta)."""
        return (self._x, self._y, self._th)

    @property
    def xi_dot(self) -> Vec3:
        """Velocity xi_dot in the world frame."""
        return (self._vx, self._vy, self._w)

    @property
    def state(self) -> tuple[Vec3, Vec3]:
        """(xi, xi_dot)."""
        return (self._x, self._y, self._th), (self._vx, self._vy, self._w)

    def wheel_speeds(self) -> Vec3:
        """Current wheel speeds omega = r^-1 H xi_dot (5)."""
        return wheel_speeds(self._th, self.xi_dot, self.params.r, self.params.l)

    def kinetic_energy(self) -> float:
        """Kinetic energy (with a payload, of the whole rigid body); it does not increase
        when u = 0, h = 0, d = 0 and the floor is level."""
        return float(kinetic_energy(self._k, self._th, self._vx, self._vy, self._w, math.cos, math.sin))

    def acceleration(self, u: Vec3Like) -> Vec3:
        """xi_ddot from (11) at the current state and time for input u [V]."""
        ka = self._k.ka
        a = self._accel(
            self._x,
            self._y,
            self._th,
            self._vx,
            self._vy,
            self._w,
            self.t,
            ka[0] * float(u[0]),
            ka[1] * float(u[1]),
            ka[2] * float(u[2]),
        )
        return (float(a[0]), float(a[1]), float(a[2]))

    def advance(self, u: Vec3Like, dt: float, substeps: int | None = None) -> None:
        """Integrate (11) over [t, t + dt] with u held constant (zero-order hold).

        Classical RK4 with ``n = max(substeps or 1, ceil(dt / max_step))`` equal
        internal steps.  ``u`` should be Python floats for speed (numpy scalars work
        but are slower).
        """
        n = substeps_for(dt, self.max_step, substeps)
        ka = self._k.ka
        state, self.t = rk4(
            self._accel,
            (self._x, self._y, self._th, self._vx, self._vy, self._w),
            self.t,
            ka[0] * u[0],
            ka[1] * u[1],
            ka[2] * u[2],
            dt / n,
            n,
        )
        self._x, self._y, self._th, self._vx, self._vy, self._w = state
