"""omrctl.studies.eval.sensing: the sensing axis's conditions, jobs, the estimator bank as
the loop's sensor, the slip events, and the per-run figures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from omrctl.studies.eval import GROUPS, Job, SuiteConfig, build_jobs, run_job, sensing_conditions
from omrctl.studies.eval.sensing import (
    EVENTS,
    MODES,
    SENSING_METRICS,
    STALL_WHEEL,
    EventPlant,
    OnBoard,
    Sensing,
    sensing_key,
)

pytest.importorskip("mujoco")


def _job(mode: str, event: str = "", duration: float = 1.0, controllers: tuple[str, ...] = ("recommended",)) -> Job:
    cond = sensing_conditions(duration)[sensing_key(mode, event)]
    return Job("sensing", "circle1", cond, controllers, 2, 1000.0, duration, 2023, 0.5 * duration, 12.7, 20.0)


def test_the_conditions_are_every_mode_without_and_with_each_event() -> None:
    conds = sensing_conditions(10.0)
    got = {(c.sensing.mode, c.sensing.event) for c in conds.values() if c.sensing is not None}
    assert got == {(m, e) for m in MODES for e in ("", *EVENTS)}
    assert set(MODES) == {"true", "fixes", "none", "odometry"} and set(EVENTS) == {"low_mu", "stall"}
    for c in conds.values():
        assert c.engine == "mujoco" and c.spread == 0.3 and not c.undisturbed
        assert c.sensing is not None
        assert c.sensing.window == ((5.0, 6.0) if c.sensing.event else (math.inf, math.inf))
    with pytest.raises(ValueError, match=r"Sensing\.mode must be one of true, fixes, none, odometry"):
        Sensing("gps")  # type: ignore[arg-type]


def test_the_sensing_group_runs_every_mode_per_scenario_and_the_events_on_the_first() -> None:
    full = [j for j in build_jobs(SuiteConfig.full(), 10.0, 20.0, mujoco=True) if j.group == "sensing"]
    nominal = [(j.scenario, j.condition.sensing.mode)
               for j in full if j.condition.sensing and not j.condition.sensing.event]  # fmt: skip
    assert sorted(nominal) == sorted((s, m) for s in SuiteConfig.full().sensing_scenarios for m in MODES)
    events = {(j.scenario, j.condition.sensing.event, j.condition.sensing.mode)
              for j in full if j.condition.sensing and j.condition.sensing.event}  # fmt: skip
    assert events == {("circle1", e, m) for e in EVENTS for m in MODES}
    assert all(set(j.controllers) >= {"paper", "recommended"} and j.rate_hz == 1000.0 for j in full)
    quick = [j for j in build_jobs(SuiteConfig.quick(), 10.0, 20.0, mujoco=True) if j.group == "sensing"]
    assert {(j.condition.sensing.mode, j.condition.sensing.event) for j in quick if j.condition.sensing} == {
        (m, e) for m in MODES for e in ("", "stall")
    }
    assert not [j for j in build_jobs(SuiteConfig.quick(), 10.0, 20.0, mujoco=False) if j.group == "sensing"]


def test_only_keeps_the_groups_named_and_refuses_an_unknown_one() -> None:
    cfg = SuiteConfig.quick().only("sensing")
    jobs = build_jobs(cfg, 10.0, 20.0, mujoco=True)
    assert jobs and {j.group for j in jobs} == {"sensing"}
    both = {j.group for j in build_jobs(SuiteConfig.quick().only("lowrate, sensing"), 10.0, 20.0, mujoco=True)}
    assert both == {"lowrate", "sensing"}
    with pytest.raises(ValueError, match=r"unknown group 'sensor' \(known: " + ", ".join(GROUPS) + r"\)"):
        SuiteConfig.quick().only("sensing,sensor")
    with pytest.raises(ValueError, match="no group named"):
        SuiteConfig.quick().only(" , ")


def test_each_row_of_the_estimator_bank_starts_at_its_own_pose() -> None:
    from omrctl.world.mujoco import MujocoPlant

    plant = MujocoPlant(n=3)
    xi0 = np.array([[0.1, 0.0, 0.2], [0.0, 0.15, -0.1], [0.05, 0.05, 0.0]])
    plant.reset(xi0)
    wrapped = EventPlant(plant, Sensing("fixes"))
    xi, xd = OnBoard(True, 3, 1, 0)(0.0, wrapped)
    assert np.allclose(xi, xi0, atol=1e-9)  # not the default pose_0 = 0 of every row
    assert np.all(np.isfinite(xd))


def test_the_stall_event_brakes_its_wheel_only_in_its_window() -> None:
    from omrctl.world.mujoco import MujocoPlant

    def spin(event: str, t_end: float) -> np.ndarray:
        plant = EventPlant(MujocoPlant(n=1), Sensing("true", event, 0.05) if event else Sensing("true"))  # type: ignore[arg-type]
        plant.reset(0.0)
        for _ in range(round(t_end / 1e-3)):
            plant.advance([[6.0, 6.0, 6.0]], 1e-3)  # a pure spin on the spot
        return np.asarray(plant.wheel_speeds())[0]

    free, braked = spin("", 0.5), spin("stall", 0.5)
    assert abs(braked[STALL_WHEEL]) < 0.2 * abs(free[STALL_WHEEL])
    after = spin("stall", 3.0)  # the window [0.05, 1.05) is over: the wheel turns again
    assert abs(after[STALL_WHEEL]) > 0.5 * abs(spin("", 3.0)[STALL_WHEEL])


def test_the_estimator_in_the_loop_differs_from_the_true_state_and_keeps_its_figures() -> None:
    true, est = run_job(_job("true")), run_job(_job("fixes"))
    t, e = true.runs["recommended"].metrics, est.runs["recommended"].metrics
    assert set(SENSING_METRICS) <= set(e)
    assert np.all(e["completed"] == 1.0) and np.all(e["est_failed"] == 0.0)
    assert not np.array_equal(t["tail_max_e"], e["tail_max_e"])  # the controller saw the estimate
    assert np.all(t["vel_err_rms"] == 0.0) and np.all(np.isnan(t["bias_end"]))
    assert np.all(e["vel_err_rms"] > 0.0) and np.all(np.abs(e["bias_end"]) < 0.1)
    blind = run_job(_job("none")).runs["recommended"].metrics
    assert np.all(e["drift_xy"] < 0.5 * blind["drift_xy"])  # the fixes pull the dead-reckoned pose back


def test_naive_odometry_tells_the_controller_a_worse_velocity_than_the_estimator() -> None:
    """The ablation the axis is for: at 2048 counts/rev one count over 1 ms is 3.07 rad/s of
    wheel rate (0.15 m/s at the rim of the r = 0.05 m wheel), which the one-sample difference
    passes on and the filter does not; the estimator's velocity error must be at least
    2x smaller, and the controller's tail chattering lower with it."""
    odo, est = run_job(_job("odometry")).runs["recommended"].metrics, run_job(_job("fixes")).runs["recommended"].metrics
    assert np.all(odo["completed"] == 1.0)
    assert np.all(odo["vel_err_rms"] > 2.0 * est["vel_err_rms"])
    assert np.all(odo["tail_chatter"] > est["tail_chatter"])
    assert np.all(np.isnan(odo["flag_delay"])) and np.all(np.isnan(odo["bias_end"]))


def test_a_stalled_wheel_is_flagged_during_the_event() -> None:
    jr = run_job(_job("fixes", "stall", duration=2.0))
    m = jr.runs["recommended"].metrics
    assert np.all(np.isfinite(m["flag_delay"])) and np.all(m["flag_delay"] < 1.0)
    assert np.all(m["vel_err_event"] > 0.0)
    assert np.all(m["slip_event"] > 0.05)  # the braked wheel slides on the floor
    calm = run_job(_job("fixes", duration=2.0)).runs["recommended"].metrics
    assert np.all(np.isnan(calm["slip_event"])) and np.all(np.isnan(calm["flag_delay"]))
