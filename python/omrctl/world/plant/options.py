"""Unmodelled dynamics beyond the paper's model (11): named plant options.

The paper's own unknown term h is small on its paths (a computed-torque law that ignores
it loses about 1 % in IAE), so it cannot show what the fuzzy approximation buys.  These
options add substantial dynamics the controller does not know, each on its own or
together, in both the scalar :class:`~omrctl.world.plant.Plant` and the vectorised
:class:`~omrctl.world.plant.PlantBank` (one description, :mod:`omrctl.world.plant.dynamics`):

* :class:`WheelFriction`: Coulomb plus extra viscous friction at each wheel rim,
  ``tau_i = -tau_c tanh(omega_i / omega_eps) - b_v,i omega_i``;
* :class:`Payload`: a rigid body fixed on the chassis with its centre of mass off the
  wheel centre, which couples translation and rotation (the equations are in
  :mod:`omrctl.world.plant.dynamics`);
* :class:`Slope`: the floor tilted, so gravity pulls along a world direction;
* ``h_scale``: Section 4's h (or the plant's own h) multiplied by a factor.

``PlantOptions()`` (all off) is the paper's plant exactly: the same operations in the
same order, so trajectories are bit for bit those without options.
:meth:`PlantOptions.harder` is the set the evaluation uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...core._typing import Vec3
from .params import vec3

__all__ = ["WheelFriction", "Payload", "Slope", "PlantOptions"]


def _finite(name: str, value: float, *, positive: bool = False, nonnegative: bool = False) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    if positive and not v > 0.0:
        raise ValueError(f"{name} must be positive, got {v}")
    if nonnegative and not v >= 0.0:
        raise ValueError(f"{name} must be >= 0, got {v}")
    return v


@dataclass(frozen=True)
class WheelFriction:
    """Rim friction of each wheel, on top of the motor's own b_i of (9).

    The torque at wheel i is ``-coulomb tanh(omega_i / omega_eps) - viscous_i omega_i``
    with ``omega = r^-1 H xi_dot`` (5); it enters (11) as the rim force ``tau_i / r``.
    ``tanh`` is a smooth Coulomb law: within ``|omega| < omega_eps`` it is viscous with
    slope ``coulomb / omega_eps``.  Defaults: ``coulomb = 0.08 N m`` (a few per cent of a
    motor's 12 V stall torque, 2.4-4.8 N m, and about the torque ``b_i omega`` of (9) at
    the circle's 0.2 m/s), ``viscous = 3 b_i`` of the paper's motors, ``omega_eps =
    0.5 rad/s`` (the wheels turn at 4 rad/s on the circle).

    Attributes:
        coulomb: tau_c [N m].
        viscous: b_v,i per wheel [N m s / rad] (a scalar applies to all three).
        omega_eps: smoothing speed [rad/s] (> 0).
    """

    coulomb: float = 0.08
    viscous: Vec3 = (0.03, 0.045, 0.06)
    omega_eps: float = 0.5

    def __post_init__(self) -> None:
        object.__setattr__(self, "coulomb", _finite("WheelFriction.coulomb", self.coulomb, nonnegative=True))
        visc = vec3(self.viscous, "WheelFriction.viscous")
        for v in visc:
            _finite("WheelFriction.viscous", v, nonnegative=True)
        object.__setattr__(self, "viscous", visc)
        object.__setattr__(self, "omega_eps", _finite("WheelFriction.omega_eps", self.omega_eps, positive=True))

    @property
    def active(self) -> bool:
        """Some friction acts."""
        return self.coulomb > 0.0 or any(v > 0.0 for v in self.viscous)


@dataclass(frozen=True)
class Payload:
    """A rigid body fixed on the chassis: ``mass`` [kg] with its centre of mass at the
    body-frame ``offset`` (x, y) [m] from the wheel centre, and its own moment of inertia
    ``inertia`` [kg m^2] about that centre.

    The default is half the paper's robot (5 kg, +50 % mass) on a 0.2 m square footprint
    (inertia ``5 (0.2^2 + 0.2^2) / 12``) centred 0.1 m ahead and 0.05 m to the left of the
    wheel centre, so the whole robot's centre of mass is (0.033, 0.017) m off.
    """

    mass: float = 5.0
    offset: tuple[float, float] = (0.10, 0.05)
    inertia: float = 5.0 * (0.2**2 + 0.2**2) / 12.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _finite("Payload.mass", self.mass, nonnegative=True))
        off = tuple(float(v) for v in self.offset)
        if len(off) != 2:
            raise ValueError(f"Payload.offset must have length 2, got {len(off)}")
        for v in off:
            _finite("Payload.offset", v)
        object.__setattr__(self, "offset", (off[0], off[1]))
        object.__setattr__(self, "inertia", _finite("Payload.inertia", self.inertia, nonnegative=True))

    @property
    def active(self) -> bool:
        """The payload has mass."""
        return self.mass > 0.0


@dataclass(frozen=True)
class Slope:
    """The floor tilted by ``angle`` [rad], downhill along the world direction
    ``direction`` [rad] (0: +x_p): gravity adds the in-plane force ``m g sin(angle)
    (cos direction, sin direction)`` at the centre of mass.  Default 5° downhill along
    +x_p; ``g`` [m/s^2]."""

    angle: float = math.radians(5.0)
    direction: float = 0.0
    g: float = 9.81

    def __post_init__(self) -> None:
        a = _finite("Slope.angle", self.angle)
        if not -math.pi / 2 < a < math.pi / 2:
            raise ValueError(f"Slope.angle must be within (-pi/2, pi/2), got {a}")
        object.__setattr__(self, "angle", a)
        object.__setattr__(self, "direction", _finite("Slope.direction", self.direction))
        object.__setattr__(self, "g", _finite("Slope.g", self.g, nonnegative=True))

    @property
    def active(self) -> bool:
        """Gravity has an in-plane component."""
        return self.angle != 0.0 and self.g > 0.0

    def acceleration(self) -> tuple[float, float]:
        """The in-plane gravity vector g sin(angle) (cos direction, sin direction) [m/s^2]."""
        k = self.g * math.sin(self.angle)
        return (k * math.cos(self.direction), k * math.sin(self.direction))


@dataclass(frozen=True)
class PlantOptions:
    """Which unmodelled dynamics act (see the module docstring); all off by default.

    Attributes:
        friction: wheel rim friction, or None.
        payload: a payload with an offset centre of mass, or None.
        slope: a tilted floor, or None.
        h_scale: factor on the plant's unknown term h (1: as given).
    """

    friction: WheelFriction | None = None
    payload: Payload | None = None
    slope: Slope | None = None
    h_scale: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "h_scale", _finite("PlantOptions.h_scale", self.h_scale))
        for name, cls in (("friction", WheelFriction), ("payload", Payload), ("slope", Slope)):
            v = getattr(self, name)
            if v is not None and not isinstance(v, cls):
                raise TypeError(f"PlantOptions.{name} must be a {cls.__name__} or None, got {v!r}")

    @property
    def active(self) -> bool:
        """Anything differs from the paper's plant."""
        return (
            (self.friction is not None and self.friction.active)
            or (self.payload is not None and self.payload.active)
            or (self.slope is not None and self.slope.active)
            or self.h_scale != 1.0
        )

    @classmethod
    def harder(cls) -> PlantOptions:
        """Every option at its default together, and h ×10."""
        return cls(WheelFriction(), Payload(), Slope(), h_scale=10.0)

    def describe(self) -> str:
        """One line for reports, e.g. ``"wheel friction 0.08 N m + 3 b; h x10"``."""
        bits = []
        if self.friction is not None and self.friction.active:
            f = self.friction
            bits.append(
                f"wheel friction τ_c = {f.coulomb:g} N m, b_v = {'/'.join(f'{v:g}' for v in f.viscous)}"
                f" N m s, ω_ε = {f.omega_eps:g} rad/s"
            )
        if self.payload is not None and self.payload.active:
            p = self.payload
            bits.append(f"payload {p.mass:g} kg at ({p.offset[0]:g}, {p.offset[1]:g}) m")
        if self.slope is not None and self.slope.active:
            s = self.slope
            bits.append(f"{math.degrees(s.angle):g}° slope towards {math.degrees(s.direction):g}°")
        if self.h_scale != 1.0:
            bits.append(f"h ×{self.h_scale:g}")
        return "; ".join(bits) or "the paper's plant (11)"
