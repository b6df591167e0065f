"""A safe excitation profile for identification: ``omrctl identify plan``.

Each wheel gets its own voltage signal over a stated band ``[f_lo, f_hi]``:

* ``multisine``: a sum of sines on the lines ``k / T`` of the band, the lines shared out
  between the wheels in turn (wheel i takes every third line), so the three inputs are
  orthogonal over the profile and a_i, b_i of each wheel are separated; random phases
  (seeded) keep the crest factor moderate.
* ``prbs``: a random binary ±1 signal per wheel on a clock of ``1 / (2.5 f_hi)``; its
  power lies between about ``1 / T`` and ``f_hi``.

Both start and end with a cosine ramp (``ramp_s``) and have zero mean, so the robot
starts and ends near rest and, on (11), its net displacement ``G(0) int u dt`` is zero.

**Safety.**  The amplitude is the largest (up to ``u_max``, to within 3 %, found by
rescaling with the bounds' ratios) for which a simulation of the described robot on
plant (11) keeps every wheel's force ``f_i = (a_i u_i - b_i omega_i) / r``
below ``margin`` times the traction limit (:func:`wheel_force_limit`) and the robot
within ``radius`` of its start.  The final profile is simulated once more and refused
if it breaks either bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..._omrctl import GRAVITY, RobotModel
from ...core._typing import FloatArray
from ...core.defaults import RATE_HZ
from ...world.plant import Plant, PlantParams
from ...world.plant.params import RobotConstants

__all__ = ["DEFAULT_MU", "GRAVITY", "PlanReport", "PlanSpec", "plan", "simulate_profile", "wheel_force_limit"]

DEFAULT_MU = 0.5
"""Default floor friction coefficient the plan assumes (rubber rollers on a dusty floor
are 0.5-0.8; the default is on the safe side)."""

Kind = Literal["multisine", "prbs"]


def wheel_force_limit(robot: RobotConstants, mu: float) -> float:
    """The largest rim force every wheel can transmit without slipping [N] on a floor of
    ``mu``: the smallest wheel grip of :meth:`omrctl.RobotModel.grip_force`, ``mu`` times
    the wheel's share of m g (``mu m g / 3`` for a robot that states no load shares)."""
    model = robot if isinstance(robot, RobotModel) else RobotModel(robot.m, robot.J, robot.r, robot.l, robot.a, robot.b)
    return float(min(model.replace(mu=float(mu)).grip_force))


@dataclass(frozen=True)
class PlanSpec:
    """What the profile must be (see the module docstring); units s, Hz, V, m."""

    duration: float = 10.0
    rate_hz: float = RATE_HZ
    band: tuple[float, float] = (0.2, 3.0)
    kind: Kind = "multisine"
    radius: float = 1.0
    mu: float = DEFAULT_MU
    margin: float = 0.7
    u_max: float = 12.0
    ramp_s: float = 0.5
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("duration", "rate_hz", "radius", "mu", "u_max"):
            v = getattr(self, name)
            if not (v > 0.0 and math.isfinite(v)):
                raise ValueError(f"{name} must be positive and finite, got {v!r}")
        lo, hi = self.band
        if not (0.0 < lo < hi < 0.5 * self.rate_hz):
            raise ValueError(f"band must satisfy 0 < f_lo < f_hi < rate / 2, got {self.band}")
        if lo * self.duration < 1.0:
            raise ValueError(f"band: f_lo = {lo:g} Hz needs at least {1.0 / lo:g} s (duration {self.duration:g} s)")
        if not 0.0 < self.margin <= 1.0:
            raise ValueError(f"margin must be in (0, 1], got {self.margin!r}")
        if self.kind not in ("multisine", "prbs"):
            raise ValueError(f"kind must be multisine or prbs, got {self.kind!r}")
        if not 0.0 <= self.ramp_s < 0.25 * self.duration:
            raise ValueError(f"ramp_s must be in [0, duration / 4), got {self.ramp_s!r}")


@dataclass(frozen=True)
class PlanReport:
    """The profile's amplitude and what the check simulation found."""

    amplitude: float
    max_force: float
    force_limit: float
    max_radius: float
    max_abs_u: float


def _unit_signals(spec: PlanSpec) -> tuple[FloatArray, FloatArray]:
    n = round(spec.duration * spec.rate_hz)
    t = np.arange(n + 1) / spec.rate_hz
    rng = np.random.default_rng(spec.seed)
    u = np.zeros((t.size, 3))
    lo, hi = spec.band
    if spec.kind == "multisine":
        lines = np.arange(math.ceil(lo * spec.duration), math.floor(hi * spec.duration) + 1) / spec.duration
        for i in range(3):
            f = lines[i::3]
            ph = rng.uniform(0.0, 2.0 * math.pi, f.size)
            u[:, i] = np.sin(2.0 * math.pi * f[None, :] * t[:, None] + ph[None, :]).sum(axis=1)
    else:
        clock = max(1, round(spec.rate_hz / (2.5 * hi)))
        bits = rng.choice([-1.0, 1.0], size=(t.size // clock + 1, 3))
        u = np.asarray(np.repeat(bits, clock, axis=0)[: t.size], dtype=np.float64)
    taper = np.ones_like(t)
    if spec.ramp_s > 0.0:
        ramp = np.clip(np.minimum(t, t[-1] - t) / spec.ramp_s, 0.0, 1.0)
        taper = 0.5 - 0.5 * np.cos(math.pi * ramp)
    # zero mean after the taper, and still zero at the ends: taper (x - c), c = mean(taper x) / mean(taper)
    u = taper[:, None] * (u - (taper[:, None] * u).mean(axis=0) / taper.mean())
    u /= np.abs(u).max()
    return t, u


def simulate_profile(robot: RobotConstants, t: FloatArray, u: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The robot's pose (n, 3) and wheel forces (n, 3) [N] under the voltages ``u`` on
    plant (11) without h, from rest at the origin."""
    p = PlantParams.of(robot)
    plant = Plant(p, h=None)
    xi = np.zeros((t.size, 3))
    force = np.zeros((t.size, 3))
    a, b = np.asarray(p.a), np.asarray(p.b)
    for k in range(t.size):
        xi[k] = plant.xi
        force[k] = (a * u[k] - b * np.asarray(plant.wheel_speeds())) / p.r
        if k + 1 < t.size:
            plant.advance(u[k].tolist(), float(t[k + 1] - t[k]))
    return xi, force


def _check(robot: RobotConstants, spec: PlanSpec, t: FloatArray, u: FloatArray) -> PlanReport:
    xi, force = simulate_profile(robot, t, u)
    return PlanReport(
        amplitude=float(np.abs(u).max()),
        max_force=float(np.abs(force).max()),
        force_limit=wheel_force_limit(robot, spec.mu),
        max_radius=float(np.hypot(xi[:, 0], xi[:, 1]).max()),
        max_abs_u=float(np.abs(u).max()),
    )


def plan(robot: RobotConstants, spec: PlanSpec) -> tuple[FloatArray, FloatArray, PlanReport]:
    """The profile ``(t, u)`` and its check for ``robot`` (the module docstring).  Raises
    ``ValueError`` if no amplitude keeps the bounds (it would be below 1 % of u_max)."""
    t, unit = _unit_signals(spec)
    amp, best = spec.u_max, None
    for _ in range(12):
        rep = _check(robot, spec, t, amp * unit)
        ratio = min(spec.margin * rep.force_limit / rep.max_force, spec.radius / rep.max_radius)
        if ratio >= 1.0 and (best is None or amp > best[0]):
            best = (amp, rep)
            if amp >= spec.u_max or ratio < 1.03:
                break
        # the bounds scale about linearly with the amplitude: aim just inside them
        amp = min(spec.u_max, 0.99 * amp * ratio)
        if amp < 0.01 * spec.u_max:
            break
    if best is not None:
        return t, best[0] * unit, best[1]
    raise ValueError(
        f"no safe amplitude: the traction limit ({wheel_force_limit(robot, spec.mu):.3g} N at mu = {spec.mu:g}) or "
        f"the radius ({spec.radius:g} m) needs less than {amp:.3g} V; raise --radius or f_lo"
    )
