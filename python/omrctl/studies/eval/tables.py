"""Formatting and the Markdown tables of the evaluation report."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from .jobs import JobResult
from .runner import Evaluation, push_force
from .spec import CONTROLLERS, EXTRA_CONTROLLERS, MAIN_CONTROLLERS, SCENARIOS, conditions
from .stats import summarise

__all__ = [
    "fmt",
    "pct",
    "med",
    "worst",
    "md_table",
    "label",
    "ratio",
    "job_table",
    "success_matrix",
    "sweep_tables",
    "push_tables",
    "failure_table",
    "success_gaps",
    "plant_matrix",
]


def fmt(x: float | None, digits: int = 3) -> str:
    """A number in three significant digits (— for none, ∞)."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if math.isinf(x):
        return "∞"
    if x == 0.0:
        return "0"
    a = abs(x)
    if a >= 10.0**5 or a < 10.0**-3:
        return f"{x:.{digits - 1}e}"
    return f"{x:.{digits}g}"


def pct(k: int, n: int) -> str:
    """k of n in per cent."""
    return "—" if n == 0 else f"{100.0 * k / n:.0f} %"


def med(s: dict[str, Any], name: str) -> float | None:
    st = s.get(name)
    return None if st is None else float(st["median"])


def worst(s: dict[str, Any], name: str) -> float | None:
    st = s.get(name)
    return None if st is None else float(st["max"])


def md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    def esc(c: str) -> str:
        return c.replace("|", "\\|")

    lines = ["| " + " | ".join(esc(h) for h in header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(esc(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def label(key: str) -> str:
    return CONTROLLERS[key].label


def job_table(jr: JobResult) -> str:
    push = jr.job.condition.push is not None
    mujoco = jr.job.condition.engine == "mujoco"
    header = [
        "controller",
        "success",
        "failed",
        "max |e|/ρ median (worst)",
        "tail max |e|",
        "IAE",
        "RMS |e|",
        "max |u| [V]",
        "energy [V²s]",
        "chatter [V/s]",
        "tail chatter [V/s]",
        "ϱ > 0.5",
        "b_max cap",
        "at limit",
    ]
    if mujoco:
        header.append("max slip [m/s]")
    if push:
        header += ["left funnel", "re-entered", "re-entry [s] median (worst)"]
    rows = []
    for key, cr in jr.runs.items():
        s = summarise(cr)
        n = s["runs"]
        core = CONTROLLERS[key].kind == "core"
        row = [
            label(key),
            pct(s["success"], n),
            str(n - s["completed"]),
            f"{fmt(med(s, 'max_ratio'))} ({fmt(worst(s, 'max_ratio'))})",
            fmt(med(s, "tail_max_e")),
            fmt(med(s, "iae")),
            fmt(med(s, "rms")),
            fmt(med(s, "max_u")),
            fmt(med(s, "energy")),
            fmt(med(s, "chatter")),
            fmt(med(s, "tail_chatter")),
            fmt(med(s, "switch_share"), 2) if core else "—",
            fmt(med(s, "cap_share"), 2) if core else "—",
            fmt(med(s, "sat_share"), 2),
        ]
        if mujoco:
            row.append(fmt(med(s, "max_slip")))
        if push:
            row += [
                str(s["left_funnel"]),
                str(s["re_entered"]),
                f"{fmt(med(s, 'recovery'))} ({fmt(worst(s, 'recovery'))})",
            ]
        rows.append(row)
    return md_table(header, rows)


def success_matrix(ev: Evaluation, scenario: str) -> str:
    conds = conditions(ev.config.duration)
    cols = [c for c in conds.values() if ev.main(scenario, c.key) is not None]
    keys = MAIN_CONTROLLERS + EXTRA_CONTROLLERS
    rows = []
    for key in keys:
        row = [label(key)]
        for c in cols:
            jr = ev.main(scenario, c.key)
            if jr is None or key not in jr.runs:
                row.append("")
                continue
            s = summarise(jr.runs[key])
            cell = pct(s["success"], s["runs"])
            failed = s["runs"] - s["completed"]
            row.append(cell + (f" ({failed} failed)" if failed else ""))
        rows.append(row)
    return md_table(["controller"] + [c.label for c in cols], rows)


def sweep_tables(ev: Evaluation, scenario: str) -> str:
    jobs = ev.sweep(scenario)
    if not jobs:
        return ""
    rates = [f"{j.job.rate_hz:g} Hz" for j in jobs]
    succ, tail = [], []
    for key in MAIN_CONTROLLERS:
        srow, trow = [label(key)], [label(key)]
        for j in jobs:
            s = summarise(j.runs[key])
            failed = s["runs"] - s["completed"]
            srow.append(pct(s["success"], s["runs"]) + (f" ({failed} failed)" if failed else ""))
            trow.append(fmt(med(s, "tail_max_e")))
        succ.append(srow)
        tail.append(trow)
    return (
        "Success rate (funnel held throughout):\n\n"
        + md_table(["controller"] + rates, succ)
        + "\n\nMedian tail max |e| over the completed runs:\n\n"
        + md_table(["controller"] + rates, tail)
    )


def push_tables(ev: Evaluation) -> str:
    jobs = ev.pushes()
    if not jobs:
        return ""
    forces = [f"{push_force(j.job):g} N" for j in jobs]
    rows = []
    for key in MAIN_CONTROLLERS:
        row = [label(key)]
        for j in jobs:
            s = summarise(j.runs[key])
            n = s["runs"]
            failed = n - s["completed"]
            cell = f"{pct(s['success'], n)} held"
            if s["left_funnel"]:
                cell += f"; {s['re_entered']}/{s['left_funnel']} back"
                if s["recovery"] is not None:
                    cell += f" in {fmt(s['recovery']['median'], 2)} s"
            if failed:
                cell += f"; {failed} failed"
            row.append(cell)
        rows.append(row)
    return md_table(["controller"] + forces, rows)


def failure_table(ev: Evaluation, groups: Sequence[str] = ("main", "sweep", "push")) -> str:
    """Failure messages by controller, counted over the jobs of ``groups``."""
    counts: dict[tuple[str, str], int] = {}
    for jr in ev.results:
        if jr.job.group not in groups:
            continue
        for key, cr in jr.runs.items():
            for e in cr.errors:
                if e:
                    counts[(key, e)] = counts.get((key, e), 0) + 1
    if not counts:
        return "No run failed."
    rows = [[label(k), msg, str(n)] for (k, msg), n in sorted(counts.items())]
    return md_table(["controller", "failure", "runs"], rows)


def ratio(x: float) -> str:
    """A ratio: three decimals near 1, three significant digits otherwise."""
    if math.isnan(x):
        return "—"
    return f"{x:.3f}" if 0.1 <= abs(x) < 10.0 else fmt(x)


def success_gaps(ev: Evaluation, a: str, b: str, points: float = 5.0) -> tuple[list[str], list[str]]:
    """Jobs (main and sweep) where controller a held the funnel at least ``points``
    percentage points more often than b, and the reverse, as 'job: a % vs b %'."""
    fav_a, fav_b = [], []
    for jr in ev.results:
        if a not in jr.runs or b not in jr.runs or jr.job.group not in ("main", "sweep"):
            continue
        sa = 100.0 * float(jr.runs[a].metrics["success"].mean())
        sb = 100.0 * float(jr.runs[b].metrics["success"].mean())
        where = f"{SCENARIOS[jr.job.scenario].label}, {jr.job.condition.label}"
        if jr.job.group == "sweep":
            where += f", {jr.job.rate_hz:g} Hz"
        cell = f"{where}: {sa:.0f} % vs {sb:.0f} %"
        if sa >= sb + points:
            fav_a.append(cell)
        elif sb >= sa + points:
            fav_b.append(cell)
    return fav_a, fav_b


def plant_matrix(
    ev: Evaluation,
    scenario: str,
    keys: Sequence[str],
    group: str = "plant",
    controllers: Sequence[str] = MAIN_CONTROLLERS + EXTRA_CONTROLLERS,
) -> str:
    """Controllers × the conditions ``keys`` of ``group`` (the harder plants, or the
    MuJoCo conditions) on one scenario: success rate and median tail error."""
    header = ["controller"] + [k for k in keys]
    rows = []
    for key in controllers:
        row = [label(key)]
        for k in keys:
            jr = ev.main(scenario, k, group)
            if jr is None or key not in jr.runs:
                row.append("")
                continue
            s = summarise(jr.runs[key])
            failed = s["runs"] - s["completed"]
            row.append(
                f"{pct(s['success'], s['runs'])}, {fmt(med(s, 'tail_max_e'))}"
                + (f" ({failed} failed)" if failed else "")
            )
        rows.append(row)
    return md_table(header, rows)
