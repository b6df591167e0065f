"""omrctl.studies.eval.targets: the recommended preset's targets, measured and judged."""

from __future__ import annotations

from omrctl.studies.eval import Evaluation, targets_table
from omrctl.studies.eval.stats import main_jobs, pooled
from tests.eval_helpers import with_metric, without_group


def _rows(ev: Evaluation) -> list[list[str]]:
    return [[c.strip() for c in line.strip("|").split(" | ")] for line in targets_table(ev).splitlines()[2:]]


def test_the_table_has_every_target_with_its_verdict(tiny_evaluation: Evaluation) -> None:
    ev = tiny_evaluation
    head = targets_table(ev).splitlines()[0]
    assert head == "| target | measured (recommended preset) | verdict |"
    rows = _rows(ev)
    assert len(rows) == 5 + 5 + 4 + 1  # two rates, the harder plants, the noise
    assert all(r[2] in ("**met**", "**not met**") for r in rows)
    assert rows[0][0] == "±30 % MC, 1 scenarios, 500 Hz: funnel held in 100 % of runs"
    mc = [jr for jr in main_jobs(ev, undisturbed=True) if jr.job.condition.key == "mc"]
    s, c, n = pooled(mc, "recommended")
    assert rows[0][1] == f"{s} of {n} ({100 * s / n:.0f} %; {n - c} failed)"
    assert rows[5][0].endswith("200 Hz: funnel held in 100 % of runs")  # the low rate


def test_a_run_that_loses_the_funnel_fails_the_target(tiny_evaluation: Evaluation) -> None:
    held = _rows(with_metric(tiny_evaluation, "recommended", "success", 1.0, group="main"))
    lost = _rows(with_metric(tiny_evaluation, "recommended", "success", 0.0, group="main"))
    assert held[0][2] == "**met**" and held[0][1].startswith("2 of 2 (100 %")
    assert lost[0][2] == "**not met**" and lost[0][1].startswith("0 of 2 (0 %")
    chatter = _rows(with_metric(tiny_evaluation, "recommended", "tail_chatter", 11.0))
    assert chatter[-1][2] == "**not met**" and "median 11 V/s" in chatter[-1][1]


def test_groups_that_did_not_run_are_not_judged(tiny_evaluation: Evaluation) -> None:
    ev = without_group(without_group(tiny_evaluation, "lowrate"), "plant")
    rows = _rows(ev)
    assert ["±30 % Monte Carlo at 200 Hz", "not run", "—"] in rows
    assert ["harder unknown dynamics", "not run", "—"] in rows
    assert len(rows) == 5 + 1 + 1 + 1
