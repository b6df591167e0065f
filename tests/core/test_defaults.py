"""omrctl.core.defaults: the paper's constants and the run conventions, and that the studies
take them from there (one fact, one place)."""

from __future__ import annotations

import inspect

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
    assert (defaults.RUN_SECONDS, defaults.RATE_HZ) == (20.0, 1000.0)
    assert set(defaults.__all__) == {"PAPER_XI0", "RATE_HZ", "RUN_SECONDS", "TAIL_WINDOW", "SWITCH_THRESHOLD"}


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
    full = SuiteConfig.full()
    assert (full.duration, full.rate_hz) == (defaults.RUN_SECONDS, defaults.RATE_HZ)


def test_the_commands_and_the_run_default_to_the_run_conventions() -> None:
    from omrctl.app.cli import _parser

    for command in ("reproduce", "simulate"):
        args = _parser().parse_args([command])
        assert (args.duration, args.rate) == (defaults.RUN_SECONDS, defaults.RATE_HZ), command
    sig = inspect.signature(omrctl.simulate)
    assert (sig.parameters["duration"].default, sig.parameters["rate_hz"].default) == (
        defaults.RUN_SECONDS,
        defaults.RATE_HZ,
    )
