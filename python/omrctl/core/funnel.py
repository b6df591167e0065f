"""The prescribed performance bound (15) on numpy arrays, written once for every Python
user: the numpy oracle of the step (:mod:`omrctl.core.numpy_step`), the baselines'
funnel report (:mod:`omrctl.loop.baselines`) and the firmware-in-the-loop verdicts.

    rho_i(t) = (rho_0,i - rho_inf,i) e^{-alpha_0,i t} + rho_inf,i

with t counted from the first step (as the core does, D2), and its derivatives
``rho_dot = -alpha_0 d``, ``rho_ddot = alpha_0^2 d`` with ``d = (rho_0 - rho_inf)
e^{-alpha_0 t}``, in the core's order of operations (``crates/omrctl-core/src/funnel.rs``,
``Funnel::at``).  The constants come from the core's parameter table
(:class:`omrctl.Params`); :class:`Funnel`'s defaults are the paper preset's, Case 1.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from .._omrctl import Params
from ._typing import FloatArray, Vec3

__all__ = ["Funnel", "bound"]


def bound(
    rho_0: FloatArray, rho_inf: FloatArray, alpha_0: FloatArray, age: Any, exp: Callable[[Any], Any] = np.exp
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """rho, rho_dot and rho_ddot of (15) at ``age`` (seconds since the first step).

    ``rho_0``, ``rho_inf`` and ``alpha_0`` have shape (3,); ``age`` is a scalar or an array
    that broadcasts against them, e.g. (N, 1) for N rows.  ``exp`` is numpy's; the core's
    is the C library's, which differs from numpy's float64 exp by an ulp on some arguments
    (``tests/core/test_funnel.py`` passes the C library's to see the core's bits).
    """
    d = (rho_0 - rho_inf) * exp(-alpha_0 * age)
    return rho_inf + d, -alpha_0 * d, alpha_0 * alpha_0 * d


def _t3(a: npt.ArrayLike) -> Vec3:
    v = np.asarray(a, dtype=np.float64)
    return (float(v[0]), float(v[1]), float(v[2]))


_PAPER = Params.paper(1)
_RHO_0, _RHO_INF, _ALPHA_0 = _t3(_PAPER.rho_0), _t3(_PAPER.rho_inf), _t3(_PAPER.alpha_0)


@dataclass(frozen=True)
class Funnel:
    """The constants of (15), per axis; the defaults are :meth:`omrctl.Params.paper`'s
    (Case 1)."""

    rho_0: Vec3 = _RHO_0
    rho_inf: Vec3 = _RHO_INF
    alpha_0: Vec3 = _ALPHA_0

    @classmethod
    def of(cls, params: Params) -> Funnel:
        """The funnel of a controller's parameters."""
        return cls(_t3(params.rho_0), _t3(params.rho_inf), _t3(params.alpha_0))

    def rho(self, t: float | FloatArray) -> FloatArray:
        """rho(t): shape (3,) for a scalar t, (N, 3) for t of shape (N,)."""
        ts = np.asarray(t, dtype=np.float64)
        rho, _, _ = bound(np.asarray(self.rho_0), np.asarray(self.rho_inf), np.asarray(self.alpha_0), ts[..., None])
        return rho
