"""Figures of merit of closed-loop runs, accumulated while they run.

Inputs are sampled signals of N runs (rows): the tracking error e (13), the performance
function rho (15), the applied voltages u (30), the smooth switching signal varrho (32),
and optionally det(B_hat) (32) and the voltage-limit flag.  :class:`MetricsAccumulator`
takes them in blocks of samples as a run goes (``update``), and holds only running sums
and extremes; :func:`compute_metrics` runs it once over recorded arrays.  Every figure is
defined here and only here.  Conventions, stated once:

* Sample k is taken at ``t_k``; ``dt_k = t_k - t_{k-1}`` is the interval before it (a
  loop at a fixed rate passes its period).
* Continuous signals (e) are integrated with the trapezoidal rule.
* u is applied with a zero-order hold, so sample k holds over ``[t_k, t_{k+1})``;
  integrals of u and time shares of varrho use the left Riemann sum, which is exact for
  the held signal over ``[t_0, t_end]``.
* Sums run in sample order, one sample after the other, whatever the block size, so a
  run's figures do not depend on how it was cut into blocks.  A time share is capped at
  1: n intervals of a period that is not a binary fraction add up to a little more than
  the duration n times the period.
* "Tail" quantities use the samples with ``t >= t_end - tail_window``; ``t_end``, the
  time of the last sample, is given up front.
* Per-axis quantities are lists of 3 floats (axis i = x_p, y_p, theta for errors; wheel
  i for voltages).  The per-run summaries of :meth:`MetricsAccumulator.summary` reduce
  them over the axes (maximum, or the sum for IAE; for RMS, of the error vector's norm).

The chattering index is the mean absolute slew rate of u per wheel,
``CI_i = sum_k |u_i[k+1] - u_i[k]| / (t_end - t_0)`` [V/s], i.e. the total variation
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

from ..core._typing import BoolArray, FloatArray
from ..core.defaults import SWITCH_THRESHOLD, TAIL_WINDOW

__all__ = ["Metrics", "MetricsAccumulator", "RUN_SUMMARIES", "compute_metrics"]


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
        duration: t_end - t_0 [s].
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


RUN_SUMMARIES = (
    "held", "max_ratio", "tail_max_e", "iae", "rms", "max_u", "energy", "chatter", "tail_chatter",
    "switch_share", "late_switch_share", "sat_share", "cap_share", "min_det", "left_funnel", "recovery",
)  # fmt: skip
"""The per-run figures of :meth:`MetricsAccumulator.summary`, reduced over the axes."""


def _running_sum(acc: FloatArray, increments: FloatArray) -> FloatArray:
    """``acc + x_0 + x_1 + ...`` over the first axis of ``increments``, one term after
    the other (``numpy.add.accumulate`` is sequential, unlike ``sum``)."""
    if increments.shape[0] == 0:
        return acc
    out: FloatArray = np.add.accumulate(np.concatenate((acc[None], increments)), axis=0)[-1]
    return out


class MetricsAccumulator:
    """Running figures of merit of ``n`` runs, fed block by block.

    Args:
        n: number of rows (runs).
        t_end: time of the last sample (the tail window ends there).
        tail_window: length of the tail [s].
        switch_threshold: varrho above it counts as "the adaptive law in charge".
        event_time: after this time, also record whether a row leaves the funnel and when
            it is back for good (the re-entry after a push).
        period: the sample period, for the re-entry time (the sample after the last one
            outside the funnel); ``None`` if the grid is not uniform.
        settle_time: the "late" share of varrho > threshold counts the intervals that
            start at ``t >= settle_time`` only (past the initial transient).
    """

    def __init__(
        self,
        n: int,
        *,
        t_end: float,
        tail_window: float = TAIL_WINDOW,
        switch_threshold: float = SWITCH_THRESHOLD,
        event_time: float = math.inf,
        period: float | None = None,
        settle_time: float = 1.0,
    ) -> None:
        if n < 1:
            raise ValueError("n must be >= 1")
        self.n = int(n)
        self.t_end = float(t_end)
        self.tail_window = float(tail_window)
        self.switch_threshold = float(switch_threshold)
        self.event_time = float(event_time)
        self.period = period
        self.settle_time = float(settle_time)

        def zeros(shape: tuple[int, ...], fill: float = 0.0) -> FloatArray:
            return np.full(shape, fill)

        self.samples = 0
        self.t_first = math.nan
        self.t_last = math.nan
        self.t_tail = math.nan  # time of the first tail sample
        self.finite: BoolArray = np.ones(n, dtype=np.bool_)
        self.held: BoolArray = np.ones(n, dtype=np.bool_)
        self.left: BoolArray = np.zeros(n, dtype=np.bool_)
        # per axis or wheel, (n, 3)
        self.max_ratio, self.tail_max, self.max_u = zeros((n, 3)), zeros((n, 3)), zeros((n, 3))
        self.iae, self.sq, self.tv, self.tail_tv = zeros((n, 3)), zeros((n, 3)), zeros((n, 3)), zeros((n, 3))
        # per row, (n,)
        self.iae_total, self.sq_total, self.count = zeros((n,)), zeros((n,)), zeros((n,))
        self.energy, self.q_time, self.sat_time = zeros((n,)), zeros((n,)), zeros((n,))
        self.late_q_time, self.cap_time = zeros((n,)), zeros((n,))
        self.min_det, self.last_out = zeros((n,), math.inf), zeros((n,), math.nan)
        self._prev: tuple[FloatArray, FloatArray, FloatArray, BoolArray, BoolArray, bool, float] | None = None

    def update(
        self,
        t: npt.ArrayLike,
        e: FloatArray,
        rho: FloatArray,
        u: FloatArray,
        switch: FloatArray,
        *,
        dt: float | FloatArray | None = None,
        det: FloatArray | None = None,
        saturated: BoolArray | None = None,
        alive: BoolArray | None = None,
        capped: BoolArray | None = None,
    ) -> None:
        """Adds K samples: ``t`` (K,), ``e``, ``rho``, ``u`` (K, n, 3), ``switch`` (K, n),
        optionally ``det``, ``saturated``, ``capped`` (the b_max cap limited the
        sliding-mode gain, D4) and ``alive`` (K, n; a row not alive is not counted in the
        RMS).  ``dt`` is the interval before each sample (default: from
        ``t``; the first sample of a run has none)."""
        ts = np.asarray(t, dtype=np.float64).reshape(-1)
        k = ts.size
        if k == 0:
            return
        first = self._prev is None
        if dt is None:
            t_prev = ts[0] if first else self.t_last
            dts: FloatArray = np.diff(ts, prepend=t_prev)
        else:
            dts = np.broadcast_to(np.asarray(dt, dtype=np.float64), (k,))
        tail = ts >= self.t_end - self.tail_window
        if first:
            self.t_first = float(ts[0])
        if math.isnan(self.t_tail) and tail.any():
            self.t_tail = float(ts[np.argmax(tail)])
        self.t_last = float(ts[-1])
        self.samples += k
        q = np.asarray(switch, dtype=np.float64)
        sat = np.zeros(q.shape, dtype=np.bool_) if saturated is None else saturated
        cap = np.zeros(q.shape, dtype=np.bool_) if capped is None else capped
        self._levels(ts, tail, e, rho, u, q, det, alive)
        self._integrals(dts, ts, tail, np.abs(e), u, q, sat, cap)
        # copies: the caller may reuse its arrays for the next block
        self._prev = (
            np.abs(e[-1]),
            u[-1].copy(),
            q[-1].copy(),
            sat[-1].copy(),
            cap[-1].copy(),
            bool(tail[-1]),
            float(ts[-1]),
        )

    def _levels(
        self,
        ts: FloatArray,
        tail: BoolArray,
        e: FloatArray,
        rho: FloatArray,
        u: FloatArray,
        q: FloatArray,
        det: FloatArray | None,
        alive: BoolArray | None,
    ) -> None:
        """Extremes, the funnel and the sums of squares of K samples."""
        abs_e = np.abs(e)
        with np.errstate(divide="ignore", invalid="ignore"):
            np.maximum(self.max_ratio, (abs_e / rho).max(axis=0), out=self.max_ratio)
        self.held &= (abs_e < rho).all(axis=(0, 2))
        self.finite &= (
            np.isfinite(e).all(axis=(0, 2))
            & np.isfinite(rho).all(axis=(0, 2))
            & np.isfinite(u).all(axis=(0, 2))
            & np.isfinite(q).all(axis=0)
        )
        if tail.any():
            np.maximum(self.tail_max, abs_e[tail].max(axis=0), out=self.tail_max)
        np.maximum(self.max_u, np.abs(u).max(axis=0), out=self.max_u)
        if det is not None:
            abs_det = np.abs(np.asarray(det, dtype=np.float64))  # NaN (no det) is ignored, as by fmin
            np.fmin(self.min_det, np.min(np.where(np.isnan(abs_det), math.inf, abs_det), axis=0), out=self.min_det)
        e2 = e * e
        self.sq = _running_sum(self.sq, e2)
        self.sq_total = _running_sum(self.sq_total, e2.sum(axis=2))
        self.count = _running_sum(self.count, np.ones(q.shape) if alive is None else alive.astype(np.float64))
        after = ts >= self.event_time
        if after.any():
            outside = (abs_e[after] >= rho[after]).any(axis=2)  # (K', n)
            self.left |= outside.any(axis=0)
            last = np.where(outside, ts[after][:, None], -math.inf).max(axis=0)
            self.last_out = np.where(outside.any(axis=0), last, self.last_out)

    def _integrals(
        self,
        dts: FloatArray,
        ts: FloatArray,
        tail: BoolArray,
        abs_e: FloatArray,
        u: FloatArray,
        q: FloatArray,
        sat: BoolArray,
        cap: BoolArray,
    ) -> None:
        """The sums over intervals: each sample against the one before it."""
        if self._prev is None:  # the first sample of a run closes no interval
            head = (abs_e[0], u[0], q[0], sat[0], cap[0], bool(tail[0]), float(ts[0]))
            dts, ts, tail, abs_e, u, q, sat, cap = dts[1:], ts[1:], tail[1:], abs_e[1:], u[1:], q[1:], sat[1:], cap[1:]
        else:
            head = self._prev
        if dts.size == 0:
            return
        pe, pu, pq, ps, pc, pt, p_t = head
        all_e = np.concatenate((pe[None], abs_e))
        all_u = np.concatenate((pu[None], u))
        before_q = np.concatenate((pq[None], q[:-1]))
        before_sat = np.concatenate((ps[None], sat[:-1]))
        before_cap = np.concatenate((pc[None], cap[:-1]))
        before_tail = np.concatenate(([pt], tail[:-1]))
        before_t = np.concatenate(([p_t], ts[:-1]))
        half = (0.5 * dts)[:, None]
        trap = all_e[1:] + all_e[:-1]
        self.iae = _running_sum(self.iae, trap * half[:, :, None])
        self.iae_total = _running_sum(self.iae_total, trap.sum(axis=2) * half)
        up = all_u[:-1]
        self.energy = _running_sum(self.energy, (up * up).sum(axis=2) * dts[:, None])
        du = np.abs(all_u[1:] - up)
        self.tv = _running_sum(self.tv, du)
        self.tail_tv = _running_sum(self.tail_tv, np.where(before_tail[:, None, None], du, 0.0))
        self.q_time = _running_sum(self.q_time, np.where(before_q > self.switch_threshold, dts[:, None], 0.0))
        self.sat_time = _running_sum(self.sat_time, np.where(before_sat, dts[:, None], 0.0))
        self.cap_time = _running_sum(self.cap_time, np.where(before_cap, dts[:, None], 0.0))
        late = (before_q > self.switch_threshold) & (before_t >= self.settle_time)[:, None]
        self.late_q_time = _running_sum(self.late_q_time, np.where(late, dts[:, None], 0.0))

    # ------------------------------------------------------------------ results

    @property
    def duration(self) -> float:
        """t_end - t_0 of the samples seen."""
        return self.t_last - self.t_first

    def _tail_span(self) -> float:
        return self.t_last - self.t_tail if not math.isnan(self.t_tail) else 0.0

    def metrics(self, row: int = 0) -> Metrics:
        """The per-axis :class:`Metrics` of one row."""
        if self.samples < 2:
            raise ValueError("need at least two samples")
        i = row
        dur = self.duration
        span = self._tail_span()
        return Metrics(
            duration=dur,
            n_samples=self.samples,
            finite=bool(self.finite[i]),
            max_ratio=self.max_ratio[i].tolist(),
            funnel_held=bool(self.held[i]),
            tail_max_abs_e=self.tail_max[i].tolist(),
            iae=self.iae[i].tolist(),
            rms=np.sqrt(self.sq[i] / self.count[i]).tolist(),
            max_abs_u=self.max_u[i].tolist(),
            control_energy=float(self.energy[i]),
            chattering_index=(self.tv[i] / dur).tolist(),
            tail_chattering_index=(self.tail_tv[i] / span).tolist() if span > 0.0 else [0.0] * 3,
            switch_share=float(min(self.q_time[i] / dur, 1.0)),
            tail_window=self.tail_window,
            switch_threshold=self.switch_threshold,
        )

    def summary(self) -> dict[str, FloatArray]:
        """Per-row figures (arrays of n), reduced over the axes (:data:`RUN_SUMMARIES`):
        the maxima over axes or wheels, IAE summed over the axes, RMS of the error
        vector's norm, the total variation of the busiest wheel, and after the event
        whether the row left the funnel and how long after the event it was back inside
        for good (inf if it never was, NaN with no event).  ``late_switch_share`` is the
        share of ``[settle_time, t_end]`` with varrho > threshold (NaN if the run ends
        before ``settle_time``); ``cap_share`` the share of time the b_max cap acted."""
        dur = self.duration
        late_span = self.t_last - max(self.settle_time, self.t_first)
        span = self._tail_span()
        n = self.n
        recovery: FloatArray
        if math.isinf(self.event_time):
            recovery = np.full(n, np.nan)
        else:
            step = self.period if self.period is not None else 0.0
            recovery = np.where(self.left, self.last_out + step - self.event_time, 0.0)
            recovery = np.where(self.left & (self.last_out >= self.t_end), math.inf, recovery)
        return {
            "held": self.held.astype(np.float64),
            "max_ratio": self.max_ratio.max(axis=1),
            "tail_max_e": self.tail_max.max(axis=1),
            "iae": self.iae_total.copy(),
            "rms": np.sqrt(self.sq_total / np.maximum(self.count, 1.0)),
            "max_u": self.max_u.max(axis=1),
            "energy": self.energy.copy(),
            "chatter": self.tv.max(axis=1) / dur,
            "tail_chatter": self.tail_tv.max(axis=1) / span if span > 0 else np.zeros(n),
            "switch_share": np.minimum(self.q_time / dur, 1.0),
            "late_switch_share": np.minimum(self.late_q_time / late_span, 1.0)
            if late_span > 0.0
            else np.full(n, np.nan),
            "sat_share": np.minimum(self.sat_time / dur, 1.0),
            "cap_share": np.minimum(self.cap_time / dur, 1.0),
            "min_det": np.where(np.isinf(self.min_det), np.nan, self.min_det),
            "left_funnel": self.left.astype(np.float64),
            "recovery": recovery,
        }


def _as2d(name: str, x: npt.ArrayLike, n: int) -> FloatArray:
    a = np.asarray(x, dtype=np.float64)
    if a.shape != (n, 3):
        raise ValueError(f"{name} must have shape ({n}, 3), got {a.shape}")
    return a


def compute_metrics(
    t: npt.ArrayLike,
    e: npt.ArrayLike,
    rho: npt.ArrayLike,
    u: npt.ArrayLike,
    switch: npt.ArrayLike,
    *,
    tail_window: float = TAIL_WINDOW,
    switch_threshold: float = SWITCH_THRESHOLD,
) -> Metrics:
    """Compute :class:`Metrics` from t (n,), e (n, 3), rho (n, 3), u (n, 3), switch (n,).

    ``t`` must be strictly increasing with n >= 2.
    """
    ts = np.asarray(t, dtype=np.float64).reshape(-1)
    n = ts.size
    if n < 2:
        raise ValueError("need at least two samples")
    if not np.all(np.diff(ts) > 0.0):
        raise ValueError("t must be strictly increasing")
    E = _as2d("e", e, n)
    P = _as2d("rho", rho, n)
    U = _as2d("u", u, n)
    Q = np.asarray(switch, dtype=np.float64).reshape(-1)
    if Q.size != n:
        raise ValueError(f"switch must have length {n}, got {Q.size}")
    acc = MetricsAccumulator(1, t_end=float(ts[-1]), tail_window=tail_window, switch_threshold=switch_threshold)
    acc.update(ts, E[:, None, :], P[:, None, :], U[:, None, :], Q[:, None])
    return acc.metrics(0)
