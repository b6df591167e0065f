"""Checks of the world's settings (sensor models, the MuJoCo robot), one definition each:
a value that fails raises ``ValueError`` naming the setting and the value."""

from __future__ import annotations

import math

__all__ = ["nonnegative", "positive"]


def positive(name: str, value: float) -> float:
    """``value`` as a float if it is positive and finite."""
    v = float(value)
    if not (v > 0.0 and math.isfinite(v)):
        raise ValueError(f"{name} must be positive and finite, got {value!r}")
    return v


def nonnegative(name: str, value: float) -> float:
    """``value`` as a float if it is zero or positive, and finite."""
    v = float(value)
    if not (v >= 0.0 and math.isfinite(v)):
        raise ValueError(f"{name} must be >= 0 and finite, got {value!r}")
    return v
