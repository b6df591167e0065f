"""omrctl.studies.eval.traction_report: the traction and size sections judge each target
from the runs (made-up runs here, so that each verdict can be turned)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import omrctl
from omrctl.studies.eval import METRICS, ControllerRuns, Evaluation, Job, JobResult, SuiteConfig
from omrctl.studies.eval.traction import size_conditions, size_key, traction_conditions
from omrctl.studies.eval.traction_report import figures, size_section, traction_section

N = 4
GOOD = {"completed": 1.0, "success": 1.0, "max_ratio": 0.8, "tail_max_e": 1e-4, "iae": 0.2, "energy": 30.0,
        "max_slip": 0.2, "max_slip_late": 0.002, "slip_time": 0.004}  # fmt: skip
PAPER = {**GOOD, "iae": 0.5, "energy": 20.0}


def _runs(key: str, values: dict[str, float], **changes: list[float]) -> ControllerRuns:
    m = {k: np.full(N, values.get(k, 0.0)) for k in METRICS}
    for k, v in changes.items():
        m[k] = np.asarray(v, dtype=np.float64)
    return ControllerRuns(key, m, [None] * N, None)


def _job(
    group: str, cond_key: str, scenario: str = "circle1", changes: dict[str, list[float]] | None = None
) -> JobResult:
    cond = {**traction_conditions(), **size_conditions()}[cond_key]
    job = Job(group, scenario, cond, ("recommended", "paper"), N, 1000.0, 10.0, 2023, 5.0, 8.0, 8.0)  # type: ignore[arg-type]
    return JobResult(
        job, {"recommended": _runs("recommended", GOOD, **(changes or {})), "paper": _runs("paper", PAPER)}, 1.0
    )


def _ev(*results: JobResult) -> Evaluation:
    return Evaluation(replace(SuiteConfig.quick(), traction_runs=N), {}, list(results), 1.0, 1)


def test_figures_are_the_worst_runs_and_the_median_ratios_to_the_paper_preset() -> None:
    jr = _job(
        "traction", "tr_mu0.5_lag0_fr0", "circle2", {"max_slip": [0.1, 0.4, 0.2, 0.3], "iae": [0.1, 0.2, 0.3, 1.0]}
    )
    f = figures(jr)
    assert (f.runs, f.held, f.paper_held, f.max_slip) == (N, N, N, 0.4)
    assert f.f_max == omrctl.Params.recommended(2, omrctl.RobotModel.paper().replace(mu=0.5)).f_max
    assert f.iae_ratio == pytest.approx(0.5) and f.iae_ratio_max == pytest.approx(2.0)
    assert f.energy_ratio == pytest.approx(1.5) and f.tail_share == pytest.approx(1e-4 / (0.02 / 50))


def test_every_traction_target_is_met_on_good_runs_and_each_turns_on_its_own() -> None:
    base = [_job("traction", k) for k in ("tr_mu1_lag0_fr0", "tr_slope_mu1", "tr_over_mu1")]
    text = "\n".join(traction_section(_ev(*base)))
    assert "## Traction on MuJoCo" in text and "**not met**" not in text
    assert text.count("**met**") == 8 and "| μ 1, model μ 1.25 | Case 1 circle |" in text
    turned: dict[str, dict[str, list[float]]] = {
        "every floor μ, lag and gear friction: **not met** (3 of 4 runs; lost in: μ 1, lag 0 ms": {
            "success": [1, 1, 0, 1]
        },
        "for more than 20 ms in a run: **not met**": {"slip_time": [0.0, 0.021, 0.0, 0.0]},
        "≤ 0.05 m/s: **not met**": {"max_slip_late": [0.0, 0.0, 0.06, 0.0]},
        "ρ∞/50: **not met** (7 of 8 runs)": {"tail_max_e": [0.0, 0.0, 0.0011, 0.0]},
        "IAE ≤ 0.5× the paper preset's on the same runs: **not met**": {"iae": [0.2, 0.2, 0.3, 0.2]},
        "Energy ≤ 2× the paper preset's on the same runs: **not met**": {"energy": [30.0, 41.0, 30.0, 30.0]},
    }
    for verdict, change in turned.items():
        ev = _ev(_job("traction", "tr_mu1_lag0_fr0", changes=change), *base[1:])
        text = "\n".join(traction_section(ev))
        assert verdict in text, verdict
        assert text.count("**not met**") == 1, verdict
    over = _ev(*base[:2], _job("traction", "tr_over_mu1", changes={"success": [1, 0, 1, 1]}))
    assert "the funnel is still held: **not met** (3 of 4 runs)" in "\n".join(traction_section(over))


def test_the_size_target_counts_the_plant_11_runs_of_every_robot() -> None:
    robots = ["2.5 kg, equal", "60 kg, unequal"]
    ok = [_job("size", size_key(r, e)) for r in robots for e in ("model", "mujoco")]
    text = "\n".join(size_section(_ev(*ok)))
    assert "## Robot size" in text and "**Plant (11)**" in text and "**MuJoCo**" in text
    assert "off its model: **met** (2 robots, 8 of 8 runs)" in text
    lost = _job("size", size_key(robots[1], "model"), changes={"success": [0, 1, 1, 1]})
    text = "\n".join(size_section(_ev(ok[0], lost)))
    assert "**not met** (2 robots, 7 of 8 runs; lost in: 60 kg, unequal, plant (11) (Case 1 circle))" in text
    # a MuJoCo run lost does not count against the plant (11) target
    text = "\n".join(
        size_section(_ev(ok[0], _job("size", size_key(robots[0], "mujoco"), changes={"success": [0, 0, 1, 1]})))
    )
    assert "**met** (1 robots, 4 of 4 runs)" in text and "held the funnel in 2 of 4 runs" in text


def test_no_section_without_its_jobs() -> None:
    assert traction_section(_ev()) == [] and size_section(_ev()) == []
