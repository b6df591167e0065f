"""omrctl.studies.eval.traction: the traction axis runs the recommended preset with the
model's grip (a finite f_max from the floor's μ, 1.25 × in the overestimated-grip
conditions) against the paper preset on the same runs, on MuJoCo; the size axis gives each
robot its own preset and draws the plant around that robot."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
import pytest

import omrctl
from omrctl.core.robots import size_axis
from omrctl.studies.eval import Job, SuiteConfig, build_jobs, jobs, run_job
from omrctl.studies.eval.traction import (
    FLOOR_MUS,
    GRIP_OVERESTIMATE,
    SIZE_SPREAD,
    size_conditions,
    size_key,
    traction_conditions,
)


def _spy(monkeypatch: pytest.MonkeyPatch) -> tuple[list[omrctl.Params], list[Any]]:
    """Records the parameters every core bank is built with and the plants' constants."""
    params: list[omrctl.Params] = []
    plants: list[Any] = []
    bank, engines = getattr(jobs, "ControllerBank"), dict(jobs.ENGINES)  # noqa: B009 (not re-exported)

    def spy_bank(ps: list[omrctl.Params]) -> Any:
        params.extend(ps)
        return bank(ps)

    def spy_engine(name: str) -> Any:
        def make(rows: Any, options: Any, disturbance: Any) -> Any:
            plants.extend(rows)
            return engines[name](rows, options, disturbance)

        return make

    monkeypatch.setattr(jobs, "ControllerBank", spy_bank)
    monkeypatch.setattr(jobs, "ENGINES", {k: spy_engine(k) for k in engines})
    return params, plants


def test_the_traction_conditions_cover_the_grid_the_world_and_the_overestimated_grip() -> None:
    conds = traction_conditions()
    assert len(conds) == 3 * 2 * 2 + 2 * 3 + 3
    for c in conds.values():
        o = c.mujoco
        assert c.engine == "mujoco" and c.spread == 0.3 and o.mu in FLOOR_MUS
        over = c.key.startswith("tr_over")
        assert c.model_mu == pytest.approx(GRIP_OVERESTIMATE * o.mu if over else o.mu)
        model = c.controller_model()
        assert model is not None and model.mu == c.model_mu and model.m == omrctl.RobotModel.paper().m
    opts = [c.mujoco for c in conds.values() if c.key.startswith("tr_mu")]
    grid = {(o.mu, o.motor_lag, o.gear_friction) for o in opts}
    assert grid == {(m, lag, f) for m in FLOOR_MUS for lag in (0.0, 0.002) for f in (0.0, 0.02)}
    assert conds["tr_slope_mu0.8"].mujoco.slope == pytest.approx(math.radians(3.0))
    assert conds["tr_payload_mu1"].mujoco.payload_mass == 5.0  # plant (11)'s default payload
    assert not any(c.undisturbed for c in conds.values())


def test_the_mujoco_group_still_runs_section_4s_model_without_a_limit() -> None:
    """The existing MuJoCo group gives the preset Section 4's robot as printed (μ = inf):
    no traction limit there, which is why the traction group states the grip."""
    cfg = SuiteConfig.quick()
    (mj,) = [j for j in build_jobs(cfg, 8.0, 8.0, mujoco=True) if j.group == "mujoco"]
    assert mj.condition.controller_model() is None
    assert math.isinf(omrctl.Params.recommended(1, omrctl.RobotModel.paper()).f_max)


def test_the_quick_suite_has_both_axes_and_none_of_mujoco_s_without_it() -> None:
    cfg = SuiteConfig.quick()
    built = build_jobs(cfg, 8.0, 8.0, mujoco=True)
    tr = [j for j in built if j.group == "traction"]
    size = [j for j in built if j.group == "size"]
    assert [j.condition.key for j in tr] == list(cfg.traction_conditions) and tr
    assert all(j.controllers == ("recommended", "paper") and j.duration == cfg.traction_duration for j in tr)
    assert {j.condition.engine for j in size} == {"model", "mujoco"}
    without = build_jobs(cfg, 8.0, 8.0, mujoco=False)
    assert not [j for j in without if j.group == "traction"]
    assert [j.condition.engine for j in without if j.group == "size"] == ["model"] * len(cfg.size_robots)
    full = SuiteConfig.full()
    assert set(full.traction_conditions) == set(traction_conditions()) and full.size_robots == tuple(size_axis())


@pytest.mark.parametrize("key", ["tr_mu0.5_lag0_fr0", "tr_over_mu0.8"])
def test_a_traction_job_runs_the_preset_with_the_limit_from_the_model_s_grip(
    monkeypatch: pytest.MonkeyPatch, key: str
) -> None:
    pytest.importorskip("mujoco", minversion="4", reason="mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')")
    params, plants = _spy(monkeypatch)
    cond = traction_conditions()[key]
    res = run_job(Job("traction", "circle2", cond, ("recommended", "paper"), 2, 1000.0, 0.05, 2023, 0.02, 8.0, 8.0))
    rec, paper = params[:2], params[2:]
    floor = cond.mujoco.mu
    model_mu = GRIP_OVERESTIMATE * floor if key.startswith("tr_over") else floor
    want = omrctl.Params.recommended(2, omrctl.RobotModel.paper().replace(mu=model_mu))
    assert rec == [want, want] and math.isfinite(want.f_max)
    grip = float(np.min(omrctl.RobotModel.paper().replace(mu=floor).grip_force))
    assert want.f_max == pytest.approx(omrctl.RECOMMENDED_GRIP_MARGIN * grip * model_mu / floor, rel=1e-12)
    assert all(math.isinf(p.f_max) for p in paper)
    # the robot is ±30 % off its model, the same draws for both presets
    assert plants[:2] == plants[2:] and all(p.m != 10.0 for p in plants)
    for k in ("recommended", "paper"):
        m = res.runs[k].metrics
        assert (m["max_slip"] >= 0.0).all() and (m["slip_time"] >= 0.0).all() and not np.isnan(m["max_slip_late"]).any()


def test_each_robot_gets_its_own_preset_and_a_plant_drawn_around_it(monkeypatch: pytest.MonkeyPatch) -> None:
    params, plants = _spy(monkeypatch)
    conds = size_conditions()
    assert set(conds) == {size_key(r, e) for r in size_axis() for e in ("model", "mujoco")}
    for name, robot in size_axis().items():
        cond = conds[size_key(name, "model")]
        assert cond.plant is not None and cond.plant.h_scale == pytest.approx(robot.m / 10.0)
        params.clear()
        plants.clear()
        run_job(Job("size", "circle1", cond, ("recommended",), 4, 1000.0, 0.01, 2023, 0.005, 8.0, 8.0))
        assert params == [omrctl.Params.recommended(1, robot)] * 4, name
        for p in plants:
            assert 1 - SIZE_SPREAD <= p.m / robot.m <= 1 + SIZE_SPREAD and p.m != robot.m, name
            assert (p.r, p.l) == (robot.r, robot.l)
            np.testing.assert_array_less(np.abs(np.asarray(p.a) / robot.a - 1.0), SIZE_SPREAD)
    assert len({str(p) for p in [omrctl.Params.recommended(1, r) for r in size_axis().values()]}) == len(size_axis())


def test_the_size_jobs_count_the_mujoco_runs_apart() -> None:
    cfg = replace(SuiteConfig.quick(), size_robots=tuple(size_axis())[:2], size_scenarios=("circle1", "circle2"))
    size = [j for j in build_jobs(cfg, 8.0, 8.0, mujoco=True) if j.group == "size"]
    assert len(size) == 2 * 2 * 2
    for j in size:
        mj = j.condition.engine == "mujoco"
        assert j.n_runs == (cfg.size_mujoco_runs if mj else cfg.n_runs)
        assert j.duration == (cfg.traction_duration if mj else cfg.duration)
