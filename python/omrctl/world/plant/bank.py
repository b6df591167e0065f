"""N robots on numpy rows: the plant of Monte Carlo studies and of the evaluation."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from types import SimpleNamespace
from typing import Any

import numpy as np
import numpy.typing as npt

from ...core._typing import FloatArray
from .dynamics import Accel, RowConstants, build_accel, kinetic_energy, rk4, row_constants, substeps_for
from .kinematics import h_rows, h_times_rows
from .options import PlantOptions
from .params import PlantParams
from .unknown import ArrayDisturbance, ArrayNonlinearity, component_terms, section4_h_array

__all__ = ["PlantBank"]


def _stack(rows: Sequence[RowConstants]) -> SimpleNamespace:
    """The rows' constants as arrays (tuple fields as tuples of arrays)."""
    out: dict[str, Any] = {}
    for f in fields(RowConstants):
        vals = [getattr(r, f.name) for r in rows]
        if isinstance(vals[0], tuple):
            out[f.name] = tuple(np.array([v[i] for v in vals]) for i in range(len(vals[0])))
        else:
            out[f.name] = np.array(vals)
    return SimpleNamespace(**out)


@dataclass
class PlantBank:
    """N independent OMRs integrated together (numpy, RK4, zero-order hold).

    State arrays ``xi`` and ``xi_dot`` have shape (N, 3).  Each robot can have its own
    :class:`PlantParams` (e.g. from :meth:`PlantParams.perturbed`); the options apply to
    every row.  The dynamics are the scalar :class:`Plant`'s, evaluated on arrays
    (:mod:`omrctl.world.plant.dynamics`).

    Args:
        params: one parameter set per robot (length N), or a single set for all.
        n: number of robots when ``params`` is a single set.
        h: vectorised nonlinearity (``None`` for h = 0); default :func:`section4_h_array`.
        disturbance: ``d(t)`` returning something broadcastable to (N, 3).  It can be set
            later (``bank.disturbance = d``).
        max_step: upper bound on the internal RK4 step [s].
        options: unmodelled dynamics beyond (11) (:class:`PlantOptions`; default none).
    """

    params: Sequence[PlantParams] | PlantParams = field(default_factory=PlantParams)
    n: int | None = None
    h: ArrayNonlinearity | None = section4_h_array
    disturbance: ArrayDisturbance | None = None
    max_step: float = 1e-3
    t: float = 0.0
    options: PlantOptions = field(default_factory=PlantOptions)
    xi: FloatArray = field(init=False)
    xi_dot: FloatArray = field(init=False)

    def __post_init__(self) -> None:
        plist: list[PlantParams]
        if isinstance(self.params, PlantParams):
            plist = [self.params] * (1 if self.n is None else int(self.n))
        else:
            plist = list(self.params)
            if self.n is not None and self.n != len(plist):
                raise ValueError("n does not match len(params)")
        if not plist:
            raise ValueError("PlantBank needs at least one robot")
        if not self.max_step > 0.0:
            raise ValueError("max_step must be positive")
        self.n = len(plist)
        self.params = tuple(plist)
        self._k = _stack([row_constants(p, self.options) for p in plist])
        self._built: tuple[Any, Any] | None = None
        self._accel: Accel | None = None
        self.xi = np.zeros((self.n, 3))
        self.xi_dot = np.zeros((self.n, 3))

    @property
    def rows(self) -> int:
        """N."""
        return int(self.n or 1)

    def _acc(self) -> Accel:
        """The closure for the current h and disturbance (rebuilt when either changes)."""
        key = (self.h, self.disturbance)
        if self._accel is None or self._built != key:
            hc, dc = component_terms(self.h, self.disturbance, self.rows)
            self._accel = build_accel(self._k, self.options, h=hc, d=dc, sin=np.sin, cos=np.cos, tanh=np.tanh)
            self._built = key
        return self._accel

    def reset(self, xi0: npt.ArrayLike = 0.0, xi_dot0: npt.ArrayLike = 0.0, t0: float = 0.0) -> None:
        """Set all states; inputs broadcast to (N, 3)."""
        shape = (self.rows, 3)
        self.xi = np.array(np.broadcast_to(np.asarray(xi0, dtype=np.float64), shape))
        self.xi_dot = np.array(np.broadcast_to(np.asarray(xi_dot0, dtype=np.float64), shape))
        self.t = float(t0)

    def _forces(self, u: npt.ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        uu = np.broadcast_to(np.asarray(u, dtype=np.float64), (self.rows, 3))
        ka = self._k.ka
        return ka[0] * uu[:, 0], ka[1] * uu[:, 1], ka[2] * uu[:, 2]

    def acceleration_of(self, xi: FloatArray, xi_dot: FloatArray, force_u: FloatArray, t: float) -> FloatArray:
        """xi_ddot of (11) for all robots; ``force_u = a_i u_i / r`` per wheel, (N, 3)."""
        a = self._acc()(
            xi[:, 0],
            xi[:, 1],
            xi[:, 2],
            xi_dot[:, 0],
            xi_dot[:, 1],
            xi_dot[:, 2],
            t,
            force_u[:, 0],
            force_u[:, 1],
            force_u[:, 2],
        )
        return np.stack(a, axis=1)

    def acceleration(self, u: npt.ArrayLike) -> FloatArray:
        """xi_ddot of (11) at the current states and time for inputs u [V], (N, 3)."""
        return self.acceleration_of(self.xi, self.xi_dot, np.stack(self._forces(u), axis=1), self.t)

    def wheel_speeds(self) -> FloatArray:
        """omega = r^-1 H xi_dot (5) for all robots, (N, 3)."""
        sin, cos = h_rows(self.xi[:, 2])
        omega: FloatArray = h_times_rows(sin, cos, self._k.l, self.xi_dot) * self._k.inv_r[:, None]
        return omega

    def kinetic_energy(self) -> FloatArray:
        """Kinetic energy of each robot, (N,) (see :meth:`Plant.kinetic_energy`)."""
        out: FloatArray = kinetic_energy(
            self._k, self.xi[:, 2], self.xi_dot[:, 0], self.xi_dot[:, 1], self.xi_dot[:, 2], np.cos, np.sin
        )
        return out

    def advance(self, u: npt.ArrayLike, dt: float, substeps: int | None = None) -> None:
        """RK4 over [t, t + dt] with u (shape (N, 3) or (3,)) held constant."""
        n = substeps_for(dt, self.max_step, substeps)
        x, v = self.xi, self.xi_dot
        F1, F2, F3 = self._forces(u)
        state, self.t = rk4(
            self._acc(), (x[:, 0], x[:, 1], x[:, 2], v[:, 0], v[:, 1], v[:, 2]), self.t, F1, F2, F3, dt / n, n
        )
        self.xi = np.stack(state[:3], axis=1)
        self.xi_dot = np.stack(state[3:], axis=1)
