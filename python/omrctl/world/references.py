"""Reference trajectories xi_d(t) = [x_d, y_d, theta_d] with analytic derivatives.

Each reference is a frozen dataclass; calling it at time t returns
``(xi_d, xi_d_dot, xi_d_ddot)`` as three tuples of 3 Python floats, which is what
the tracking error (13) ``e = xi - xi_d`` and the s-dynamics term psi of (23)
(docs/errata.md, item 3: it contains ``-xi_d_ddot``) need.

* :class:`Circle` -- Section 4's ``zeta_d = 0.5 [cos 0.4t, sin 0.4t, 0]``.
* :class:`FigureEight` -- lemniscate of Gerono, heading fixed or following the tangent.
* :class:`LineWithHeading` -- constant-speed straight line with a C2 heading change.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from .plant import Vec3

__all__ = [
    "RefSample",
    "Reference",
    "Circle",
    "FigureEight",
    "LineWithHeading",
    "sample_reference",
    "smootherstep",
]

RefSample = tuple[Vec3, Vec3, Vec3]
"""``(xi_d, xi_d_dot, xi_d_ddot)`` at one instant."""

FloatArray = npt.NDArray[np.float64]


@runtime_checkable
class Reference(Protocol):
    """Anything callable as ``ref(t) -> (xi_d, xi_d_dot, xi_d_ddot)``."""

    def __call__(self, t: float) -> RefSample: ...


def sample_reference(reference: Reference, t: npt.ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Evaluate ``reference`` on a time grid; returns three arrays of shape (n, 3)."""
    ts = np.asarray(t, dtype=np.float64).reshape(-1)
    out = np.empty((3, ts.size, 3))
    for k, tk in enumerate(ts.tolist()):
        p, v, a = reference(tk)
        out[0, k] = p
        out[1, k] = v
        out[2, k] = a
    return out[0], out[1], out[2]


@dataclass(frozen=True)
class Circle:
    """Circle of the paper's Section 4: ``xi_d = [c_x + R cos(w t + phase),
    c_y + R sin(w t + phase), heading]``.

    Defaults give exactly ``0.5 [cos 0.4t, sin 0.4t, 0]``.

    Attributes:
        radius: R [m].
        omega: angular rate w [rad/s] (negative runs clockwise).
        center: (c_x, c_y) [m].
        phase: initial angle [rad].
        heading: constant desired heading theta_d [rad].
    """

    radius: float = 0.5
    omega: float = 0.4
    center: tuple[float, float] = (0.0, 0.0)
    phase: float = 0.0
    heading: float = 0.0

    def __call__(self, t: float) -> RefSample:
        R, w = self.radius, self.omega
        ang = w * t + self.phase
        c = math.cos(ang)
        s = math.sin(ang)
        rw = R * w
        rw2 = rw * w
        return (
            (self.center[0] + R * c, self.center[1] + R * s, self.heading),
            (-rw * s, rw * c, 0.0),
            (-rw2 * c, -rw2 * s, 0.0),
        )


@dataclass(frozen=True)
class FigureEight:
    """Lemniscate of Gerono: ``x = c_x + a sin(w t)``, ``y = c_y + (b/2) sin(2 w t)``.

    ``heading="fixed"`` holds ``theta_d = heading0``.  ``heading="tangent"`` makes the
    heading follow the direction of travel, ``theta_d = atan2(y_dot, x_dot) +
    heading0``, lifted continuously: the velocity ``(a w cos wt, b w cos 2wt)`` never
    points along ``(0, sign(b w))`` (where ``x_dot = 0``, ``y_dot = -b w``), so the
    atan2 branch cut is put there.  The lifted tangent angle starts at
    ``atan2(b, a)`` (for ``a, b, w > 0``) and stays within an interval shorter than
    2 pi; it is periodic.  The speed never vanishes, so the heading's derivatives
    (from x_dot..x_dddot) are bounded.

    Attributes:
        a: half-width along x [m].
        b: full height parameter along y [m] (peak |y - c_y| is b/2); defaults to a.
        omega: rate w [rad/s]; one figure-eight takes 2 pi / w seconds.
        center: (c_x, c_y) [m].
        heading: ``"fixed"`` or ``"tangent"``.
        heading0: fixed heading, or offset added to the tangent angle [rad].
    """

    a: float = 0.5
    b: float | None = None
    omega: float = 0.4
    center: tuple[float, float] = (0.0, 0.0)
    heading: Literal["fixed", "tangent"] = "fixed"
    heading0: float = 0.0

    def __post_init__(self) -> None:
        if self.heading not in ("fixed", "tangent"):
            raise ValueError("heading must be 'fixed' or 'tangent'")
        if self.a == 0.0 or self.omega == 0.0 or (self.b is not None and self.b == 0.0):
            if self.heading == "tangent":
                raise ValueError("tangent heading needs nonzero a, b and omega")

    def __call__(self, t: float) -> RefSample:
        a = self.a
        b = a if self.b is None else self.b
        w = self.omega
        s1, c1 = math.sin(w * t), math.cos(w * t)
        s2, c2 = math.sin(2.0 * w * t), math.cos(2.0 * w * t)
        hb = 0.5 * b
        x = self.center[0] + a * s1
        y = self.center[1] + hb * s2
        xd = a * w * c1
        yd = b * w * c2
        xdd = -a * w * w * s1
        ydd = -2.0 * b * w * w * s2
        if self.heading == "fixed":
            return (x, y, self.heading0), (xd, yd, 0.0), (xdd, ydd, 0.0)
        xddd = -a * w**3 * c1
        yddd = -4.0 * b * w**3 * c2
        # continuous lift of atan2(yd, xd): branch cut along the never-attained
        # direction (0, sign(b w)); rotate by c so that direction maps to angle pi.
        c = -math.pi / 2.0 if b * w > 0.0 else math.pi / 2.0
        cc, sc = math.cos(c), math.sin(c)
        th = c + math.atan2(yd * cc - xd * sc, xd * cc + yd * sc)
        num = xd * ydd - yd * xdd
        den = xd * xd + yd * yd
        num_d = xd * yddd - yd * xddd
        den_d = 2.0 * (xd * xdd + yd * ydd)
        thd = num / den
        thdd = (num_d * den - num * den_d) / (den * den)
        return (x, y, th + self.heading0), (xd, yd, thd), (xdd, ydd, thdd)


def smootherstep(s: float) -> tuple[float, float, float]:
    """Quintic smoothstep S(s) = 6s^5 - 15s^4 + 10s^3 on [0, 1] (clamped outside),
    with S' and S''.  S' and S'' vanish at both ends, so a ramp built on it is C2."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    s2 = s * s
    one_m = 1.0 - s
    return (
        s2 * s * (10.0 + s * (6.0 * s - 15.0)),
        30.0 * s2 * one_m * one_m,
        60.0 * s * one_m * (1.0 - 2.0 * s),
    )


@dataclass(frozen=True)
class LineWithHeading:
    """Straight line at constant speed with a smooth heading change.

    ``p_d(t) = start + speed t [cos(direction), sin(direction)]`` and
    ``theta_d(t) = heading_start + (heading_end - heading_start) S((t - t_turn) / T)``
    with the quintic :func:`smootherstep` S, so theta_d is C2 (xi_d_ddot continuous).

    Attributes:
        start: (x, y) at t = 0 [m].
        direction: direction of travel in the world frame [rad].
        speed: constant speed [m/s].
        heading_start, heading_end: heading before and after the turn [rad].
        t_turn: time the heading change starts [s].
        turn_duration: T, duration of the heading change [s] (> 0).
    """

    start: tuple[float, float] = (0.0, 0.0)
    direction: float = 0.0
    speed: float = 0.1
    heading_start: float = 0.0
    heading_end: float = math.pi / 2.0
    t_turn: float = 5.0
    turn_duration: float = 5.0

    def __post_init__(self) -> None:
        if not self.turn_duration > 0.0:
            raise ValueError("turn_duration must be positive")

    def __call__(self, t: float) -> RefSample:
        cd, sd = math.cos(self.direction), math.sin(self.direction)
        v = self.speed
        T = self.turn_duration
        S, dS, ddS = smootherstep((t - self.t_turn) / T)
        dh = self.heading_end - self.heading_start
        return (
            (self.start[0] + v * t * cd, self.start[1] + v * t * sd, self.heading_start + dh * S),
            (v * cd, v * sd, dh * dS / T),
            (0.0, 0.0, dh * ddS / (T * T)),
        )
