"""The evaluation suite (omrctl.studies.eval); the baselines it runs (omrctl.loop.baselines)
are tested in tests/loop/test_baselines.py.

``omrctl evaluate --quick`` runs end to end here; the full run is marked ``slow`` and is
excluded by default (``pytest -m slow`` runs it).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import omrctl
from omrctl.loop.baselines import (
    PID,
    Funnel,
    PIDGains,
)
from omrctl.studies.eval import (
    PRESETS,
    SCENARIOS,
    ControllerSpec,
    Job,
    SuiteConfig,
    conditions,
    draw_runs,
    evaluate,
    plant_conditions,
    results_dict,
    run_job,
)
from omrctl.studies.eval.jobs import build_jobs
from omrctl.loop.metrics import MetricsAccumulator, compute_metrics
from omrctl.world.plant import Plant, PlantParams
from omrctl.loop import simulate


def test_quick_evaluation_writes_the_report_and_both_presets_hold_the_funnel(
    tmp_path: Path,
) -> None:
    out = tmp_path / "report" / "EVALUATION.md"
    proc = subprocess.run(
        [sys.executable, "-m", "omrctl", "evaluate", "--quick", "--out", str(out), "--no-progress"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    text = out.read_text()
    for heading in ("## The paper's claims, measured", "## The recommended preset's targets", "### Baseline tuning",
                    "### Push recovery", "### Control-rate sweep", "### Failures", "## ±30 % Monte Carlo at 200 Hz",
                    "## MuJoCo plant"):
        assert heading in text
    for claim in ("**(i)", "**(ii)", "**(iii)", "**(iv)"):
        assert claim in text
    figs = out.parent / "evaluation"
    for name in ("tuning", "success", "mc_boxplots", "exact_boxplots", "traces_circle1",
                 "push_sweep", "push_traces", "rate_sweep"):
        png = figs / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
        assert f"evaluation/{name}.png" in text
    results = json.loads((figs / "results.json").read_text())
    assert results["command"] == "omrctl evaluate --quick"
    assert results["workers"] >= 1
    groups = {j["group"] for j in results["jobs"]}
    assert groups == {"main", "sweep", "push", "plant", "lowrate", "mujoco"}
    assert "shipped" not in text
    nominal = [j for j in results["jobs"] if j["group"] == "main" and j["condition"] in ("exact", "mc")]
    assert {j["scenario"] for j in nominal} == set(SCENARIOS)
    for j in nominal:
        for preset in ("paper", "recommended"):
            c = j["controllers"][preset]
            assert c["runs"] == SuiteConfig.quick().n_runs
            assert c["success"] == c["runs"], (preset, j["scenario"], j["condition"], c)
            assert c["max_ratio"]["max"] < 1.0
        assert set(j["controllers"]) >= {"paper", "recommended", "literal", "no_composite", "no_pp", "no_switch",
                                         "pid", "ct", "no_fuzzy", "rec_no_adapt", "rec_no_composite",
                                         "rec_no_fuzzy", "ct_no_eta"}
        # The mechanism the claims rest on (docs/derivation.md §4, §9): the paper preset's
        # b_max cap binds on every step but the first on the circles and the line (share
        # 1 - 1/6000 on 6 s at 1 kHz) and on >= 99.7 % of the steps of the figure-eight; the
        # recommended preset's adaptive law is in charge after the first second (least
        # share in a run measured 0.984, Case 2 circle). Margins: 0.7 points and 8 points.
        paper, rec = j["controllers"]["paper"], j["controllers"]["recommended"]
        assert paper["cap_share"]["min"] > 0.99, (j["scenario"], paper["cap_share"])
        assert rec["late_switch_share"]["min"] > 0.9, (j["scenario"], rec["late_switch_share"])
        assert paper["switch_share"]["median"] < 0.1 < rec["switch_share"]["median"]
    assert "## Harder unknown dynamics" in text
    assert (figs / "plant_harder_boxplots.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    harder = [j for j in results["jobs"] if j["group"] == "plant"]
    assert [j["condition"] for j in harder] == ["harder"]
    # the paper's plant in the main group is not the harder one: the paper preset's tail error differs
    mc = next(j for j in nominal if j["scenario"] == "circle1" and j["condition"] == "mc")
    tail = [j["controllers"]["paper"]["tail_max_e"]["median"] for j in (harder[0], mc)]
    ratio = tail[0] / tail[1]
    assert ratio > 2.0, ratio
    mj = [j for j in results["jobs"] if j["group"] == "mujoco"]
    assert mj and set(mj[0]["controllers"]) == {"paper", "recommended", "pid", "ct"}
    # every MuJoCo row records its wheel slip (the spin-up at the start slips by metres per second)
    assert all(c["max_slip"]["min"] > 0.0 for c in mj[0]["controllers"].values())
    assert "| target | measured (recommended preset) | verdict |" in text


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
            ctrl = (omrctl.Controller(omrctl.Params.paper(1, seed=draws.seeds[i])) if key == "paper"
                    else PID(PIDGains.from_bandwidth(10.0), funnel=funnel))
            sim = simulate(ctrl, plant=Plant(draws.plants[i]), xi0=draws.xi0[i], duration=duration,
                           rate_hz=1000.0, progress=False)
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


def test_draws_start_strictly_inside_the_funnel_and_repeat() -> None:
    sc = SCENARIOS["circle1"]
    d = draw_runs(sc, 50, 2023, 0.3)
    e0 = d.xi0 - np.asarray(sc.reference(0.0)[0])
    assert np.all(np.abs(e0) < 0.95 * 0.5)
    assert np.all((d.xi0 >= 0.0) & (d.xi0 <= 0.2))
    again = draw_runs(sc, 50, 2023, 0.0)
    np.testing.assert_array_equal(again.xi0, d.xi0)  # the spread does not change the poses
    assert again.seeds == d.seeds
    assert all(p == PlantParams() for p in again.plants)
    for p in d.plants:
        assert 0.7 * 10.0 <= p.m <= 1.3 * 10.0 and p.r == PlantParams().r


def test_failed_runs_are_recorded_not_raised() -> None:
    """The literal realisation overflows; its runs fail with a message, the others go on."""
    cond = conditions(6.0)["exact"]
    res = run_job(Job("main", "circle1", cond, ("literal", "paper"), 2, 1000.0, 6.0, 2023, 1.0, 10.0, 20.0))
    lit, ship = res.runs["literal"], res.runs["paper"]
    assert not lit.metrics["completed"].any() and not lit.metrics["success"].any()
    assert all(e for e in lit.errors)
    assert np.all(lit.metrics["fail_time"] > 0.0)
    assert ship.metrics["success"].all() and ship.errors == [None, None]


def _tiny() -> SuiteConfig:
    """A reduced configuration: every group of jobs, 2 runs of 1 s at 500 Hz."""
    return SuiteConfig(
        name="tiny", n_runs=2, duration=1.0, rate_hz=500.0, scenarios=("circle1",),
        disturbed_scenarios=("circle1",), sweep_rates=(200.0,), sweep_runs=2, sweep_scenarios=("circle1",),
        push_forces=(100.0,), push_runs=2, tune_omegas=(4.0, 16.0), plant_scenarios=("circle1",),
        plant_conditions=("harder",), tail_window=0.5,
    )


def _numbers(ev: object) -> dict[str, object]:
    d = results_dict(ev)  # type: ignore[arg-type]
    for key in ("started", "wall_time_s", "workers", "meta"):
        d.pop(key)
    for j in d["jobs"]:
        j.pop("wall_time_s")
    return d


def test_a_dask_cluster_gives_the_local_numbers() -> None:
    """The reduced configuration (_tiny: every group, 2 runs of 1 s) on a
    LocalCluster of 2 worker processes against the same jobs in this process."""
    distributed = pytest.importorskip("dask.distributed")
    local = evaluate(_tiny(), workers=1, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        remote = evaluate(_tiny(), workers=2, progress=False, executor=client.get_executor())
    assert remote.meta["executor"] != local.meta["executor"]
    assert _numbers(remote) == _numbers(local)
    assert len(remote.results) == len(local.results) == 10


def test_scheduler_option_without_dask_names_the_extra() -> None:
    code = ("import sys; sys.modules['dask'] = None; sys.modules['dask.distributed'] = None\n"
            "from omrctl.app.cli import main; sys.exit(main(['evaluate', '--scheduler', 'tcp://127.0.0.1:1',"
            " '--no-progress']))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "omrctl[distributed]" in proc.stderr


def test_a_controller_row_names_its_preset() -> None:
    p = ControllerSpec("x", "x", "core", (("k_s", 2.0),)).core_params(1, 7, 12.0)
    assert p == omrctl.Params.paper(1, seed=7).replace(k_s=2.0, u_max=12.0)
    PRESETS["test_doubled"] = lambda case, seed, model: omrctl.Params.paper(case, seed=seed).replace(k_s=4.0)
    try:
        q = ControllerSpec("y", "y", "core", preset="test_doubled").core_params(2, 7, 6.0)
        assert q == omrctl.Params.paper(2, seed=7).replace(k_s=4.0, u_max=6.0)
    finally:
        del PRESETS["test_doubled"]
    with pytest.raises(KeyError, match="unknown preset 'nope'"):
        ControllerSpec("z", "z", "core", preset="nope").core_params(1, 7, 12.0)


def test_every_harder_plant_makes_the_paper_preset_work_harder() -> None:
    """Each plant option, alone, raises the paper preset's tail error and control
    energy against the paper's plant on the same draws (2 runs of 6 s). Measured: tail
    x1.2 (payload) to x4.9 (friction), energy x1.3 (h x10) to x2.9 (friction)."""
    def job(cond: object) -> dict[str, np.ndarray]:
        j = Job("plant", "circle1", cond, ("paper",), 2, 1000.0, 6.0, 7, 2.0, 10.0, 20.0)  # type: ignore[arg-type]
        return run_job(j).runs["paper"].metrics

    m0 = job(conditions(6.0)["mc"])
    for key, cond in plant_conditions().items():
        m = job(cond)
        assert np.all(m["tail_max_e"] > 1.1 * m0["tail_max_e"]), (key, m["tail_max_e"], m0["tail_max_e"])
        assert np.all(m["energy"] > 1.2 * m0["energy"]), (key, m["energy"], m0["energy"])


def test_the_recommended_row_is_the_recommended_preset_whatever_the_seed() -> None:
    want = omrctl.Params.recommended(2, omrctl.RobotModel.paper()).replace(u_max=12.0)
    spec = ControllerSpec("r", "r", "core", preset="recommended")
    assert spec.core_params(2, 7, 12.0) == spec.core_params(2, 8, 12.0) == want
    assert omrctl.Params.paper(2, seed=7) != omrctl.Params.paper(2, seed=8)  # the paper preset's seed matters


def test_cap_and_late_switch_shares_count_their_intervals() -> None:
    """2 s at 1 ms: the cap flag on for t < 0.5 s, varrho = 1 from t = 1.5 s on: the cap
    share is 0.25 of the run and the late share (after t = 1 s) is 0.5 of [1, 2] s."""
    t = np.arange(2001) * 1e-3
    k = t.size
    acc = MetricsAccumulator(1, t_end=float(t[-1]), tail_window=0.5, period=1e-3, settle_time=1.0)
    z = np.zeros((k, 1, 3))
    q = np.where(t >= 1.5 - 1e-9, 1.0, 0.0)[:, None]
    cap = (t < 0.5 - 1e-9)[:, None]
    for part in (slice(0, 700), slice(700, k)):  # two blocks: the sums carry over
        acc.update(t[part], z[part], z[part] + 1.0, z[part], q[part], dt=1e-3, capped=cap[part])
    s = acc.summary()
    assert s["cap_share"][0] == pytest.approx(0.25, abs=1e-9)
    assert s["late_switch_share"][0] == pytest.approx(0.5, abs=1e-9)
    assert s["switch_share"][0] == pytest.approx(0.25, abs=1e-9)


def test_mujoco_jobs_are_built_only_when_asked_and_skipped_with_a_note(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    cfg = SuiteConfig.quick()
    with_mj = build_jobs(cfg, 10.0, 20.0, mujoco=True)
    without = build_jobs(cfg, 10.0, 20.0, mujoco=False)
    assert [j for j in with_mj if j.group == "mujoco"]
    assert not [j for j in without if j.group == "mujoco"]
    assert len(with_mj) - len(without) == len(cfg.mujoco_scenarios) * len(cfg.mujoco_conditions)
    import omrctl.studies.eval.report as report

    monkeypatch.setattr(report, "mujoco_available", lambda: False)
    ev = evaluate(_tiny(), workers=1, progress=False)
    ev.config = replace(ev.config, mujoco_scenarios=("circle1",), mujoco_conditions=("mj_base",))
    out = tmp_path / "EVALUATION.md"
    report.write_report(ev, out)
    assert "## MuJoCo plant\n\nSkipped: the `mujoco` package is not installed" in out.read_text()


@pytest.mark.slow
def test_full_evaluation_both_presets_hold_every_nominal_run() -> None:  # pragma: no cover
    ev = evaluate(SuiteConfig.full(), progress=False)
    for jr in ev.results:
        if jr.job.group == "main" and jr.job.condition.undisturbed:
            for preset in ("paper", "recommended"):
                assert jr.runs[preset].metrics["success"].all(), (preset, jr.job.title)
