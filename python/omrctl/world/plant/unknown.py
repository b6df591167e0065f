"""The unknown generalised forces of (11): the nonlinearity h and the disturbance d(t).

Each comes in two forms, one per plant backend: on 3-tuples of floats for the scalar
:class:`~omrctl.world.plant.Plant`, and on arrays of shape (N, 3) for
:class:`~omrctl.world.plant.PlantBank`.  Section 4's h is written once
(:func:`~omrctl.world.plant.dynamics.section4`); both plants recognise
:func:`section4_h` and :func:`section4_h_array` and evaluate it on components directly.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from ...core._typing import FloatArray, Vec3
from .dynamics import Num, section4

__all__ = [
    "Nonlinearity",
    "Disturbance",
    "ArrayNonlinearity",
    "ArrayDisturbance",
    "section4_h",
    "section4_h_array",
    "zero_h",
    "component_terms",
]

Nonlinearity = Callable[[Vec3, Vec3], Vec3]
"""``h(xi, xi_dot) -> (h1, h2, h3)``: unknown generalised force of (11)."""

Disturbance = Callable[[float], Vec3]
"""``d(t) -> (d1, d2, d3)``: external generalised force added to the right of (11)."""

ArrayNonlinearity = Callable[[FloatArray, FloatArray], FloatArray]
"""Vectorised ``h``: arrays ``(N, 3)``, ``(N, 3)`` -> ``(N, 3)`` (for :class:`PlantBank`)."""

ArrayDisturbance = Callable[[float], "npt.ArrayLike"]
"""Vectorised ``d(t)``: returns something broadcastable to ``(N, 3)``."""

ComponentH = Callable[..., tuple[Num, Num, Num]]

_S4_FLOAT = section4(math.sin, math.cos)
_S4_ROWS = section4(np.sin, np.cos)


def section4_h(xi: Vec3, xi_dot: Vec3) -> Vec3:
    """Section 4's unknown nonlinearity h(zeta, zeta_dot), zeta = xi (see
    :func:`~omrctl.world.plant.dynamics.section4` for the formulas)."""
    h = _S4_FLOAT(xi[0], xi[1], xi[2], xi_dot[0], xi_dot[1], xi_dot[2])
    return (float(h[0]), float(h[1]), float(h[2]))


def section4_h_array(xi: FloatArray, xi_dot: FloatArray) -> FloatArray:
    """Vectorised :func:`section4_h` on arrays of shape (N, 3)."""
    h = _S4_ROWS(xi[:, 0], xi[:, 1], xi[:, 2], xi_dot[:, 0], xi_dot[:, 1], xi_dot[:, 2])
    return np.stack(h, axis=1)


def zero_h(xi: Vec3, xi_dot: Vec3) -> Vec3:
    """h = 0 (the nominal model (11) without unmodelled terms)."""
    return (0.0, 0.0, 0.0)


_SECTION4: tuple[Any, ...] = (section4_h, section4_h_array)
_ZERO: tuple[Any, ...] = (zero_h,)


def component_terms(h: Any, d: Any, rows: int | None) -> tuple[ComponentH | None, Callable[[float], Any] | None]:
    """h and d in the component form :func:`~omrctl.world.plant.dynamics.build_accel` takes: for
    Python floats (``rows`` None; h on 3-tuples, d giving a 3-tuple) or for arrays of
    ``rows`` rows (h on (N, 3) arrays, d broadcastable to (N, 3))."""
    user = h
    if h is None or h in _ZERO:
        hc: ComponentH | None = None
    elif h in _SECTION4:
        hc = _S4_FLOAT if rows is None else _S4_ROWS
    elif rows is None:

        def hc(x: Any, y: Any, th: Any, vx: Any, vy: Any, w: Any) -> Any:
            return user((x, y, th), (vx, vy, w))

    else:

        def hc(x: Any, y: Any, th: Any, vx: Any, vy: Any, w: Any) -> Any:
            xi, xi_dot = np.stack((x, y, th), axis=1), np.stack((vx, vy, w), axis=1)
            return np.asarray(user(xi, xi_dot), dtype=np.float64).T

    if d is None or rows is None:
        return hc, d
    dist, shape = d, (rows, 3)

    def dc(t: float) -> Any:
        return np.broadcast_to(np.asarray(dist(t), dtype=np.float64), shape).T

    return hc, dc
