"""The plant's dynamics, written once for Python floats and for numpy rows.

**The model** is the compact dynamics (11) built from the inverse kinematics (5)-(6),
the momentum balances (8), the DC-motor law (9) and the no-slip condition (10)::

    M xi_ddot + (1/r^2) H^T I_b H xi_dot = (1/r) H^T I_a u + h(xi, xi_dot) + d(t)

with ``xi = [x_p, y_p, theta]``, ``M = diag(m, m, J)`` (12), ``I_a = diag(a_i)``
(docs/errata.md, item 1: the paper prints ``diag[I_i]``), ``I_b = diag(b_i)`` and

    H(theta) row i = [-sin(theta + phi_i), cos(theta + phi_i), l],
    phi = (0, +2 pi/3, -2 pi/3)                                        (6)

``h`` is the unknown nonlinearity (Section 4's by default) and ``d(t)`` an optional
external generalised force.  No voltage saturation is applied here: limiting ``u`` is the
controller's job.  Written as wheel forces, the right-hand side is ``Q = H^T f`` with
``f_i = tau_i / r = (a_i u_i - b_i omega_i) / r`` and ``omega = H xi_dot / r`` (5).

**Options** (:class:`~omrctl.world.plant.PlantOptions`) add to ``tau_i`` the rim friction
``-tau_c tanh(omega_i / omega_eps) - b_v,i omega_i``, to Q gravity on a slope, scale h,
and replace M by the coupled mass matrix of a payload:

*Payload.*  The chassis (mass m, centre of mass at the wheel centre P, inertia J about
P) carries a rigid body of mass m_p, centre of mass at the body-frame offset c_p and
inertia J_p about it.  Together: mass ``m' = m + m_p``, centre of mass at the body-frame
offset ``c = m_p c_p / m'``, inertia ``J_c = J + J_p + m_p |c_p|^2 - m' |c|^2`` about it.
In the world frame the offset is ``q = R(theta) c`` and its derivative direction
``rho = S q = (-q_y, q_x)`` (``d/dt q = theta_dot rho``).  The kinetic energy
``T = 1/2 m' |p_dot + theta_dot rho|^2 + 1/2 J_c theta_dot^2`` gives, by Lagrange's
equations with the generalised force Q (wheels, h, d, gravity)::

    m' p_ddot + m' rho theta_ddot - m' theta_dot^2 q = Q_xy
    m' rho . p_ddot + (J_c + m' |c|^2) theta_ddot    = Q_theta

(the theta-derivative of T is cancelled by the velocity terms of d/dt dT/dtheta_dot).
Eliminating p_ddot, with ``A = Q_xy + m' theta_dot^2 q``::

    theta_ddot = (Q_theta - rho . A) / J_c,        p_ddot = A / m' - rho theta_ddot

With ``c = 0`` this is (11) with ``M = diag(m', m', J_c)``.  Without friction and with
u = 0, ``dT/dt = Q . xi_dot = -sum_i b_i omega_i^2`` and, with b -> 0, the centre of
mass moves at constant velocity and ``theta_dot`` is constant (tests/world/plant/test_scalar.py).

*Slope.*  Gravity's in-plane part ``g_par = g sin(alpha) (cos beta, sin beta)`` acts at
the centre of mass: ``Q_xy += m' g_par`` and ``Q_theta += m' (q x g_par)``.

**Two backends, one description.**  :func:`build_accel` returns the acceleration as a
closure over the constants.  The scalar :class:`~omrctl.world.plant.Plant` builds it with
Python floats and :mod:`math` (a 1 kHz, 20 s run is 80 000 evaluations, and numpy's
per-call overhead on 3-vectors would dominate); :class:`~omrctl.world.plant.PlantBank` builds
the same closure with one numpy array of N rows per constant.  Only elementwise
arithmetic is used, so the two evaluate the same IEEE operations in the same order: they
agree bit for bit wherever numpy's ``sin``/``cos``/``tanh`` equal :mod:`math`'s, and to
round-off elsewhere.  :func:`rk4` integrates either, under a zero-order hold.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ...core._typing import Vec3
from .options import PlantOptions
from .params import PlantParams

__all__ = [
    "PHI",
    "RowConstants",
    "row_constants",
    "build_accel",
    "rk4",
    "substeps_for",
    "section4",
    "kinetic_energy",
]

PHI: Vec3 = (0.0, 2.0 * math.pi / 3.0, -2.0 * math.pi / 3.0)
"""Wheel placement angles phi_i of H(theta) in (6)."""

Num = Any
"""A Python float or a numpy array of rows (the two backends)."""

Accel = Callable[..., tuple[Num, Num, Num]]
"""``accel(x, y, th, vx, vy, w, t, F1, F2, F3) -> (x_ddot, y_ddot, theta_ddot)``, with
``F_i = a_i u_i / r`` the held voltage part of the wheel force."""


@dataclass(frozen=True)
class RowConstants:
    """The constants one robot's dynamics need, as floats (see :func:`row_constants`)."""

    ka: Vec3  # a_i / r
    kb: Vec3  # b_i / r^2
    l: float
    inv_r: float
    inv_m: float  # 1 / m'
    inv_j: float  # 1 / J_c
    mass: float  # m'
    com: tuple[float, float]  # body-frame centre-of-mass offset c
    inertia: float  # J_c
    coulomb: float
    viscous: Vec3
    inv_omega_eps: float
    gravity: tuple[float, float]  # m' g_par (0 without a slope)


def row_constants(p: PlantParams, options: PlantOptions) -> RowConstants:
    """The constants of robot ``p`` with ``options`` (one definition for both backends)."""
    r = p.r
    mass, inertia, com = p.m, p.J, (0.0, 0.0)
    pay = options.payload
    if pay is not None and pay.active:
        mass = p.m + pay.mass
        com = (pay.mass * pay.offset[0] / mass, pay.mass * pay.offset[1] / mass)
        j_p = p.J + pay.inertia + pay.mass * (pay.offset[0] ** 2 + pay.offset[1] ** 2)
        inertia = j_p - mass * (com[0] ** 2 + com[1] ** 2)
    fr = options.friction
    coulomb, viscous, inv_eps = 0.0, (0.0, 0.0, 0.0), 0.0
    if fr is not None and fr.active:
        coulomb, viscous, inv_eps = fr.coulomb, fr.viscous, 1.0 / fr.omega_eps
    gravity = (0.0, 0.0)
    if options.slope is not None and options.slope.active:
        gx, gy = options.slope.acceleration()
        gravity = (mass * gx, mass * gy)
    return RowConstants(
        ka=(p.a[0] / r, p.a[1] / r, p.a[2] / r),
        kb=(p.b[0] / r**2, p.b[1] / r**2, p.b[2] / r**2),
        l=p.l,
        inv_r=1.0 / r,
        inv_m=1.0 / mass,
        inv_j=1.0 / inertia,
        mass=mass,
        com=com,
        inertia=inertia,
        coulomb=coulomb,
        viscous=viscous,
        inv_omega_eps=inv_eps,
        gravity=gravity,
    )


def section4(sin: Callable[[Num], Num], cos: Callable[[Num], Num]) -> Callable[..., tuple[Num, Num, Num]]:
    """Section 4's h(zeta, zeta_dot), zeta = xi, as ``h(x, y, th, vx, vy, w)`` on
    components, for the backend's ``sin`` and ``cos`` (floats or arrays; the yaw rate
    ``w`` does not enter)::

        h1 = z2 z3 cos(z1 + dz1 + dz2 z3)
        h2 = sin(z1 + 2) z2 + z3 cos(z2 + dz1) + dz2 z3
        h3 = z1 dz2 z3 / (2 + sin(z1 dz2 + z3 + 2))
    """

    def h(x: Num, y: Num, th: Num, vx: Num, vy: Num, w: Num) -> tuple[Num, Num, Num]:
        return (
            y * th * cos(x + vx + vy * th),
            sin(x + 2.0) * y + th * cos(y + vx) + vy * th,
            x * vy * th / (2.0 + sin(x * vy + th + 2.0)),
        )

    return h


def build_accel(
    k: Any,
    options: PlantOptions,
    *,
    h: Callable[..., tuple[Num, Num, Num]] | None,
    d: Callable[[float], tuple[Num, Num, Num]] | None,
    sin: Callable[[Num], Num],
    cos: Callable[[Num], Num],
    tanh: Callable[[Num], Num],
) -> Accel:
    """xi_ddot of (11), with ``options``, as a closure over the constants ``k``.

    ``k`` has the fields of :class:`RowConstants`, each a float (scalar backend) or an
    array of rows (vector fields as tuples of three).  ``h(x, y, th, vx, vy, w)`` and
    ``d(t)`` return three components, or are None for zero.  Options that are off add no
    operation, so ``PlantOptions()`` is (11) exactly.
    """
    kb1, kb2, kb3 = k.kb
    l, inv_m, inv_j, inv_r = k.l, k.inv_m, k.inv_j, k.inv_r
    friction = options.friction is not None and options.friction.active
    tc, (bv1, bv2, bv3), inv_eps = k.coulomb, k.viscous, k.inv_omega_eps
    h_scale = options.h_scale
    slope = options.slope is not None and options.slope.active
    mgx, mgy = k.gravity
    payload = options.payload is not None and options.payload.active
    mass, (cx, cy) = k.mass, k.com
    p1, p2, p3 = PHI

    def accel(
        x: Num, y: Num, th: Num, vx: Num, vy: Num, w: Num, t: float, F1: Num, F2: Num, F3: Num
    ) -> tuple[Num, Num, Num]:
        # The rows of H(theta) (6) and H xi_dot = r omega (5).
        a1, a2, a3 = th + p1, th + p2, th + p3
        s1, s2, s3 = sin(a1), sin(a2), sin(a3)
        c1, c2, c3 = cos(a1), cos(a2), cos(a3)
        lw = l * w
        v1 = -s1 * vx + c1 * vy + lw
        v2 = -s2 * vx + c2 * vy + lw
        v3 = -s3 * vx + c3 * vy + lw
        f1 = F1 - kb1 * v1
        f2 = F2 - kb2 * v2
        f3 = F3 - kb3 * v3
        if friction:
            o1, o2, o3 = v1 * inv_r, v2 * inv_r, v3 * inv_r
            f1 = f1 - (tc * tanh(o1 * inv_eps) + bv1 * o1) * inv_r
            f2 = f2 - (tc * tanh(o2 * inv_eps) + bv2 * o2) * inv_r
            f3 = f3 - (tc * tanh(o3 * inv_eps) + bv3 * o3) * inv_r
        gx = -(s1 * f1 + s2 * f2 + s3 * f3)
        gy = c1 * f1 + c2 * f2 + c3 * f3
        gw = l * (f1 + f2 + f3)
        if h is not None:
            hx, hy, hw = h(x, y, th, vx, vy, w)
            if h_scale != 1.0:
                hx, hy, hw = h_scale * hx, h_scale * hy, h_scale * hw
            gx, gy, gw = gx + hx, gy + hy, gw + hw
        if d is not None:
            dx, dy, dw = d(t)
            gx, gy, gw = gx + dx, gy + dy, gw + dw
        if not payload:
            if slope:
                gx = gx + mgx
                gy = gy + mgy
            return (gx * inv_m, gy * inv_m, gw * inv_j)
        # Payload: the offset q = R(theta) c in the world frame (s1, c1 are sin, cos theta).
        qx = c1 * cx - s1 * cy
        qy = s1 * cx + c1 * cy
        if slope:
            gx = gx + mgx
            gy = gy + mgy
            gw = gw + (qx * mgy - qy * mgx)
        ww = mass * w * w
        ax = gx + ww * qx
        ay = gy + ww * qy
        th_dd = (gw - (qx * ay - qy * ax)) * inv_j
        return (ax * inv_m + qy * th_dd, ay * inv_m - qx * th_dd, th_dd)

    return accel


def substeps_for(dt: float, max_step: float, substeps: int | None = None) -> int:
    """Number of equal RK4 steps over ``dt``: ``max(substeps or 1, ceil(dt / max_step))``."""
    return max(math.ceil(dt / max_step - 1e-9), substeps or 1, 1)


def rk4(
    acc: Accel,
    state: tuple[Num, Num, Num, Num, Num, Num],
    t: float,
    F1: Num,
    F2: Num,
    F3: Num,
    h: float,
    n: int,
) -> tuple[tuple[Num, Num, Num, Num, Num, Num], float]:
    """``n`` classical RK4 steps of length ``h`` of ``(xi, xi_dot)`` from time ``t`` with
    the voltage part of the wheel force ``F`` held (zero-order hold).  Works on floats
    and on arrays of rows alike; returns the new state and time."""
    x, y, th, vx, vy, w = state
    h2 = 0.5 * h
    h6 = h / 6.0
    for _ in range(n):
        a1x, a1y, a1w = acc(x, y, th, vx, vy, w, t, F1, F2, F3)
        b2x = vx + h2 * a1x
        b2y = vy + h2 * a1y
        b2w = w + h2 * a1w
        tm = t + h2
        a2x, a2y, a2w = acc(x + h2 * vx, y + h2 * vy, th + h2 * w, b2x, b2y, b2w, tm, F1, F2, F3)
        b3x = vx + h2 * a2x
        b3y = vy + h2 * a2y
        b3w = w + h2 * a2w
        a3x, a3y, a3w = acc(x + h2 * b2x, y + h2 * b2y, th + h2 * b2w, b3x, b3y, b3w, tm, F1, F2, F3)
        b4x = vx + h * a3x
        b4y = vy + h * a3y
        b4w = w + h * a3w
        t = t + h
        a4x, a4y, a4w = acc(x + h * b3x, y + h * b3y, th + h * b3w, b4x, b4y, b4w, t, F1, F2, F3)
        x = x + h6 * (vx + 2.0 * (b2x + b3x) + b4x)
        y = y + h6 * (vy + 2.0 * (b2y + b3y) + b4y)
        th = th + h6 * (w + 2.0 * (b2w + b3w) + b4w)
        vx = vx + h6 * (a1x + 2.0 * (a2x + a3x) + a4x)
        vy = vy + h6 * (a1y + 2.0 * (a2y + a3y) + a4y)
        w = w + h6 * (a1w + 2.0 * (a2w + a3w) + a4w)
    return (x, y, th, vx, vy, w), t


def kinetic_energy(
    k: Any, th: Num, vx: Num, vy: Num, w: Num, cos: Callable[[Num], Num], sin: Callable[[Num], Num]
) -> Num:
    """``T = 1/2 m' |p_dot + theta_dot rho|^2 + 1/2 J_c theta_dot^2`` (the module
    docstring); ``1/2 xi_dot^T M xi_dot`` without a payload."""
    cx, cy = k.com
    c, s = cos(th), sin(th)
    qx = c * cx - s * cy
    qy = s * cx + c * cy
    ux = vx - w * qy
    uy = vy + w * qx
    return 0.5 * (k.mass * (ux * ux + uy * uy) + k.inertia * w * w)
