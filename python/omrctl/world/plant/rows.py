"""The robot's constants of (11)-(12) for N robots as arrays, and (11) read backwards:
the voltages that produce a wanted generalised force.  This is the model a model-based
controller of the Python side (the baselines, :mod:`omrctl.loop.baselines`) inverts; it
is built from the plant's own :class:`~omrctl.world.plant.PlantParams` and its geometry is
the plant's kinematics (:func:`~omrctl.world.plant.kinematics.h_rows` and the ``*_rows``
products, which :class:`~omrctl.world.plant.PlantBank` evaluates too).

The plant (:mod:`omrctl.world.plant.dynamics`) is ``M xi_ddot = H^T f + h + d`` with the
wheel forces of the motor law (9)-(10), ``f_i = (a_i u_i - b_i omega_i) / r`` and
``omega = r^-1 H xi_dot`` (5).  A generalised force F is produced by ``f = H^-T F`` (7),
and those wheel forces by the voltages

    u_i = (r f_i + b_i omega_i) / a_i                                    (9) inverted

(:meth:`PlantRows.voltage_for`).  ``tests/world/plant/test_rows.py`` applies these
voltages to :class:`~omrctl.world.plant.PlantBank` and reads F back.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ...core._typing import FloatArray
from .kinematics import h_inv_t_times_rows, h_rows, h_t_times_rows, h_times_rows
from .params import PlantParams

__all__ = ["PlantRows"]


@dataclass(frozen=True)
class PlantRows:
    """Constants of (11)-(12) for N robots, as arrays (one row per robot).

    Attributes:
        m, J, r, l: shape (N,).
        a, b: motor constants, shape (N, 3).
    """

    m: FloatArray
    J: FloatArray
    r: FloatArray
    l: FloatArray
    a: FloatArray
    b: FloatArray

    @classmethod
    def of(cls, params: PlantParams | Sequence[PlantParams], n: int = 1) -> PlantRows:
        """From one parameter set repeated n times, or one set per row."""
        plist = [params] * n if isinstance(params, PlantParams) else list(params)
        if not plist:
            raise ValueError("PlantRows needs at least one robot")
        return cls(
            m=np.array([p.m for p in plist]),
            J=np.array([p.J for p in plist]),
            r=np.array([p.r for p in plist]),
            l=np.array([p.l for p in plist]),
            a=np.array([p.a for p in plist]),
            b=np.array([p.b for p in plist]),
        )

    def __len__(self) -> int:
        return int(self.m.size)

    def voltage_for(self, xi: FloatArray, xi_dot: FloatArray, force: FloatArray) -> FloatArray:
        """Wheel voltages that produce the generalised force ``force`` (N, 3) at the state
        (xi, xi_dot): ``f = H^-T F`` (7), ``u_i = (r f_i + b_i omega_i) / a_i``."""
        sin, cos = h_rows(xi[:, 2])
        hv = h_times_rows(sin, cos, self.l, xi_dot)  # H xi_dot = r omega
        f = h_inv_t_times_rows(sin, cos, self.l, force)
        r = self.r[:, None]
        u: FloatArray = (r * f + self.b * hv / r) / self.a
        return u

    def damping_accel(self, xi: FloatArray, xi_dot: FloatArray) -> FloatArray:
        """``M^-1 r^-2 H^T I_b H xi_dot``, the back-EMF damping of (11) as an acceleration
        (the friction part of -eta, (24))."""
        sin, cos = h_rows(xi[:, 2])
        fb = self.b * h_times_rows(sin, cos, self.l, xi_dot) / (self.r**2)[:, None]
        return self.mass_inv_times(h_t_times_rows(sin, cos, self.l, fb))

    def mass_times(self, acc: FloatArray) -> FloatArray:
        """M a for accelerations a (N, 3), M = diag(m, m, J) (12)."""
        out: FloatArray = acc.copy()
        out[:, 0] *= self.m
        out[:, 1] *= self.m
        out[:, 2] *= self.J
        return out

    def mass_inv_times(self, force: FloatArray) -> FloatArray:
        """M^-1 F for generalised forces F (N, 3)."""
        out: FloatArray = force.copy()
        out[:, 0] /= self.m
        out[:, 1] /= self.m
        out[:, 2] /= self.J
        return out
