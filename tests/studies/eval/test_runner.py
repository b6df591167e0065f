"""omrctl.studies.eval.runner: running the suite. The full run is marked ``slow`` and is
excluded by default (``pytest -m slow`` runs it)."""

from __future__ import annotations

import pytest

from omrctl.studies.eval import Evaluation, Job, SuiteConfig, conditions, evaluate, run_jobs, runner
from omrctl.studies.eval.runner import push_force, run_one


@pytest.mark.slow
def test_full_evaluation_both_presets_hold_every_nominal_run() -> None:  # pragma: no cover
    ev = evaluate(SuiteConfig.full(), progress=False)
    for jr in ev.results:
        if jr.job.group == "main" and jr.job.condition.undisturbed:
            for preset in ("paper", "recommended"):
                assert jr.runs[preset].metrics["success"].all(), (preset, jr.job.title)


def test_the_jobs_run_longest_first_and_come_back_in_their_order() -> None:
    cond = conditions(0.2)["exact"]
    short = Job("main", "circle1", cond, ("paper",), 1, 500.0, 0.1, 7, 0.05, 10.0, 20.0)
    long = Job("main", "circle1", cond, ("paper", "pid"), 2, 500.0, 0.2, 7, 0.05, 10.0, 20.0)
    assert long.cost > short.cost
    seen: list[Job] = []

    def spy(job: Job, tick: object = None) -> object:
        seen.append(job)
        return run_one(job, tick)  # type: ignore[arg-type]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(runner, "run_one", spy)
        out = run_jobs([short, long], workers=1, progress=False)
    assert seen == [long, short]
    assert [r.job for r in out] == [short, long]  # type: ignore[union-attr]
    assert [len(r.runs["paper"].errors) for r in out] == [1, 2]  # type: ignore[union-attr]


def test_an_evaluation_finds_its_jobs_by_group_scenario_condition_rate_and_force(tiny_evaluation: Evaluation) -> None:
    ev = tiny_evaluation
    mc = ev.main("circle1", "mc")
    assert mc is not None and (mc.job.group, mc.job.scenario, mc.job.condition.key) == ("main", "circle1", "mc")
    assert ev.main("circle1", "mc", group="lowrate") is not mc
    assert ev.main("figure8", "mc") is None and ev.main("circle1", "nope") is None
    assert [r.job.condition.key for r in ev.group("plant")] == ["harder"]
    assert [r.job.rate_hz for r in ev.sweep("circle1")] == [200.0] and ev.sweep("line") == []
    assert [push_force(r.job) for r in ev.pushes()] == [100.0]
    assert push_force(mc.job) == 0.0
    assert set(ev.tuning) == {"pid", "ct"} and len(ev.results) == 10 and ev.workers == 1


def test_the_source_commit_is_this_checkouts_head() -> None:
    """Run from a git checkout, the report names the commit it ran from (the package sits
    four folders below the repository's root)."""
    import shutil
    import subprocess
    from pathlib import Path

    from omrctl.studies.eval.runner import source_commit

    root = Path(runner.__file__).resolve().parents[4]
    git = shutil.which("git")
    if git is None or not (root / ".git").exists():  # an installed wheel: no checkout to name
        assert source_commit() == "unknown"
        return
    head = subprocess.run([git, "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    assert source_commit() == head.stdout.strip() != ""
