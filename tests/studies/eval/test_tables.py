"""omrctl.studies.eval.tables: the report's number formats and Markdown tables."""

from __future__ import annotations

import math
import re
from dataclasses import replace

from omrctl.studies.eval import Evaluation
from omrctl.studies.eval.spec import CONTROLLERS
from omrctl.studies.eval.tables import (
    failure_table,
    fmt,
    job_table,
    md_table,
    pct,
    push_tables,
    ratio,
    success_gaps,
    sweep_tables,
)
from tests.eval_helpers import with_metric, without_group


def test_numbers_in_three_significant_digits() -> None:
    assert [fmt(x) for x in (0.0, 1.23456, 123456.0, 0.000123, -2.5, math.inf)] == [
        "0", "1.23", "1.23e+05", "1.23e-04", "-2.5", "∞",
    ]  # fmt: skip
    assert fmt(None) == fmt(math.nan) == "—" and fmt(3.14159, 2) == "3.1"
    assert (pct(1, 3), pct(0, 0)) == ("33 %", "—")
    assert (ratio(1.23456), ratio(0.05), ratio(math.nan)) == ("1.235", "0.05", "—")


def test_a_markdown_table_escapes_the_bars_in_its_cells() -> None:
    assert md_table(["a", "b|c"], [["1", "x|y"]]) == "| a | b\\|c |\n|---|---|\n| 1 | x\\|y |"


def test_a_job_table_has_a_row_per_controller_and_push_columns_for_a_push(tiny_evaluation: Evaluation) -> None:
    ev = tiny_evaluation
    mc, push = ev.main("circle1", "mc"), ev.main("circle1", "push")
    assert mc is not None and push is not None
    rows = job_table(mc).splitlines()
    assert len(rows) == 2 + len(mc.runs)
    assert [r.split(" | ")[0].lstrip("| ") for r in rows[2:]] == [CONTROLLERS[k].label for k in mc.runs]
    assert "re-entered" not in rows[0] and "re-entered" in job_table(push).splitlines()[0]
    cells = [len(re.split(r"(?<!\\)\|", r)) for r in rows]
    assert cells == [cells[0]] * len(rows) and cells[0] == 2 + 14  # every row has the header's 14 cells


def test_sweep_and_push_tables_are_empty_without_their_jobs(tiny_evaluation: Evaluation) -> None:
    ev = tiny_evaluation
    assert sweep_tables(ev, "circle1").startswith("Success rate (funnel held throughout):")
    assert "200 Hz" in sweep_tables(ev, "circle1")
    assert sweep_tables(without_group(ev, "sweep"), "circle1") == ""
    assert "100 N" in push_tables(ev).splitlines()[0]
    assert push_tables(without_group(ev, "push")) == ""


def test_failures_are_counted_by_controller_and_message(tiny_evaluation: Evaluation) -> None:
    assert failure_table(tiny_evaluation) == "No run failed."
    results = []
    for jr in tiny_evaluation.results:  # the literal realisation fails both runs, with two messages
        runs = dict(jr.runs)
        if "literal" in runs:
            runs["literal"] = replace(runs["literal"], errors=["overflow", "input `xi[0]` is not finite"])
        results.append(replace(jr, runs=runs))
    ev = replace(tiny_evaluation, results=results)
    lines = failure_table(ev).splitlines()
    n = sum(1 for jr in ev.results if jr.job.group in ("main", "sweep", "push") and "literal" in jr.runs)
    label = CONTROLLERS["literal"].label
    assert lines == [
        "| controller | failure | runs |",
        "|---|---|---|",
        f"| {label} | input `xi[0]` is not finite | {n} |",
        f"| {label} | overflow | {n} |",
    ]
    assert failure_table(ev, groups=("main",)).splitlines()[-1] == f"| {label} | overflow | 6 |"


def test_success_gaps_name_the_jobs_where_one_controller_held_more_often(tiny_evaluation: Evaluation) -> None:
    held, lost = with_metric(tiny_evaluation, "ct", "success", 1.0), "ct"
    ev = with_metric(held, "pid", "success", 0.0)
    fav_ct, fav_pid = success_gaps(ev, lost, "pid")
    jobs = [jr for jr in ev.results if jr.job.group in ("main", "sweep") and "pid" in jr.runs and "ct" in jr.runs]
    assert len(fav_ct) == len(jobs) and fav_pid == []
    assert all(cell.endswith(": 100 % vs 0 %") for cell in fav_ct)
    assert success_gaps(with_metric(ev, "pid", "success", 1.0), "ct", "pid") == ([], [])
