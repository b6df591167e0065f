"""Shared by the evaluation suite's tests (tests/studies/eval): a reduced configuration
that runs every group of jobs in seconds, and an evaluation's numbers without its clocks."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from omrctl.studies.eval import Evaluation, SuiteConfig, results_dict


def tiny() -> SuiteConfig:
    """A reduced configuration: every group of jobs, 2 runs of 1 s at 500 Hz."""
    return SuiteConfig(
        name="tiny", n_runs=2, duration=1.0, rate_hz=500.0, scenarios=("circle1",),
        disturbed_scenarios=("circle1",), sweep_rates=(200.0,), sweep_runs=2, sweep_scenarios=("circle1",),
        push_forces=(100.0,), push_runs=2, tune_omegas=(4.0, 16.0), plant_scenarios=("circle1",),
        plant_conditions=("harder",), tail_window=0.5,
    )  # fmt: skip


def numbers(ev: Evaluation) -> dict[str, object]:
    """``results_dict(ev)`` without what depends on the machine and the clock."""
    d = results_dict(ev)
    for key in ("started", "wall_time_s", "workers", "meta"):
        d.pop(key)
    for j in d["jobs"]:
        j.pop("wall_time_s")
    return d


def with_metric(ev: Evaluation, key: str, metric: str, value: float, group: str | None = None) -> Evaluation:
    """A copy of ``ev`` in which every run of controller ``key`` (in the jobs of ``group``,
    or in every job) has ``metric`` = ``value``; ``ev`` is left as it was."""
    results = []
    for jr in ev.results:
        runs = dict(jr.runs)
        if key in runs and (group is None or jr.job.group == group):
            cr = runs[key]
            runs[key] = replace(cr, metrics={**cr.metrics, metric: np.full_like(cr.metrics[metric], value)})
        results.append(replace(jr, runs=runs))
    return replace(ev, results=results)


def without_group(ev: Evaluation, group: str) -> Evaluation:
    """A copy of ``ev`` without the jobs of ``group``."""
    return replace(ev, results=[jr for jr in ev.results if jr.job.group != group])
