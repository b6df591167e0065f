"""The voltage limit (D5) on numpy arrays, written once for every Python controller: the
numpy oracle of the step (:mod:`omrctl.core.numpy_step`) and the baselines
(:mod:`omrctl.loop.baselines`).

A command u whose peak wheel exceeds u_max is scaled uniformly, direction kept::

    u <- kappa u,    kappa = min(1, u_max / max_i |u_i|)

as the core's ``law::saturate`` (``crates/omrctl-core/src/law.rs``) does it: since
``peak * (u_max / peak)`` can round one ulp above or below u_max, the scaled components
are clamped to [-u_max, u_max] and the peak wheel is set to ±u_max exactly (so "the last
voltage was saturated" can be read off ``|u_i| = u_max``, the recovery guard D8).
"""

from __future__ import annotations

import numpy as np

from ._typing import BoolArray, FloatArray

__all__ = ["saturate"]


def saturate(u: FloatArray, u_max: float) -> tuple[FloatArray, FloatArray, BoolArray]:
    """The limited u, the scale kappa and where the limit acted, along the last axis.

    ``u`` has shape (..., 3): one command (3,) or one per row (N, 3); kappa and the flag
    have the leading shape ((), or (N,)).  Where the limit does not act u is returned as
    it is and kappa is 1; a non-finite peak is not limited.
    """
    peak = np.abs(u).max(axis=-1)
    saturated = peak > u_max
    if not saturated.any():
        return u, np.ones_like(peak), saturated
    kappa = np.where(saturated, u_max / np.where(saturated, peak, 1.0), 1.0)
    limited = np.clip(u * kappa[..., None], -u_max, u_max)
    # the first peak wheel (as the core's) to ±u_max; it is not zero where the limit acts
    peak_wheel = np.arange(3) == np.argmax(np.abs(u), axis=-1)[..., None]
    limited = np.where(peak_wheel, np.copysign(u_max, u), limited)
    out: FloatArray = np.where(saturated[..., None], limited, u)
    return out, kappa, saturated
