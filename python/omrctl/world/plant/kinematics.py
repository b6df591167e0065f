"""Kinematics of the three-wheeled base: H(theta) of (6), its inverse (7), and the
wheel speeds of (5) and Algorithm 1 line 4.

Each exists for one robot on Python floats and for N robots on numpy rows (the ``*_rows``
functions, with H's angles from :func:`h_rows` computed once per step): the rows form is
what :class:`~omrctl.world.plant.PlantBank` and :class:`~omrctl.world.plant.PlantRows` (the
baselines' model) evaluate."""

from __future__ import annotations

import math

import numpy as np

from ...core._typing import FloatArray, Vec3, Vec3Like
from .dynamics import PHI

__all__ = [
    "h_matrix",
    "h_matrix_inv",
    "wheel_speeds",
    "velocity_from_wheel_speeds",
    "h_rows",
    "h_times_rows",
    "h_t_times_rows",
    "h_inv_t_times_rows",
]


def h_matrix(theta: float, l: float) -> FloatArray:
    """H(theta) of (6) as a 3x3 array."""
    return np.array([[-math.sin(theta + p), math.cos(theta + p), l] for p in PHI], dtype=np.float64)


def h_matrix_inv(theta: float, l: float) -> FloatArray:
    """H(theta)^-1 in the closed form (7)."""
    return (2.0 / 3.0) * np.array(
        [
            [-math.sin(theta + p) for p in PHI],
            [math.cos(theta + p) for p in PHI],
            [0.5 / l] * 3,
        ],
        dtype=np.float64,
    )


def wheel_speeds(theta: float, xi_dot: Vec3Like, r: float, l: float) -> Vec3:
    """Wheel angular speeds omega = r^-1 H(theta) xi_dot, inverse kinematics (5) [rad/s]."""
    vx, vy, lw = float(xi_dot[0]), float(xi_dot[1]), l * float(xi_dot[2])
    om = [(-math.sin(theta + p) * vx + math.cos(theta + p) * vy + lw) / r for p in PHI]
    return (om[0], om[1], om[2])


def velocity_from_wheel_speeds(theta: float, omega: Vec3Like, r: float, l: float) -> Vec3:
    """Forward kinematics xi_dot = r H^-1(theta) omega, Algorithm 1 line 4, using (7)."""
    o1, o2, o3 = float(omega[0]), float(omega[1]), float(omega[2])
    s = [math.sin(theta + p) for p in PHI]
    c = [math.cos(theta + p) for p in PHI]
    k = 2.0 * r / 3.0
    return (
        -k * (s[0] * o1 + s[1] * o2 + s[2] * o3),
        k * (c[0] * o1 + c[1] * o2 + c[2] * o3),
        k * (o1 + o2 + o3) / (2.0 * l),
    )


def h_rows(theta: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``sin(theta + phi_i)`` and ``cos(theta + phi_i)`` for N headings theta (N,), each
    (N, 3): row i of H(theta) (6) is ``[-sin_i, cos_i, l]``."""
    ang = theta[:, None] + np.asarray(PHI)
    return np.sin(ang), np.cos(ang)


def h_times_rows(sin: FloatArray, cos: FloatArray, l: FloatArray, xi_dot: FloatArray) -> FloatArray:
    """``H(theta) xi_dot = r omega`` (5) for N robots: the angles of :func:`h_rows`, the
    wheel distances l (N,) and the velocities xi_dot (N, 3)."""
    out: FloatArray = -sin * xi_dot[:, 0:1] + cos * xi_dot[:, 1:2] + (l * xi_dot[:, 2])[:, None]
    return out


def h_t_times_rows(sin: FloatArray, cos: FloatArray, l: FloatArray, f: FloatArray) -> FloatArray:
    """``H(theta)^T f`` for N robots: the generalised force of the wheel forces f (N, 3)."""
    out = np.empty_like(f)
    out[:, 0] = -(sin * f).sum(axis=1)
    out[:, 1] = (cos * f).sum(axis=1)
    out[:, 2] = l * f.sum(axis=1)
    return out


def h_inv_t_times_rows(sin: FloatArray, cos: FloatArray, l: FloatArray, force: FloatArray) -> FloatArray:
    """``H(theta)^-T F`` for N robots by the closed form (7): the wheel forces f (N, 3)
    with ``H^T f = F`` for the generalised forces F (N, 3)."""
    out: FloatArray = (2.0 / 3.0) * (-sin * force[:, 0:1] + cos * force[:, 1:2] + (force[:, 2] / (2.0 * l))[:, None])
    return out
