"""omrctl.app.one_run: one run of ``omrctl simulate`` as a library: its settings, its
plant, the report of metrics.json and the logged run (the command line is tests/app/test_cli.py)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import omrctl
from omrctl.app.one_run import PLANTS, RunSettings, make_plant, run, run_logged, run_report
from omrctl.core.params_io import preset_file
from omrctl.loop import simulate
from omrctl.world.plant import Plant, PlantParams

HEAVY = omrctl.RobotModel.paper().replace(m=12.0)


def test_settings_refuse_an_unknown_plant_and_a_rate_or_time_that_is_not_positive() -> None:
    pf = preset_file("paper", 1)
    assert PLANTS == ("model", "mujoco")
    with pytest.raises(ValueError, match="plant must be one of model, mujoco, got 'gazebo'"):
        RunSettings(pf, plant="gazebo")  # type: ignore[arg-type]
    for field, bad in (("rate_hz", 0.0), ("duration", -1.0), ("rate_hz", math.inf), ("duration", math.nan)):
        with pytest.raises(ValueError, match=f"{field} must be positive and finite"):
            RunSettings(pf, **{field: bad})  # type: ignore[arg-type]
    assert RunSettings(pf, rate_hz=200.0).label == "paper preset, Case 1, 200 Hz on plant (11)"
    assert RunSettings(pf, plant="mujoco", play="p.csv").label == "open-loop playback of p.csv, 1000 Hz on MuJoCo"


def test_the_model_plant_is_the_files_robot() -> None:
    plant = make_plant("model", PlantParams.of(HEAVY))
    assert isinstance(plant, Plant) and plant.params.m == 12.0


def test_a_run_is_the_closed_loop_of_its_file_from_the_papers_start() -> None:
    pf = preset_file("recommended", 2, HEAVY)
    res = run(RunSettings(pf, rate_hz=200.0, duration=0.5), progress=False)
    want = simulate(omrctl.Controller(pf.params), plant=Plant(PlantParams.of(HEAVY)), xi0=(0.1, 0.1, 0.1),
                    duration=0.5, rate_hz=200.0, progress=False)  # fmt: skip
    np.testing.assert_array_equal(res.xi, want.xi)
    np.testing.assert_array_equal(res.u, want.u)
    assert res.label == "recommended preset, Case 2, 200 Hz on plant (11)" and res.n_samples == 101


def test_the_report_is_json_with_the_settings_and_the_headline_figures() -> None:
    settings = RunSettings(preset_file("paper", 1), rate_hz=200.0, duration=0.5)
    res = run(settings, progress=False)
    report = json.loads(json.dumps(run_report(settings, res), allow_nan=False))
    assert (report["command"], report["preset"], report["case"], report["seed"]) == (
        "omrctl simulate", "paper", 1, omrctl.PAPER_SEED,
    )  # fmt: skip
    assert (report["params_file"], report["overrides"], report["plant"]) == (None, [], "model")
    assert report["funnel_held"] is True and report["completed"] is True and report["error"] is None
    assert report["max_ratio"] == list(res.metrics.max_ratio) and report["iae"] == list(res.metrics.iae)
    assert report["metrics"]["n_samples"] == 101
    broken = type(res)(**{**res.__dict__, "completed": False, "error": "input `xi[0]` is not finite"})
    bad = run_report(settings, broken)
    assert bad["funnel_held"] is False and bad["error"] == "input `xi[0]` is not finite"


def test_a_logged_run_is_the_run_and_its_sensor_log() -> None:
    settings = RunSettings(preset_file("paper", 1), rate_hz=200.0, duration=0.5)
    res, log = run_logged(settings, progress=False)
    assert res.n_samples == 101 and res.completed
    assert log.meta["source"] == "omrctl simulate" and log.meta["plant"] == "model"
    np.testing.assert_array_equal(log.t, res.t)
    np.testing.assert_array_equal(log.u, res.u)
    assert log.reference is not None  # closed loop: the reference is logged
    np.testing.assert_array_equal(log.reference, res.xi_d)
