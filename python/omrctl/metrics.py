"""Scalar figures of merit for a closed-loop run.

Inputs are sampled signals on a time grid ``t`` (n,): the tracking error e (13),
the performance function rho (15), the applied voltages u (30) and the smooth
switching signal varrho (32).  Conventions, stated once:

* Continuous signals (e) are integrated with the trapezoidal rule.
* u is applied with a zero-order hold, so sample k holds over ``[t_k, t_{k+1})``;
  integrals of u and time shares of varrho use the left Riemann sum, which is exact
  for the held signal over ``[t_0, t_{n-1}]``.
* "Tail" quantities use the samples with ``t >= t_{n-1} - tail_window``.
* Per-axis quantities are lists of 3 floats (axis i = x_p, y_p, theta for errors;
  wheel i for voltages).

The chattering index is the mean absolute slew rate of u per wheel,
``CI_i = sum_k |u_i[k+1] - u_i[k]| / (t_{n-1} - t_0)`` [V/s], i.e. the total variation
of u_i per second.  A smooth input sweeping a few volts over a 20 s run scores well
below 1 V/s; a bang-bang sign term of amplitude A switching at every sample of a 1 kHz
loop scores about 2 A * 1000 V/s.  It is reported over the whole run and over the tail
window (the latter excludes the initial transient).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["Metrics", "compute_metrics"]

FloatArray = npt.NDArray[np.float64]


def _json_float(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _jsonify(obj: Any) -> Any:
    if isinstance(obj, bool):
        return obj
    if isinstance(obj, (int,)):
        return obj
    if isinstance(obj, float):
        return _json_float(obj)
    if isinstance(obj, (list, tuple)):
        return [_jsonify(v) for v in obj]
    return obj


@dataclass(frozen=True)
class Metrics:
    """Figures of merit of one run (see module docstring for definitions).

    Attributes:
        duration: t_{n-1} - t_0 [s].
        n_samples: number of samples n.
        finite: every input sample is finite (False after a numerical blow-up).
        max_ratio: max_t |e_i| / rho_i per axis; < 1 means inside the funnel (14).
        funnel_held: |e_i| < rho_i at every sample, all axes (condition (14)).
        tail_max_abs_e: max |e_i| over the last ``tail_window`` seconds [m, m, rad].
        iae: integral of |e_i| dt (trapezoid) [m s, m s, rad s].
        rms: sqrt(mean_k e_i[k]^2) over all samples [m, m, rad].
        max_abs_u: max_t |u_i| per wheel [V].
        control_energy: integral of |u|^2 dt, ZOH left sum [V^2 s].
        chattering_index: total variation of u_i per second, whole run [V/s].
        tail_chattering_index: the same over the tail window [V/s].
        switch_share: share of time with varrho > switch_threshold (adaptive law in
            charge), ZOH left sum, in [0, 1].
        tail_window: tail length used [s].
        switch_threshold: threshold used for ``switch_share``.
    """

    duration: float
    n_samples: int
    finite: bool
    max_ratio: list[float]
    funnel_held: bool
    tail_max_abs_e: list[float]
    iae: list[float]
    rms: list[float]
    max_abs_u: list[float]
    control_energy: float
    chattering_index: list[float]
    tail_chattering_index: list[float]
    switch_share: float
    tail_window: float
    switch_threshold: float

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of floats, ints, bools and lists; non-finite floats become None
        so that ``json.dumps(..., allow_nan=False)`` works."""
        return {k: _jsonify(v) for k, v in asdict(self).items()}


def _as2d(name: str, x: npt.ArrayLike, n: int) -> FloatArray:
    a = np.asarray(x, dtype=np.float64)
    if a.shape != (n, 3):
        raise ValueError(f"{name} must have shape ({n}, 3), got {a.shape}")
    return a


def _vec(a: FloatArray) -> list[float]:
    return [float(v) for v in a]


def compute_metrics(
    t: npt.ArrayLike,
    e: npt.ArrayLike,
    rho: npt.ArrayLike,
    u: npt.ArrayLike,
    switch: npt.ArrayLike,
    *,
    tail_window: float = 5.0,
    switch_threshold: float = 0.5,
) -> Metrics:
    """Compute :class:`Metrics` from t (n,), e (n, 3), rho (n, 3), u (n, 3), switch (n,).

    ``t`` must be strictly increasing with n >= 2.
    """
    ts = np.asarray(t, dtype=np.float64).reshape(-1)
    n = ts.size
    if n < 2:
        raise ValueError("need at least two samples")
    dt = np.diff(ts)
    if not np.all(dt > 0.0):
        raise ValueError("t must be strictly increasing")
    E = _as2d("e", e, n)
    P = _as2d("rho", rho, n)
    U = _as2d("u", u, n)
    Q = np.asarray(switch, dtype=np.float64).reshape(-1)
    if Q.size != n:
        raise ValueError(f"switch must have length {n}, got {Q.size}")

    duration = float(ts[-1] - ts[0])
    finite = bool(
        np.isfinite(ts).all()
        and np.isfinite(E).all()
        and np.isfinite(P).all()
        and np.isfinite(U).all()
        and np.isfinite(Q).all()
    )
    absE = np.abs(E)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = absE / P
    # NaN anywhere makes the max NaN (reported as None), which is what we want.
    max_ratio = ratio.max(axis=0)
    funnel_held = bool(np.all(absE < P))  # False on NaN

    tail = ts >= ts[-1] - tail_window
    tail_max = absE[tail].max(axis=0)

    iae = (0.5 * (absE[1:] + absE[:-1]) * dt[:, None]).sum(axis=0)
    rms = np.sqrt((E * E).mean(axis=0))

    max_abs_u = np.abs(U).max(axis=0)
    energy = float(((U[:-1] ** 2).sum(axis=1) * dt).sum())

    du = np.abs(np.diff(U, axis=0))
    chat = du.sum(axis=0) / duration
    tail_idx = np.flatnonzero(tail)
    k0 = int(tail_idx[0])
    tail_span = float(ts[-1] - ts[k0])
    if tail_span > 0.0:
        tail_chat = du[k0:].sum(axis=0) / tail_span
    else:
        tail_chat = np.zeros(3)

    share = float(((Q[:-1] > switch_threshold) * dt).sum() / duration)

    return Metrics(
        duration=duration,
        n_samples=int(n),
        finite=finite,
        max_ratio=_vec(max_ratio),
        funnel_held=funnel_held,
        tail_max_abs_e=_vec(tail_max),
        iae=_vec(iae),
        rms=_vec(rms),
        max_abs_u=_vec(max_abs_u),
        control_energy=energy,
        chattering_index=_vec(chat),
        tail_chattering_index=_vec(tail_chat),
        switch_share=share,
        tail_window=float(tail_window),
        switch_threshold=float(switch_threshold),
    )
