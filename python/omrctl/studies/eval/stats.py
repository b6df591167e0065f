"""Statistics over the evaluation's runs: summaries, paired ratios, pooling over jobs."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from typing import Any

import numpy as np

from ...core._typing import FloatArray
from ...loop.metrics import RUN_SUMMARIES
from .jobs import ControllerRuns, JobResult
from .runner import Evaluation

__all__ = [
    "SUMMARY_METRICS",
    "stats",
    "summarise",
    "paired",
    "main_jobs",
    "pooled",
    "pooled_metric",
    "pooled_ratio",
    "median",
    "tie_split",
]


SUMMARY_METRICS = (
    *(m for m in RUN_SUMMARIES if m not in ("held", "left_funnel", "recovery")),
    "max_slip",
    "max_slip_late",
    "slip_time",
)
"""Metrics summarised over the completed runs (median, quartiles, extremes): the per-run
figures but the funnel flags and the re-entry time, which :func:`summarise` counts, and
the wheel slip of the MuJoCo runs (None elsewhere)."""


def stats(v: FloatArray) -> dict[str, float] | None:
    v = v[~np.isnan(v)]
    if v.size == 0:
        return None
    q1, med, q3 = np.percentile(v, [25.0, 50.0, 75.0])
    return {"median": float(med), "q1": float(q1), "q3": float(q3), "min": float(np.min(v)), "max": float(np.max(v))}


def summarise(cr: ControllerRuns) -> dict[str, Any]:
    """Counts (runs, completed, success, left the funnel after the push, re-entered), the
    failure messages with their counts, and :func:`stats` of every summary metric over
    the completed runs (the re-entry time over the runs that re-entered)."""
    m = cr.metrics
    comp = m["completed"] > 0.5
    left = comp & (m["left_funnel"] > 0.5)
    back = left & np.isfinite(m["recovery"])
    out: dict[str, Any] = {
        "runs": int(comp.size),
        "completed": int(comp.sum()),
        "success": int((m["success"] > 0.5).sum()),
        "left_funnel": int(left.sum()),
        "re_entered": int(back.sum()),
        "errors": dict(Counter(e for e in cr.errors if e)),
    }
    for name in SUMMARY_METRICS:
        out[name] = stats(m[name][comp])
    out["recovery"] = stats(m["recovery"][back])
    return out


def paired(a: ControllerRuns, b: ControllerRuns, metric: str) -> FloatArray:
    """Per-run ratio metric(a) / metric(b) over the runs both completed."""
    both = (a.metrics["completed"] > 0.5) & (b.metrics["completed"] > 0.5)
    with np.errstate(divide="ignore", invalid="ignore"):
        r: FloatArray = a.metrics[metric][both] / b.metrics[metric][both]
    out: FloatArray = r[np.isfinite(r)]
    return out


def main_jobs(ev: Evaluation, undisturbed: bool | None = None) -> list[JobResult]:
    """The nominal-rate Monte Carlo jobs (group "main"), undisturbed or not."""
    return [
        r
        for r in ev.results
        if r.job.group == "main" and (undisturbed is None or r.job.condition.undisturbed == undisturbed)
    ]


def pooled(jobs: Sequence[JobResult], key: str) -> tuple[int, int, int]:
    """(success, completed, runs) of a controller summed over jobs."""
    s = c = n = 0
    for jr in jobs:
        if key in jr.runs:
            m = jr.runs[key].metrics
            s += int((m["success"] > 0.5).sum())
            c += int((m["completed"] > 0.5).sum())
            n += int(m["completed"].size)
    return s, c, n


def pooled_metric(jobs: Sequence[JobResult], key: str, metric: str) -> FloatArray:
    """A controller's metric over the completed runs of several jobs."""
    vals = [jr.runs[key].metrics[metric][jr.runs[key].metrics["completed"] > 0.5] for jr in jobs if key in jr.runs]
    return np.concatenate(vals) if vals else np.array([])


def pooled_ratio(jobs: Sequence[JobResult], a: str, b: str, metric: str) -> FloatArray:
    """Paired ratios metric(a) / metric(b) over several jobs."""
    vals = [paired(jr.runs[a], jr.runs[b], metric) for jr in jobs if a in jr.runs and b in jr.runs]
    return np.concatenate(vals) if vals else np.array([])


def median(v: FloatArray) -> float:
    """The median (NaN of nothing)."""
    return float(np.median(v)) if v.size else math.nan


def tie_split(r: FloatArray, tol: float = 1e-6) -> tuple[float, float, float]:
    """Shares of paired ratios a/b above, within and below 1 ± tol (in %)."""
    if r.size == 0:
        return math.nan, math.nan, math.nan
    up = float(np.mean(r > 1.0 + tol))
    down = float(np.mean(r < 1.0 - tol))
    tie = float(np.mean(np.abs(r - 1.0) <= tol))  # counted, not 1 - up - down (no -1e-15 %)
    return 100.0 * up, 100.0 * tie, 100.0 * down
