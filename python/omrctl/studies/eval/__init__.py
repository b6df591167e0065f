"""Evaluation suite: the paper and recommended presets against baselines and ablations,
Monte Carlo robustness, a control-rate sweep, pushes, plants with unmodelled dynamics,
the MuJoCo robot as a plant, what the controller is told on it (the sensing axis,
:mod:`~omrctl.studies.eval.sensing`), and the recommended preset's targets.

``omrctl evaluate [--quick]`` runs it and writes a Markdown report (``docs/EVALUATION.md``
by default) with its plots in an ``evaluation/`` directory beside it and the numbers in
``evaluation/results.json``.

* :mod:`~omrctl.studies.eval.spec`: what is compared (controllers and their presets,
  scenarios, conditions, suite sizes);
* :mod:`~omrctl.studies.eval.draws`: the Monte Carlo draws, seeded per run;
* :mod:`~omrctl.studies.eval.jobs`: a job is one scenario under one condition at one rate,
  every controller times every run as one batch on :func:`omrctl.loop.run` (so every
  controller sees the same draws: paired comparisons); plant engines;
* :mod:`~omrctl.studies.eval.runner`: running the jobs on a local process pool or on any
  :class:`concurrent.futures.Executor` (a Dask cluster), with one progress bar;
* :mod:`~omrctl.studies.eval.stats`, :mod:`~omrctl.studies.eval.tables`, :mod:`~omrctl.studies.eval.claims`,
  :mod:`~omrctl.studies.eval.targets`, :mod:`~omrctl.studies.eval.figures`, :mod:`~omrctl.studies.eval.report`:
  the report.
"""

from .draws import Draws, draw_runs
from .jobs import (
    ENGINES,
    METRICS,
    TUNE_XI0,
    Batch,
    ControllerRuns,
    Job,
    JobResult,
    Trace,
    TuneJob,
    TuneResult,
    build_jobs,
    run_batch,
    run_job,
    tune_bandwidth,
)
from .report import results_dict, write_report
from .runner import Evaluation, evaluate, run_jobs
from .spec import (
    CONTROLLERS,
    EXTRA_CONTROLLERS,
    GROUPS,
    LOW_RATE_CONTROLLERS,
    MAIN_CONTROLLERS,
    MUJOCO_CONTROLLERS,
    PRESETS,
    PUSH_FORCE,
    SCENARIOS,
    SENSING_CONTROLLERS,
    Condition,
    ControllerSpec,
    Push,
    Scenario,
    SuiteConfig,
    conditions,
    mujoco_conditions,
    plant_conditions,
    push_condition,
    sensing_conditions,
)
from .stats import summarise
from .targets import targets_table

__all__ = [
    "ControllerSpec",
    "PRESETS",
    "Scenario",
    "Push",
    "Condition",
    "SuiteConfig",
    "Draws",
    "Job",
    "TuneJob",
    "Trace",
    "Batch",
    "ControllerRuns",
    "JobResult",
    "TuneResult",
    "Evaluation",
    "CONTROLLERS",
    "MAIN_CONTROLLERS",
    "EXTRA_CONTROLLERS",
    "MUJOCO_CONTROLLERS",
    "LOW_RATE_CONTROLLERS",
    "SCENARIOS",
    "METRICS",
    "ENGINES",
    "PUSH_FORCE",
    "TUNE_XI0",
    "conditions",
    "plant_conditions",
    "mujoco_conditions",
    "push_condition",
    "GROUPS",
    "SENSING_CONTROLLERS",
    "sensing_conditions",
    "draw_runs",
    "run_batch",
    "run_job",
    "tune_bandwidth",
    "run_jobs",
    "build_jobs",
    "evaluate",
    "summarise",
    "results_dict",
    "write_report",
    "targets_table",
]
