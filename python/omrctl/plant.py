"""Three-wheeled omnidirectional mobile robot (OMR) plant, paper Section 2.2.

The model is the compact dynamics (11) built from the inverse kinematics (5)-(6),
the momentum balances (8), the DC-motor law (9) and the no-slip condition (10)::

    M xi_ddot + (1/r^2) H^T I_b H xi_dot = (1/r) H^T I_a u + h(xi, xi_dot) + d(t)

with ``xi = [x_p, y_p, theta]``, ``M = diag(m, m, J)`` (12), ``I_a = diag(a_i)``
(ERRATA item 1: the paper prints ``diag[I_i]``), ``I_b = diag(b_i)`` and

    H(theta) row i = [-sin(theta + phi_i), cos(theta + phi_i), l],
    phi = (0, +2 pi/3, -2 pi/3)                                        (6)

``h`` is the unknown nonlinearity of Section 4 (replaceable) and ``d(t)`` an optional
external generalised force.  No voltage saturation is applied here: limiting ``u``
is the controller's job.

Written as wheel forces, the right-hand side is ``H^T f`` with
``f_i = tau_i / r = (a_i u_i - b_i omega_i) / r`` (9)-(10) and ``omega = H xi_dot / r`` (5).
That is the form the integrators below evaluate.

The scalar :class:`Plant` integrates on plain Python floats with :mod:`math`
(a 1 kHz, 20 s run is 80 000 right-hand-side evaluations; numpy small-array
overhead would dominate).  :class:`PlantBank` integrates N robots at once with numpy
for Monte Carlo studies.  Both use classical RK4 with the input held constant over
each control period (zero-order hold).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Generic, TypeVar

import numpy as np
import numpy.typing as npt

__all__ = [
    "PHI",
    "Vec3",
    "Vec3Like",
    "Nonlinearity",
    "Disturbance",
    "ArrayNonlinearity",
    "ArrayDisturbance",
    "PlantParams",
    "Plant",
    "PlantBank",
    "section4_h",
    "section4_h_array",
    "zero_h",
    "h_matrix",
    "h_matrix_inv",
    "wheel_speeds",
    "velocity_from_wheel_speeds",
    "SensorNoise",
    "WheelSpeedNoise",
    "DelayLine",
]

Vec3 = tuple[float, float, float]
"""A length-3 vector of Python floats, e.g. a pose ``(x_p, y_p, theta)``."""

FloatArray = npt.NDArray[np.float64]

Vec3Like = Sequence[float] | npt.NDArray[np.floating[Any]]
"""Accepted input for a length-3 vector: a sequence of floats or a numpy array."""

Nonlinearity = Callable[[Vec3, Vec3], Vec3]
"""``h(xi, xi_dot) -> (h1, h2, h3)``: unknown generalised force of (11)."""

Disturbance = Callable[[float], Vec3]
"""``d(t) -> (d1, d2, d3)``: external generalised force added to the right of (11)."""

ArrayNonlinearity = Callable[[FloatArray, FloatArray], FloatArray]
"""Vectorised ``h``: arrays ``(N, 3)``, ``(N, 3)`` -> ``(N, 3)`` (for :class:`PlantBank`)."""

ArrayDisturbance = Callable[[float], "npt.ArrayLike"]
"""Vectorised ``d(t)``: returns something broadcastable to ``(N, 3)``."""

PHI: Vec3 = (0.0, 2.0 * math.pi / 3.0, -2.0 * math.pi / 3.0)
"""Wheel placement angles phi_i of H(theta) in (6)."""

_SQ3_2 = math.sqrt(3.0) / 2.0


# --------------------------------------------------------------------------- params


def _vec3(v: float | Vec3Like, name: str) -> Vec3:
    if isinstance(v, (int, float)):
        f = float(v)
        return (f, f, f)
    t = tuple(float(x) for x in v)
    if len(t) != 3:
        raise ValueError(f"{name} must have length 3, got {len(t)}")
    return (t[0], t[1], t[2])


@dataclass(frozen=True)
class PlantParams:
    """Physical constants of (11)-(12); defaults are the paper's Section 4 values.

    Attributes:
        m: mass m [kg].
        J: moment of inertia J about the vertical axis [kg m^2].
        r: wheel radius r [m].
        l: distance l from the centre to each wheel [m].
        a: motor torque constants a_i of (9) [N m / V].
        b: motor back-EMF/viscous constants b_i of (9) [N m s / rad].
    """

    m: float = 10.0
    J: float = 0.5
    r: float = 0.05
    l: float = 0.4
    a: Vec3 = (0.2, 0.3, 0.4)
    b: Vec3 = (0.01, 0.015, 0.02)

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", _vec3(self.a, "a"))
        object.__setattr__(self, "b", _vec3(self.b, "b"))
        for name in ("m", "J", "r", "l"):
            value = float(getattr(self, name))
            object.__setattr__(self, name, value)
            if not (value > 0.0 and math.isfinite(value)):
                raise ValueError(f"{name} must be positive and finite, got {value}")
        for name in ("a", "b"):
            vals: Vec3 = getattr(self, name)
            if not all(v > 0.0 and math.isfinite(v) for v in vals):
                raise ValueError(f"{name} entries must be positive and finite, got {vals}")

    def scaled(self, factors: Mapping[str, float | Sequence[float]]) -> PlantParams:
        """Multiply named constants by given factors, e.g. ``{"m": 1.2, "a": (1, .9, 1.1)}``.

        Names are ``m, J, r, l`` (scalar factor) and ``a, b`` (scalar or length-3).
        """
        changes: dict[str, object] = {}
        for name, f in factors.items():
            if name in ("m", "J", "r", "l"):
                if not isinstance(f, (int, float)):
                    raise TypeError(f"factor for {name} must be a scalar")
                changes[name] = float(getattr(self, name)) * float(f)
            elif name in ("a", "b"):
                fv = _vec3(f, name)
                cur: Vec3 = getattr(self, name)
                changes[name] = (cur[0] * fv[0], cur[1] * fv[1], cur[2] * fv[2])
            else:
                raise KeyError(f"unknown plant parameter {name!r}")
        return replace(self, **changes)  # type: ignore[arg-type]

    def perturbed(
        self,
        rng: np.random.Generator | int | None = None,
        *,
        spread: float = 0.3,
        names: Iterable[str] = ("m", "J", "a", "b"),
    ) -> PlantParams:
        """Random copy for Monte Carlo: each named constant times ``U[1-spread, 1+spread]``.

        Every wheel's ``a_i`` and ``b_i`` gets its own factor.  By default the geometry
        ``r, l`` is left exact (``l`` enters the controller's known regressor ``Y_a`` of
        (23)); pass ``names=("m", "J", "r", "l", "a", "b")`` to perturb it as well.
        """
        if not 0.0 <= spread < 1.0:
            raise ValueError("spread must be in [0, 1)")
        gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        factors: dict[str, float | Sequence[float]] = {}
        for name in names:
            if name in ("a", "b"):
                factors[name] = tuple(gen.uniform(1.0 - spread, 1.0 + spread, 3).tolist())
            else:
                factors[name] = float(gen.uniform(1.0 - spread, 1.0 + spread))
        return self.scaled(factors)

    def mass_matrix(self) -> FloatArray:
        """M of (12)."""
        return np.diag([self.m, self.m, self.J])


# --------------------------------------------------------------------------- h(.)


def section4_h(xi: Vec3, xi_dot: Vec3) -> Vec3:
    """Section 4's unknown nonlinearity h(zeta, zeta_dot), zeta = xi.

    h1 = z2 z3 cos(z1 + dz1 + dz2 z3)
    h2 = sin(z1 + 2) z2 + z3 cos(z2 + dz1) + dz2 z3
    h3 = z1 dz2 z3 / (2 + sin(z1 dz2 + z3 + 2))

    :class:`Plant` recognises this function and evaluates it inline (same formulas).
    """
    z1, z2, z3 = xi
    d1, d2, _ = xi_dot
    return (
        z2 * z3 * math.cos(z1 + d1 + d2 * z3),
        math.sin(z1 + 2.0) * z2 + z3 * math.cos(z2 + d1) + d2 * z3,
        z1 * d2 * z3 / (2.0 + math.sin(z1 * d2 + z3 + 2.0)),
    )


def section4_h_array(xi: FloatArray, xi_dot: FloatArray) -> FloatArray:
    """Vectorised :func:`section4_h` on arrays of shape (N, 3)."""
    z1, z2, z3 = xi[:, 0], xi[:, 1], xi[:, 2]
    d1, d2 = xi_dot[:, 0], xi_dot[:, 1]
    out = np.empty_like(xi)
    out[:, 0] = z2 * z3 * np.cos(z1 + d1 + d2 * z3)
    out[:, 1] = np.sin(z1 + 2.0) * z2 + z3 * np.cos(z2 + d1) + d2 * z3
    out[:, 2] = z1 * d2 * z3 / (2.0 + np.sin(z1 * d2 + z3 + 2.0))
    return out


def zero_h(xi: Vec3, xi_dot: Vec3) -> Vec3:
    """h = 0 (the nominal model (11) without unmodelled terms)."""
    return (0.0, 0.0, 0.0)


# --------------------------------------------------------------------------- kinematics


def h_matrix(theta: float, l: float) -> FloatArray:
    """H(theta) of (6) as a 3x3 array."""
    return np.array(
        [[-math.sin(theta + p), math.cos(theta + p), l] for p in PHI], dtype=np.float64
    )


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
    vx, vy, w = float(xi_dot[0]), float(xi_dot[1]), float(xi_dot[2])
    s, c = math.sin(theta), math.cos(theta)
    s2, c2 = -0.5 * s + _SQ3_2 * c, -0.5 * c - _SQ3_2 * s  # theta + 2pi/3
    s3, c3 = -0.5 * s - _SQ3_2 * c, -0.5 * c + _SQ3_2 * s  # theta - 2pi/3
    lw = l * w
    return (
        (-s * vx + c * vy + lw) / r,
        (-s2 * vx + c2 * vy + lw) / r,
        (-s3 * vx + c3 * vy + lw) / r,
    )


def velocity_from_wheel_speeds(
    theta: float, omega: Vec3Like, r: float, l: float
) -> Vec3:
    """Forward kinematics xi_dot = r H^-1(theta) omega, Algorithm 1 line 4, using (7)."""
    o1, o2, o3 = float(omega[0]), float(omega[1]), float(omega[2])
    s, c = math.sin(theta), math.cos(theta)
    s2, c2 = -0.5 * s + _SQ3_2 * c, -0.5 * c - _SQ3_2 * s
    s3, c3 = -0.5 * s - _SQ3_2 * c, -0.5 * c + _SQ3_2 * s
    k = 2.0 * r / 3.0
    return (
        -k * (s * o1 + s2 * o2 + s3 * o3),
        k * (c * o1 + c2 * o2 + c3 * o3),
        k * (o1 + o2 + o3) / (2.0 * l),
    )


# --------------------------------------------------------------------------- scalar plant

_AccelFn = Callable[
    [float, float, float, float, float, float, float, float, float, float], Vec3
]


def _make_accel(
    p: PlantParams, h: Nonlinearity | None, d: Disturbance | None
) -> _AccelFn:
    """Build xi_ddot = M^-1 [H^T f + h + d] of (11) as a closure over float constants.

    The returned function takes ``(x, y, th, vx, vy, w, t, F1, F2, F3)`` where
    ``F_i = a_i u_i / r`` is the (held) voltage part of the wheel force.
    """
    inv_m = 1.0 / p.m
    inv_j = 1.0 / p.J
    l = p.l
    inv_r = 1.0 / p.r
    # b_i omega_i / r = (b_i / r^2) (H xi_dot)_i
    kb1, kb2, kb3 = (bi * inv_r * inv_r for bi in p.b)
    sq = _SQ3_2
    cos, sin = math.cos, math.sin

    if h is section4_h and d is None:

        def accel(
            x: float, y: float, th: float, vx: float, vy: float, w: float,
            t: float, F1: float, F2: float, F3: float,
        ) -> Vec3:
            s = sin(th)
            c = cos(th)
            s2 = -0.5 * s + sq * c
            c2 = -0.5 * c - sq * s
            s3 = -0.5 * s - sq * c
            c3 = -0.5 * c + sq * s
            lw = l * w
            f1 = F1 - kb1 * (-s * vx + c * vy + lw)
            f2 = F2 - kb2 * (-s2 * vx + c2 * vy + lw)
            f3 = F3 - kb3 * (-s3 * vx + c3 * vy + lw)
            vyth = vy * th
            h1 = y * th * cos(x + vx + vyth)
            h2 = sin(x + 2.0) * y + th * cos(y + vx) + vyth
            h3 = x * vyth / (2.0 + sin(x * vy + th + 2.0))
            return (
                (h1 - s * f1 - s2 * f2 - s3 * f3) * inv_m,
                (h2 + c * f1 + c2 * f2 + c3 * f3) * inv_m,
                (h3 + l * (f1 + f2 + f3)) * inv_j,
            )

        return accel

    if h is None or h is zero_h:
        h_fn: Nonlinearity | None = None
    else:
        h_fn = h

    def accel_generic(
        x: float, y: float, th: float, vx: float, vy: float, w: float,
        t: float, F1: float, F2: float, F3: float,
    ) -> Vec3:
        s = sin(th)
        c = cos(th)
        s2 = -0.5 * s + sq * c
        c2 = -0.5 * c - sq * s
        s3 = -0.5 * s - sq * c
        c3 = -0.5 * c + sq * s
        lw = l * w
        f1 = F1 - kb1 * (-s * vx + c * vy + lw)
        f2 = F2 - kb2 * (-s2 * vx + c2 * vy + lw)
        f3 = F3 - kb3 * (-s3 * vx + c3 * vy + lw)
        gx = -s * f1 - s2 * f2 - s3 * f3
        gy = c * f1 + c2 * f2 + c3 * f3
        gw = l * (f1 + f2 + f3)
        if h_fn is not None:
            h1, h2, h3 = h_fn((x, y, th), (vx, vy, w))
            gx += h1
            gy += h2
            gw += h3
        if d is not None:
            d1, d2, d3 = d(t)
            gx += d1
            gy += d2
            gw += d3
        return (gx * inv_m, gy * inv_m, gw * inv_j)

    return accel_generic


class Plant:
    """Single OMR, state (xi, xi_dot), integrated with RK4 under zero-order hold.

    Args:
        params: physical constants (Section 4 defaults).
        h: unknown nonlinearity of (11); ``None`` for h = 0.  The default
            :func:`section4_h` is evaluated inline for speed.
        disturbance: optional external force ``d(t)`` added to (11).
        xi0, xi_dot0: initial pose [m, m, rad] and velocity [m/s, m/s, rad/s].
        t0: initial time [s].
        max_step: upper bound on the internal RK4 step [s] (default 1 ms).
    """

    __slots__ = (
        "params", "h", "disturbance", "max_step", "t",
        "_x", "_y", "_th", "_vx", "_vy", "_w", "_accel", "_ka",
    )

    def __init__(
        self,
        params: PlantParams | None = None,
        *,
        h: Nonlinearity | None = section4_h,
        disturbance: Disturbance | None = None,
        xi0: Vec3Like = (0.0, 0.0, 0.0),
        xi_dot0: Vec3Like = (0.0, 0.0, 0.0),
        t0: float = 0.0,
        max_step: float = 1e-3,
    ) -> None:
        if not max_step > 0.0:
            raise ValueError("max_step must be positive")
        self.params: PlantParams = params if params is not None else PlantParams()
        self.h: Nonlinearity | None = h
        self.disturbance: Disturbance | None = disturbance
        self.max_step: float = float(max_step)
        self._accel: _AccelFn = _make_accel(self.params, h, disturbance)
        inv_r = 1.0 / self.params.r
        a = self.params.a
        self._ka: Vec3 = (a[0] * inv_r, a[1] * inv_r, a[2] * inv_r)
        self.t: float = 0.0
        self._x = self._y = self._th = 0.0
        self._vx = self._vy = self._w = 0.0
        self.reset(xi0, xi_dot0, t0)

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
        """(1/2) xi_dot^T M xi_dot; non-increasing when u = 0, h = 0, d = 0."""
        p = self.params
        return 0.5 * (p.m * (self._vx**2 + self._vy**2) + p.J * self._w**2)

    def acceleration(self, u: Vec3Like) -> Vec3:
        """xi_ddot from (11) at the current state and time for input u [V]."""
        ka = self._ka
        return self._accel(
            self._x, self._y, self._th, self._vx, self._vy, self._w, self.t,
            ka[0] * float(u[0]), ka[1] * float(u[1]), ka[2] * float(u[2]),
        )

    def advance(self, u: Vec3Like, dt: float, substeps: int | None = None) -> None:
        """Integrate (11) over [t, t + dt] with u held constant (zero-order hold).

        Classical RK4 with ``n = max(substeps or 1, ceil(dt / max_step))`` equal
        internal steps.  ``u`` should be Python floats for speed (numpy scalars work
        but are slower).
        """
        n = int(math.ceil(dt / self.max_step - 1e-9))
        if substeps is not None and substeps > n:
            n = substeps
        if n < 1:
            n = 1
        h = dt / n
        h2 = 0.5 * h
        h6 = h / 6.0
        ka = self._ka
        F1 = ka[0] * u[0]
        F2 = ka[1] * u[1]
        F3 = ka[2] * u[2]
        acc = self._accel
        x, y, th = self._x, self._y, self._th
        vx, vy, w = self._vx, self._vy, self._w
        t = self.t
        for _ in range(n):
            a1x, a1y, a1w = acc(x, y, th, vx, vy, w, t, F1, F2, F3)
            b2x = vx + h2 * a1x
            b2y = vy + h2 * a1y
            b2w = w + h2 * a1w
            th2 = t + h2
            a2x, a2y, a2w = acc(
                x + h2 * vx, y + h2 * vy, th + h2 * w, b2x, b2y, b2w, th2, F1, F2, F3
            )
            b3x = vx + h2 * a2x
            b3y = vy + h2 * a2y
            b3w = w + h2 * a2w
            a3x, a3y, a3w = acc(
                x + h2 * b2x, y + h2 * b2y, th + h2 * b2w, b3x, b3y, b3w, th2, F1, F2, F3
            )
            b4x = vx + h * a3x
            b4y = vy + h * a3y
            b4w = w + h * a3w
            t = t + h
            a4x, a4y, a4w = acc(
                x + h * b3x, y + h * b3y, th + h * b3w, b4x, b4y, b4w, t, F1, F2, F3
            )
            x += h6 * (vx + 2.0 * (b2x + b3x) + b4x)
            y += h6 * (vy + 2.0 * (b2y + b3y) + b4y)
            th += h6 * (w + 2.0 * (b2w + b3w) + b4w)
            vx += h6 * (a1x + 2.0 * (a2x + a3x) + a4x)
            vy += h6 * (a1y + 2.0 * (a2y + a3y) + a4y)
            w += h6 * (a1w + 2.0 * (a2w + a3w) + a4w)
        self._x, self._y, self._th = x, y, th
        self._vx, self._vy, self._w = vx, vy, w
        self.t = t


# --------------------------------------------------------------------------- vectorised bank


@dataclass
class PlantBank:
    """N independent OMRs integrated together (numpy, RK4, zero-order hold).

    State arrays ``xi`` and ``xi_dot`` have shape (N, 3).  Each robot can have its own
    :class:`PlantParams` (e.g. from :meth:`PlantParams.perturbed`).

    Args:
        params: one parameter set per robot (length N), or a single set for all.
        n: number of robots when ``params`` is a single set.
        h: vectorised nonlinearity (``None`` for h = 0); default :func:`section4_h_array`.
        disturbance: ``d(t)`` returning something broadcastable to (N, 3).
        max_step: upper bound on the internal RK4 step [s].
    """

    params: Sequence[PlantParams] | PlantParams = field(default_factory=PlantParams)
    n: int | None = None
    h: ArrayNonlinearity | None = section4_h_array
    disturbance: ArrayDisturbance | None = None
    max_step: float = 1e-3
    t: float = 0.0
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
        self.n = len(plist)
        self.params = tuple(plist)
        self._inv_m = np.array([1.0 / p.m for p in plist])
        self._inv_j = np.array([1.0 / p.J for p in plist])
        self._l = np.array([p.l for p in plist])
        self._r = np.array([p.r for p in plist])
        self._ka = np.array([[ai / p.r for ai in p.a] for p in plist])
        self._kb = np.array([[bi / p.r**2 for bi in p.b] for p in plist])
        self._phi = np.asarray(PHI)
        self.xi = np.zeros((self.n, 3))
        self.xi_dot = np.zeros((self.n, 3))

    def reset(
        self, xi0: npt.ArrayLike = 0.0, xi_dot0: npt.ArrayLike = 0.0, t0: float = 0.0
    ) -> None:
        """Set all states; inputs broadcast to (N, 3)."""
        shape = (int(self.n or 1), 3)
        self.xi = np.array(np.broadcast_to(np.asarray(xi0, dtype=np.float64), shape))
        self.xi_dot = np.array(np.broadcast_to(np.asarray(xi_dot0, dtype=np.float64), shape))
        self.t = float(t0)

    def acceleration_of(
        self, xi: FloatArray, xi_dot: FloatArray, force_u: FloatArray, t: float
    ) -> FloatArray:
        """xi_ddot of (11) for all robots; ``force_u = a_i u_i / r`` per wheel, (N, 3)."""
        ang = xi[:, 2:3] + self._phi  # (N, 3)
        sn = np.sin(ang)
        cs = np.cos(ang)
        lw = (self._l * xi_dot[:, 2])[:, None]
        v = -sn * xi_dot[:, 0:1] + cs * xi_dot[:, 1:2] + lw  # H xi_dot, (N, 3)
        f = force_u - self._kb * v  # wheel forces f_i = tau_i / r
        g = np.empty_like(xi)
        g[:, 0] = -(sn * f).sum(axis=1)
        g[:, 1] = (cs * f).sum(axis=1)
        g[:, 2] = self._l * f.sum(axis=1)
        if self.h is not None:
            g += self.h(xi, xi_dot)
        if self.disturbance is not None:
            g += np.asarray(self.disturbance(t), dtype=np.float64)
        g[:, 0] *= self._inv_m
        g[:, 1] *= self._inv_m
        g[:, 2] *= self._inv_j
        return g

    def wheel_speeds(self) -> FloatArray:
        """omega = r^-1 H xi_dot (5) for all robots, (N, 3)."""
        ang = self.xi[:, 2:3] + self._phi
        v = (
            -np.sin(ang) * self.xi_dot[:, 0:1]
            + np.cos(ang) * self.xi_dot[:, 1:2]
            + (self._l * self.xi_dot[:, 2])[:, None]
        )
        omega: FloatArray = v / self._r[:, None]
        return omega

    def advance(self, u: npt.ArrayLike, dt: float, substeps: int | None = None) -> None:
        """RK4 over [t, t + dt] with u (shape (N, 3) or (3,)) held constant."""
        n = max(int(math.ceil(dt / self.max_step - 1e-9)), substeps or 1, 1)
        h = dt / n
        fu = self._ka * np.asarray(u, dtype=np.float64)
        x, v, t = self.xi, self.xi_dot, self.t
        acc = self.acceleration_of
        for _ in range(n):
            k1v = acc(x, v, fu, t)
            v2 = v + 0.5 * h * k1v
            k2v = acc(x + 0.5 * h * v, v2, fu, t + 0.5 * h)
            v3 = v + 0.5 * h * k2v
            k3v = acc(x + 0.5 * h * v2, v3, fu, t + 0.5 * h)
            v4 = v + h * k3v
            k4v = acc(x + h * v3, v4, fu, t + h)
            x = x + (h / 6.0) * (v + 2.0 * (v2 + v3) + v4)
            v = v + (h / 6.0) * (k1v + 2.0 * (k2v + k3v) + k4v)
            t = t + h
        self.xi, self.xi_dot, self.t = x, v, t


# --------------------------------------------------------------------------- sensing


class SensorNoise:
    """Additive white Gaussian noise on the measured pose and velocity.

    ``noise(xi, xi_dot) -> (xi_meas, xi_dot_meas)``; standard deviations per axis
    (scalars broadcast).  Fits ``simulate(..., noise=SensorNoise(...))``.
    """

    def __init__(
        self,
        sigma_xi: float | Vec3Like = 0.0,
        sigma_xi_dot: float | Vec3Like = 0.0,
        seed: int | np.random.Generator | None = None,
        block: int = 4096,
    ) -> None:
        self.sigma_xi = _vec3(sigma_xi, "sigma_xi")
        self.sigma_xi_dot = _vec3(sigma_xi_dot, "sigma_xi_dot")
        self._rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self._block = int(block)
        self._buf: list[list[float]] = []
        self._i = 0
        self._scale = np.array(self.sigma_xi + self.sigma_xi_dot)

    def _draw(self) -> list[float]:
        if self._i >= len(self._buf):
            self._buf = (self._rng.standard_normal((self._block, 6)) * self._scale).tolist()
            self._i = 0
        row = self._buf[self._i]
        self._i += 1
        return row

    def __call__(self, xi: Vec3, xi_dot: Vec3) -> tuple[Vec3, Vec3]:
        n = self._draw()
        return (
            (xi[0] + n[0], xi[1] + n[1], xi[2] + n[2]),
            (xi_dot[0] + n[3], xi_dot[1] + n[4], xi_dot[2] + n[5]),
        )


class WheelSpeedNoise:
    """Encoder path of Algorithm 1 (lines 2-4): noisy wheel speeds mapped back.

    The measured velocity is ``r H^-1(theta) (omega + n)`` with
    ``omega = r^-1 H xi_dot`` (5) and ``n ~ N(0, sigma_omega^2)`` per wheel [rad/s];
    the pose is passed through (optionally with its own noise ``sigma_xi``).
    """

    def __init__(
        self,
        params: PlantParams | None = None,
        sigma_omega: float | Vec3Like = 0.0,
        sigma_xi: float | Vec3Like = 0.0,
        seed: int | np.random.Generator | None = None,
    ) -> None:
        p = params if params is not None else PlantParams()
        self.r, self.l = p.r, p.l
        self._inner = SensorNoise(sigma_xi, sigma_omega, seed)

    def __call__(self, xi: Vec3, xi_dot: Vec3) -> tuple[Vec3, Vec3]:
        omega = wheel_speeds(xi[2], xi_dot, self.r, self.l)
        xi_m, omega_m = self._inner(xi, omega)
        return xi_m, velocity_from_wheel_speeds(xi[2], omega_m, self.r, self.l)


_T = TypeVar("_T")


class DelayLine(Generic[_T]):
    """Fixed delay of ``steps`` samples: ``push(x)`` returns the value pushed
    ``steps`` calls earlier (the first value is repeated until the line fills).

    ``DelayLine(1)`` is the one-sample measurement delay of a sampled loop.
    """

    def __init__(self, steps: int) -> None:
        if steps < 0:
            raise ValueError("steps must be >= 0")
        self.steps = int(steps)
        self._buf: list[_T] = []
        self._i = 0

    def push(self, x: _T) -> _T:
        if self.steps == 0:
            return x
        if not self._buf:
            self._buf = [x] * self.steps
        out = self._buf[self._i]
        self._buf[self._i] = x
        self._i = (self._i + 1) % self.steps
        return out
