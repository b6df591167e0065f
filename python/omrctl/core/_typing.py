"""Type aliases shared by the package's modules (not part of the public API)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["Vec3", "Vec3Like", "FloatArray", "BoolArray"]

Vec3 = tuple[float, float, float]
"""A length-3 vector of Python floats, e.g. a pose ``(x_p, y_p, theta)``."""

Vec3Like = Sequence[float] | npt.NDArray[np.floating[Any]]
"""Accepted input for a length-3 vector: a sequence of floats or a numpy array."""

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
