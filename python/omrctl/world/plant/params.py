"""The robot's physical constants of (11)-(12) and their Monte Carlo perturbation."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np

from ...core._typing import FloatArray, Vec3, Vec3Like

__all__ = ["PlantParams", "RobotConstants", "vec3"]


class RobotConstants(Protocol):
    """The robot's constants of (11)-(12) as :class:`omrctl.RobotModel` and
    :class:`PlantParams` hold them, or any object with these attributes (``a`` and ``b``
    of length 3)."""

    @property
    def m(self) -> float: ...
    @property
    def J(self) -> float: ...
    @property
    def r(self) -> float: ...
    @property
    def l(self) -> float: ...
    @property
    def a(self) -> Sequence[float] | FloatArray: ...
    @property
    def b(self) -> Sequence[float] | FloatArray: ...


def vec3(v: float | Vec3Like, name: str) -> Vec3:
    """A length-3 tuple of floats from a scalar (repeated) or a length-3 sequence; a
    wrong length raises ``ValueError`` naming ``name``."""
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
        J: moment of inertia J about the vertical axis through the wheel centre [kg m^2].
        r: wheel radius r [m].
        l: distance l from the centre to each wheel [m].
        a: motor torque constants a_i of (9) [N m / V].
        b: motor back-EMF/viscous constants b_i of (9) [N m s / rad].
        mu: tyre-floor friction coefficient [-] (:attr:`omrctl.RobotModel.mu`), ``inf``
            (the default, Section 4's non-slip condition) for wheels that never slip; plant
            (11) does not slip and ignores it, the MuJoCo floor takes it
            (:func:`omrctl.world.mujoco.model.floor_mu`).
    """

    m: float = 10.0
    J: float = 0.5
    r: float = 0.05
    l: float = 0.4
    a: Vec3 = (0.2, 0.3, 0.4)
    b: Vec3 = (0.01, 0.015, 0.02)
    mu: float = math.inf

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", vec3(self.a, "a"))
        object.__setattr__(self, "b", vec3(self.b, "b"))
        for name in ("m", "J", "r", "l", "mu"):
            value = float(getattr(self, name))
            object.__setattr__(self, name, value)
            finite_ok = value > 0.0 and math.isfinite(value)
            if not (finite_ok or (name == "mu" and value == math.inf)):
                also = " (or inf)" if name == "mu" else ""
                raise ValueError(f"{name} must be positive and finite{also}, got {value}")
        for name in ("a", "b"):
            vals: Vec3 = getattr(self, name)
            if not all(v > 0.0 and math.isfinite(v) for v in vals):
                raise ValueError(f"{name} entries must be positive and finite, got {vals}")

    @classmethod
    def of(cls, robot: RobotConstants) -> PlantParams:
        """The plant's constants from anything with ``m, J, r, l, a, b``, e.g. the core's
        :class:`omrctl.RobotModel`, so that one description of the robot drives both the
        controller's prior and the simulated plant."""
        return cls(
            m=float(robot.m),
            J=float(robot.J),
            r=float(robot.r),
            l=float(robot.l),
            a=vec3(robot.a, "a"),
            b=vec3(robot.b, "b"),
            mu=float(getattr(robot, "mu", math.inf)),
        )

    def scaled(self, factors: Mapping[str, float | Sequence[float]]) -> PlantParams:
        """Multiply named constants by given factors, e.g. ``{"m": 1.2, "a": (1, .9, 1.1)}``.

        Names are ``m, J, r, l`` (scalar factor) and ``a, b`` (scalar or length-3).
        """
        changes: dict[str, float | Vec3] = {}
        for name, f in factors.items():
            if name in ("m", "J", "r", "l"):
                if not isinstance(f, (int, float)):
                    raise TypeError(f"factor for {name} must be a scalar")
                changes[name] = float(getattr(self, name)) * float(f)
            elif name in ("a", "b"):
                fv = vec3(f, name)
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
