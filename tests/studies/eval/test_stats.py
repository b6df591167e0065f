"""omrctl.studies.eval.stats: summaries, paired ratios and pooling over the runs, on runs
whose numbers are set by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from omrctl.studies.eval import Evaluation
from omrctl.studies.eval.jobs import METRICS, ControllerRuns
from omrctl.studies.eval.stats import (
    main_jobs,
    median,
    paired,
    pooled,
    pooled_metric,
    pooled_ratio,
    stats,
    summarise,
    tie_split,
)


def _runs(key: str, **metrics: list[float]) -> ControllerRuns:
    n = len(next(iter(metrics.values())))
    m = {name: np.zeros(n) for name in METRICS}
    m["completed"] = np.ones(n)
    m |= {k: np.asarray(v, dtype=np.float64) for k, v in metrics.items()}
    errors = [None if c > 0.5 else "input `xi[0]` is not finite" for c in m["completed"]]
    return ControllerRuns(key, m, errors, None)


def test_stats_are_the_quartiles_and_extremes_without_the_nans() -> None:
    assert stats(np.array([4.0, np.nan, 1.0, 2.0, 3.0, 5.0])) == {
        "median": 3.0, "q1": 2.0, "q3": 4.0, "min": 1.0, "max": 5.0,
    }  # fmt: skip
    assert stats(np.array([np.nan])) is None and stats(np.array([])) is None


def test_summarise_counts_over_the_runs_and_describes_the_completed_ones() -> None:
    cr = _runs(
        "paper",
        completed=[1, 1, 1, 0],
        success=[1, 0, 0, 0],
        left_funnel=[0, 1, 1, 1],
        recovery=[np.nan, 0.4, np.inf, 0.1],
        iae=[1.0, 2.0, 3.0, 100.0],
    )
    s = summarise(cr)
    assert (s["runs"], s["completed"], s["success"], s["left_funnel"], s["re_entered"]) == (4, 3, 1, 2, 1)
    assert s["errors"] == {"input `xi[0]` is not finite": 1}
    assert s["iae"] == {"median": 2.0, "q1": 1.5, "q3": 2.5, "min": 1.0, "max": 3.0}  # the failed run's 100 is out
    assert s["recovery"] == {"median": 0.4, "q1": 0.4, "q3": 0.4, "min": 0.4, "max": 0.4}  # only the run that came back


def test_paired_ratios_keep_the_runs_both_completed_and_finite() -> None:
    a = _runs("a", completed=[1, 1, 0, 1, 1], iae=[2.0, 3.0, 9.0, 1.0, 1.0])
    b = _runs("b", completed=[1, 1, 1, 0, 1], iae=[1.0, 3.0, 1.0, 1.0, 0.0])
    np.testing.assert_array_equal(paired(a, b, "iae"), [2.0, 1.0])  # 1/0 = inf is dropped
    assert tie_split(np.array([2.0, 1.0, 1.0 + 1e-9, 0.5])) == (25.0, 50.0, 25.0)
    assert all(math.isnan(x) for x in tie_split(np.array([])))
    assert median(np.array([3.0, 1.0, 2.0])) == 2.0 and math.isnan(median(np.array([])))


def test_pooling_sums_over_the_jobs_that_ran_the_controller(tiny_evaluation: Evaluation) -> None:
    ev = tiny_evaluation
    und = main_jobs(ev, undisturbed=True)
    assert [jr.job.condition.key for jr in und] == ["exact", "mc"]
    assert len(main_jobs(ev)) == len(und) + len(main_jobs(ev, undisturbed=False)) == 6
    s, c, n = pooled(und, "paper")
    want = [jr.runs["paper"].metrics for jr in und]
    assert (s, c, n) == (sum(int(m["success"].sum()) for m in want), sum(int(m["completed"].sum()) for m in want), 4)
    assert pooled(und, "no_such_controller") == (0, 0, 0)
    np.testing.assert_array_equal(pooled_metric(und, "pid", "iae"), np.concatenate([m["iae"] for m in
                                  (jr.runs["pid"].metrics for jr in und)]))  # fmt: skip
    r = pooled_ratio(und, "recommended", "pid", "iae")
    assert r.size == 4
    assert r == pytest.approx(
        np.concatenate([jr.runs["recommended"].metrics["iae"] / jr.runs["pid"].metrics["iae"] for jr in und])
    )
