"""omrctl.core.defaults: the paper's constants and the run conventions, and that the studies
take them from there (one fact, one place)."""

from __future__ import annotations

import numpy as np

import omrctl
from omrctl.core import defaults
from omrctl.loop.metrics import MetricsAccumulator
from omrctl.studies import faults
from omrctl.studies.eval import SuiteConfig
from omrctl.studies.eval.jobs import TUNE_XI0
from omrctl.world.references import Circle


def test_the_constants_are_the_papers() -> None:
    assert defaults.PAPER_XI0 == (0.1, 0.1, 0.1)
    assert defaults.TAIL_WINDOW == 5.0
    assert defaults.SWITCH_THRESHOLD == 0.5
    assert set(defaults.__all__) == {"PAPER_XI0", "TAIL_WINDOW", "SWITCH_THRESHOLD"}


def test_the_paper_start_is_strictly_inside_the_funnel_of_both_cases() -> None:
    xd0 = np.asarray(Circle()(0.0)[0])
    for case in (1, 2):
        rho_0 = np.asarray(omrctl.Params.paper(case).rho_0)
        assert np.all(np.abs(np.asarray(defaults.PAPER_XI0) - xd0) < rho_0)


def test_the_studies_use_these_values() -> None:
    assert faults.XI0 == TUNE_XI0 == defaults.PAPER_XI0
    assert SuiteConfig.full().tail_window == defaults.TAIL_WINDOW
    acc = MetricsAccumulator(1, t_end=1.0)
    assert (acc.tail_window, acc.switch_threshold) == (defaults.TAIL_WINDOW, defaults.SWITCH_THRESHOLD)
