"""omrctl.studies.eval.claims: the paper's four claims and where the paper preset breaks,
each verdict from the runs' numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from omrctl.studies.eval import Evaluation
from omrctl.studies.eval.claims import _ratio_verdict, breaks, claims, paper_mechanism
from omrctl.studies.eval.stats import main_jobs, pooled_metric
from tests.eval_helpers import with_metric, without_group


def test_the_four_claims_in_order_with_the_counts_of_the_runs(tiny_evaluation: Evaluation) -> None:
    text = claims(tiny_evaluation)
    paragraphs = text.split("\n\n")
    assert [p[:6] for p in paragraphs] == ["**(i) ", "**(ii)", "**(iii", "**(iv)"]
    assert "The **paper preset** held the funnel in 4 of 4 undisturbed Monte Carlo runs" in paragraphs[0]
    lost = claims(with_metric(tiny_evaluation, "paper", "success", 0.0, group="main"))
    assert "The **paper preset** held the funnel in 0 of 4 undisturbed Monte Carlo runs" in lost


def test_the_paper_mechanism_is_the_cap_share_and_the_switch_share(tiny_evaluation: Evaluation) -> None:
    cap, q, text = paper_mechanism(tiny_evaluation)
    und = main_jobs(tiny_evaluation, undisturbed=True)
    assert cap == float(np.median(pooled_metric(und, "paper", "cap_share"))) > 0.99
    assert q == float(np.median(pooled_metric(und, "paper", "switch_share"))) <= 0.05
    assert "is a fixed linear law" in text and "with ϱ ≈ 0" in text
    _, _, uncapped = paper_mechanism(with_metric(tiny_evaluation, "paper", "cap_share", 0.5))
    assert "bound on a median 50 % of the steps" in uncapped and "fixed linear law" not in uncapped
    _, _, switched = paper_mechanism(with_metric(tiny_evaluation, "paper", "switch_share", 0.5))
    assert "for a median 50 % of the time" in switched and "ϱ ≈ 0" not in switched
    cap, _, none = paper_mechanism(with_metric(tiny_evaluation, "paper", "cap_share", math.nan))
    assert math.isnan(cap) and none == ""


@pytest.mark.parametrize(
    ("iae", "tail", "verdict"),
    [
        (1.06, 1.0, "supported: it helps"),
        (1.0, 1.06, "supported: it helps"),
        (0.94, 1.0, "contradicted: the variant without it tracks better"),
        (1.0, 1.0, "no measurable difference"),
        (1.05, 0.95, "no measurable difference"),
        (math.nan, 2.0, "not measured"),
    ],
)
def test_an_ablation_is_judged_by_five_per_cent(iae: float, tail: float, verdict: str) -> None:
    assert _ratio_verdict(iae, tail, "it helps") == verdict


def test_the_breaks_name_each_sweep_that_ran(tiny_evaluation: Evaluation) -> None:
    lines = breaks(tiny_evaluation).splitlines()
    assert lines[0].startswith("- **Control rate**, Case 1 circle: held the funnel in every run at every rate")
    assert lines[1].startswith("- **Pushes** (Case 1 circle, ±30 % plant): every run held the funnel up to 100 N.")
    assert not breaks(without_group(without_group(tiny_evaluation, "sweep"), "push")).startswith("- **Control rate**")
    lost = breaks(with_metric(tiny_evaluation, "paper", "success", 0.0, group="sweep")).splitlines()[0]
    assert "every run at every rate" not in lost
