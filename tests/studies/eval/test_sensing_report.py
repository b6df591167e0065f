"""omrctl.studies.eval.sensing_report: the sensing axis's section of the report, its
targets judged from the runs, and a report of ``--only sensing``."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from omrctl.studies.eval import Evaluation, SuiteConfig, build_jobs, run_job, write_report
from omrctl.studies.eval.report import command
from omrctl.studies.eval.sensing_report import sensing_section, sensing_targets, tail_ratio
from tests.eval_helpers import with_metric

pytest.importorskip("mujoco")


@pytest.fixture(scope="module")
def sensing_eval() -> Evaluation:
    """The sensing group alone on the Case 1 circle with the stall: 2 runs of 1 s."""
    cfg = replace(SuiteConfig.quick().only("sensing"), mujoco_duration=1.0)
    jobs = build_jobs(cfg, 12.7, 20.0, mujoco=True)
    return Evaluation(cfg, {}, [run_job(j) for j in jobs], 0.0, 1)


def _verdicts(ev: Evaluation) -> dict[str, bool | None]:
    return {t: ok for t, _, ok in sensing_targets(ev)}


def test_the_section_has_every_mode_the_event_and_the_targets(sensing_eval: Evaluation) -> None:
    text = "\n".join(sensing_section(sensing_eval))
    assert "## Sensing on MuJoCo" in text and "### Slip events" in text and "**wheel 2 stalled**" in text
    for mode in ("true state", "estimator + fixes", "estimator, no fixes", "odometry"):
        assert f"| {mode} |" in text
    assert "### Targets with the estimator in the loop" in text
    assert "2048 counts per wheel revolution" in text and "50 Hz" in text
    assert sensing_section(replace(sensing_eval, results=[])) == []


def test_the_tail_ratio_is_paired_with_the_true_state_run(sensing_eval: Evaluation) -> None:
    r = tail_ratio(sensing_eval, "circle1", "fixes", "recommended")
    fixes = sensing_eval.main("circle1", "sn_fixes", "sensing")
    true = sensing_eval.main("circle1", "sn_true", "sensing")
    assert fixes is not None and true is not None
    want = fixes.runs["recommended"].metrics["tail_max_e"] / true.runs["recommended"].metrics["tail_max_e"]
    assert r.shape == (2,) and np.allclose(r, want)
    assert tail_ratio(sensing_eval, "circle2", "fixes", "recommended").size == 0  # not run


def test_the_targets_follow_the_runs(sensing_eval: Evaluation) -> None:
    chatter = "estimator + fixes: tail chattering index ≤ 30 V/s"
    flagged = "wheel 2 stalled: the slipping wheel flagged within 20 ms"
    calm = with_metric(sensing_eval, "recommended", "tail_chatter", 10.0, "sensing")
    loud = with_metric(sensing_eval, "recommended", "tail_chatter", 100.0, "sensing")
    assert _verdicts(calm)[chatter] is True and _verdicts(loud)[chatter] is False
    fast = with_metric(sensing_eval, "recommended", "flag_delay", 0.005, "sensing")
    never = with_metric(sensing_eval, "recommended", "flag_delay", math.inf, "sensing")
    assert _verdicts(fast)[flagged] is True and _verdicts(never)[flagged] is False
    assert any("flagged in 0 of the 2 runs with a slip above 0.05 m/s" in m for _, m, _ in sensing_targets(never))
    still = with_metric(fast, "recommended", "slip_event", 0.01, "sensing")  # nothing slipped: nothing to flag
    assert _verdicts(still)[flagged] is None
    assert sensing_targets(replace(sensing_eval, results=[])) == [("sensing axis", "not run", None)]


def test_a_report_of_only_the_sensing_group_has_its_sections_only(sensing_eval: Evaluation, tmp_path: Path) -> None:
    out = tmp_path / "EVALUATION.md"
    write_report(sensing_eval, out)
    text = out.read_text()
    assert "`omrctl evaluate --quick --only sensing`" in text and "**Partial run**" in text
    assert "## Sensing on MuJoCo" in text
    for absent in ("## The paper's claims", "## Setup", "## MuJoCo plant", "## Harder unknown dynamics"):
        assert absent not in text
    d = json.loads((tmp_path / "evaluation" / "results.json").read_text())
    assert {j["group"] for j in d["jobs"]} == {"sensing"}
    est = next(j for j in d["jobs"] if j["condition"] == "sn_stall_fixes")
    assert est["sensing"]["recommended"]["flag_delay"]["max"] < 1.0
    assert command(replace(SuiteConfig.full().only("sensing"), mujoco_runs=5)) == (
        "omrctl evaluate --only sensing --mujoco-runs 5"
    )
