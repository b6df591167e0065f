"""The recommended preset's targets, each measured and judged met or not.

Every number comes from the suite's jobs: the ±30 % Monte Carlo of every scenario at the
nominal rate (group ``"main"``, condition ``"mc"``) and at ``config.low_rate`` (group
``"lowrate"``), the harder plants (group ``"plant"``) and the sensor-noise condition.
Ratios are paired run for run against the tuned PID (the same draws), then the median is
taken over every run of the scenarios pooled; the range over the scenarios' own medians is
given beside it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .jobs import JobResult
from .runner import Evaluation
from .spec import SCENARIOS, plant_conditions
from .stats import main_jobs, median, pooled, pooled_metric, pooled_ratio, summarise
from .tables import fmt, md_table, med, pct, ratio

__all__ = ["targets_table", "Target"]

Target = tuple[str, str, bool | None]
"""(target, measured, met: None when not measured)."""


ROUNDING = 1e-12
"""A median tail error below this [m or rad] is at the rounding level of the plant state."""


def _ratio_cell(jobs: Sequence[JobResult], a: str, b: str, metric: str) -> tuple[float, str]:
    """Median paired ratio a/b over the pooled runs, and each scenario's own median (with a
    note where b's median tail error is at the rounding level, which makes the ratio
    meaningless)."""
    r = median(pooled_ratio(jobs, a, b, metric))
    per = []
    for jr in jobs:
        x = median(pooled_ratio([jr], a, b, metric))
        note = ""
        tail_b = med(summarise(jr.runs[b]), "tail_max_e")
        if metric == "tail_max_e" and tail_b is not None and tail_b < ROUNDING:
            note = f", the {b.upper() if b == 'pid' else b} at {fmt(tail_b)}"
        per.append(f"{SCENARIOS[jr.job.scenario].label} {ratio(x)}{note}")
    return r, f"{ratio(r)} pooled" + (f" (by scenario: {'; '.join(per)})" if len(per) > 1 else "")


def _undisturbed(ev: Evaluation, jobs: Sequence[JobResult], rate: str) -> list[Target]:
    """The five targets of the ±30 % Monte Carlo at one rate, recommended against PID."""
    if not jobs:
        return [(f"±30 % Monte Carlo at {rate}", "not run", None)]
    where = f"±30 % MC, {len(jobs)} scenarios, {rate}"
    s, c, n = pooled(jobs, "recommended")
    late = pooled_metric(jobs, "recommended", "late_switch_share")
    mean_late = float(np.mean(late)) if late.size else float("nan")
    iae, iae_cell = _ratio_cell(jobs, "recommended", "pid", "iae")
    tail, tail_cell = _ratio_cell(jobs, "recommended", "pid", "tail_max_e")
    energy, energy_cell = _ratio_cell(jobs, "recommended", "pid", "energy")
    return [
        (f"{where}: funnel held in 100 % of runs", f"{s} of {n} ({pct(s, n)}; {n - c} failed)", n > 0 and s == n),
        (
            f"{where}: ϱ > 0.5 for ≥ 95 % of the time after t = 1 s",
            f"{fmt(100 * mean_late, 4)} % of the time (mean over runs; least in a run "
            f"{fmt(100 * float(np.min(late)) if late.size else float('nan'), 4)} %)",
            bool(mean_late >= 0.95) if late.size else None,
        ),
        (
            f"{where}: median IAE ratio to the PID ≤ 1.0 (goal 0.8)",
            iae_cell + (" — goal 0.8 met" if iae <= 0.8 else " — goal 0.8 not met"),
            bool(iae <= 1.0),
        ),
        (f"{where}: median tail-error ratio to the PID ≤ 1.0", tail_cell, bool(tail <= 1.0)),
        (f"{where}: control energy ≤ 1.5× the PID's (median ratio)", energy_cell, bool(energy <= 1.5)),
    ]


def _tail_ratios(jobs: Sequence[JobResult], other: str) -> list[tuple[str, float]]:
    """Per job: median tail error of ``other`` over the recommended preset's."""
    out = []
    for jr in jobs:
        if other not in jr.runs or "recommended" not in jr.runs:
            continue
        a = med(summarise(jr.runs[other]), "tail_max_e")
        b = med(summarise(jr.runs["recommended"]), "tail_max_e")
        if a is not None and b is not None and b > 0:
            exact = f" ({other} at {fmt(a)})" if a < ROUNDING else ""
            out.append((f"{SCENARIOS[jr.job.scenario].label}, {jr.job.condition.key}{exact}", a / b))
    return out


def _harder(ev: Evaluation) -> list[Target]:
    """The harder-plant targets: 2× better tails than the PID and the own ablations."""
    jobs = ev.group("plant")
    if not jobs:
        return [("harder unknown dynamics", "not run", None)]
    conds = ", ".join(k for k in plant_conditions() if any(jr.job.condition.key == k for jr in jobs))
    out: list[Target] = []
    for other, what, who in (
        ("pid", "the PID's", "PID"),
        ("rec_no_fuzzy", "its constant-basis variant's", "constant basis"),
        ("rec_no_adapt", "its adaptation-off variant's", "adaptation off"),
    ):
        rs = _tail_ratios(jobs, other)
        if not rs:
            out.append((f"harder plants: median tail error ≥ 2× below {what}", "not run", None))
            continue
        lo = min(rs, key=lambda x: x[1])
        vals = [v for _, v in rs]
        short = [f"{where} {ratio(v)}" for where, v in rs if v < 2.0]
        out.append(
            (
                f"harder plants ({conds}): median tail error ≥ 2× below {what}",
                f"tail({who}) / tail(recommended): {ratio(float(np.median(vals)))} (median over {len(rs)} jobs), "
                f"≥ 2 in {len(rs) - len(short)} of {len(rs)} jobs, smallest {ratio(lo[1])} ({lo[0]})"
                + (f"; below 2: {'; '.join(short)}" if 0 < len(short) <= 8 else ""),
                bool(lo[1] >= 2.0),
            )
        )
    s, _, n = pooled(jobs, "recommended")
    out.append(("harder plants: funnel held in 100 % of runs", f"{s} of {n} ({pct(s, n)})", n > 0 and s == n))
    return out


def _noise(ev: Evaluation) -> list[Target]:
    """The sensor-noise target: tail chattering ≤ 10 V/s with the funnel held."""
    jobs = [jr for jr in main_jobs(ev, undisturbed=False) if jr.job.condition.key == "noise"]
    if not jobs:
        return [("sensor noise", "not run", None)]
    s, _, n = pooled(jobs, "recommended")
    ch = median(pooled_metric(jobs, "recommended", "tail_chatter"))
    ch_pid = median(pooled_metric(jobs, "pid", "tail_chatter"))
    where = ", ".join(SCENARIOS[jr.job.scenario].label for jr in jobs)
    return [
        (
            f"sensor noise ({where}): tail chattering index ≤ 10 V/s with the funnel held",
            f"median {fmt(ch)} V/s (PID {fmt(ch_pid)} V/s); funnel held {s} of {n} ({pct(s, n)})",
            bool(ch <= 10.0 and s == n),
        )
    ]


def targets_table(ev: Evaluation) -> str:
    """The targets of the recommended preset as a Markdown table (target, measured, met)."""
    mc = [jr for jr in main_jobs(ev, undisturbed=True) if jr.job.condition.key == "mc"]
    low = [jr for jr in ev.group("lowrate") if jr.job.condition.key == "mc"]
    rows: list[Target] = []
    rows += _undisturbed(ev, mc, f"{ev.config.rate_hz:g} Hz")
    rows += _undisturbed(ev, low, f"{ev.config.low_rate:g} Hz")
    rows += _harder(ev)
    rows += _noise(ev)
    verdict = {True: "**met**", False: "**not met**", None: "—"}
    return md_table(["target", "measured (recommended preset)", "verdict"], [[t, m, verdict[ok]] for t, m, ok in rows])
