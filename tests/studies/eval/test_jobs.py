"""omrctl.studies.eval.jobs: a job is one scenario under one condition, every controller
times every run as one batch; the batch reproduces the one-run loop and records failures."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import omrctl
from omrctl.loop import simulate
from omrctl.loop.baselines import PID, Funnel, PIDGains
from omrctl.loop.metrics import compute_metrics
from omrctl.studies.eval import SCENARIOS, Evaluation, Job, SuiteConfig, conditions, draw_runs, run_job
from omrctl.studies.eval.jobs import build_jobs
from omrctl.world.plant import Plant


def test_batch_loop_reproduces_simulate_and_compute_metrics() -> None:
    """The batched loop (bank + PlantBank) gives the metrics of simulate() on the scalar
    Plant, run for run, for the core controller and a baseline."""
    duration, n = 3.0, 2
    cond = conditions(duration)["mc"]
    job = Job("main", "circle1", cond, ("paper", "pid"), n, 1000.0, duration, 7, 1.0, 10.0, 20.0)
    res = run_job(job)
    draws = draw_runs(SCENARIOS["circle1"], n, 7, cond.spread)
    funnel = Funnel.of(omrctl.Params.paper(1))
    for i in range(n):
        for key in ("paper", "pid"):
            ctrl = (
                omrctl.Controller(omrctl.Params.paper(1, seed=draws.seeds[i]))
                if key == "paper"
                else PID(PIDGains.from_bandwidth(10.0), funnel=funnel)
            )
            sim = simulate(
                ctrl, plant=Plant(draws.plants[i]), xi0=draws.xi0[i], duration=duration, rate_hz=1000.0, progress=False
            )
            m = compute_metrics(sim.t, sim.tracking_error, sim.rho, sim.u, sim.switch, tail_window=1.0)
            got = {k: float(v[i]) for k, v in res.runs[key].metrics.items()}
            want = {
                "max_ratio": max(m.max_ratio),
                "tail_max_e": max(m.tail_max_abs_e),
                "iae": sum(m.iae),
                "rms": math.sqrt(sum(r * r for r in m.rms)),
                "max_u": max(m.max_abs_u),
                "energy": m.control_energy,
                "chatter": max(m.chattering_index),
                "tail_chatter": max(m.tail_chattering_index),
                "switch_share": m.switch_share,
                "success": float(m.funnel_held),
            }
            for k, v in want.items():
                assert got[k] == pytest.approx(v, rel=1e-9, abs=1e-12), (key, i, k)


def test_failed_runs_are_recorded_not_raised() -> None:
    """The literal realisation overflows; its runs fail with a message, the others go on."""
    cond = conditions(6.0)["exact"]
    res = run_job(Job("main", "circle1", cond, ("literal", "paper"), 2, 1000.0, 6.0, 2023, 1.0, 10.0, 20.0))
    lit, ship = res.runs["literal"], res.runs["paper"]
    assert not lit.metrics["completed"].any() and not lit.metrics["success"].any()
    assert all(e for e in lit.errors)
    assert np.all(lit.metrics["fail_time"] > 0.0)
    assert ship.metrics["success"].all() and ship.errors == [None, None]


def test_mujoco_jobs_are_built_only_when_asked_and_skipped_with_a_note(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, tiny_evaluation: Evaluation
) -> None:
    cfg = SuiteConfig.quick()
    with_mj = build_jobs(cfg, 10.0, 20.0, mujoco=True)
    without = build_jobs(cfg, 10.0, 20.0, mujoco=False)
    assert [j for j in with_mj if j.group == "mujoco"]
    assert not [j for j in without if j.group == "mujoco"]
    assert len([j for j in with_mj if j.group == "mujoco"]) == len(cfg.mujoco_scenarios) * len(cfg.mujoco_conditions)
    on_mj = [j for j in with_mj if j.condition.engine == "mujoco"]  # the traction, size and sensing axes' too
    assert len(with_mj) - len(without) == len(on_mj) and not [j for j in without if j.condition.engine == "mujoco"]
    assert {j.group for j in with_mj} - {j.group for j in without} == {"mujoco", "sensing", "traction"}
    import omrctl.studies.eval.report as report
    import omrctl.studies.eval.traction_report as traction_report

    monkeypatch.setattr(report, "mujoco_available", lambda: False)
    monkeypatch.setattr(traction_report, "mujoco_available", lambda: False)
    ev = replace(tiny_evaluation, config=replace(tiny_evaluation.config, mujoco_scenarios=("circle1",),
                                                mujoco_conditions=("mj_base",), traction_scenarios=("circle1",),
                                                traction_conditions=("tr_mu1_lag0_fr0",)))  # fmt: skip
    out = tmp_path / "EVALUATION.md"
    report.write_report(ev, out)
    assert "## MuJoCo plant\n\nSkipped: the `mujoco` package is not installed" in out.read_text()
    assert "## Traction on MuJoCo\n\nSkipped: the `mujoco` package is not installed" in out.read_text()
