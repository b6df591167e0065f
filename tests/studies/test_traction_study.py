"""omrctl.studies.traction_study: one run's figures on MuJoCo, the robot-size axis, and the
study's loops over the engine variants and the sizes (with the runs stubbed)."""

from __future__ import annotations

import importlib
import json
import math
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("mujoco", minversion="4", reason="mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')")

import omrctl
from omrctl.core.robots import size_axis
from omrctl.world.mujoco.model import ModelOptions, engine_variants

study = importlib.import_module("omrctl.studies.traction_study")


def test_one_run_measures_the_funnel_and_the_slip() -> None:
    robot = omrctl.RobotModel.paper().replace(mu=1.0)
    r = study.run_one(omrctl.Params.recommended(1, robot), robot, ModelOptions(), 1.2)
    assert set(r) == {"funnel_held", "max_ratio", "tail", "iae", "energy", "max_slip", "max_slip_after_1s",
                      "slip_time", "limited_share"}  # fmt: skip
    assert r["funnel_held"] is True and 0.0 < r["max_ratio"] < 1.0
    assert r["max_slip"] >= r["max_slip_after_1s"] >= 0.0 and 0.0 <= r["limited_share"] <= 1.0
    assert 0.0 <= r["slip_time"] <= 1.2 and r["energy"] > 0.0
    # the plant's own figures (MujocoPlant.slip_time, max_slip_late), not a second count
    lost = study.run_one(omrctl.Params.recommended(1, robot).replace(f_max=math.inf), robot, ModelOptions(), 1.2)
    assert lost["slip_time"] > 0.5 and lost["max_slip"] > 1.0 > r["max_slip"]


def test_the_study_runs_every_variant_and_size_in_both_cases(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    seen: list[tuple[Any, ...]] = []

    def fake(params: Any, robot: Any, options: Any, seconds: float) -> dict[str, Any]:
        seen.append((params, robot, options, seconds))
        return {"funnel_held": True}

    monkeypatch.setattr(study, "run_one", fake)
    assert study.main(["--seconds", "3", "--out", str(tmp_path / "rows.json")]) == 0
    rows = json.loads((tmp_path / "rows.json").read_text())
    n_variants = len(engine_variants())
    assert len(rows) == n_variants * 2 * 3 + 2 * 2 == len(seen)
    assert {s[3] for s in seen} == {3.0}
    inf = [s[0] for s, r in zip(seen, rows, strict=True) if r["preset"] == "recommended, f_max inf"]
    assert len(inf) == 2 * n_variants and all(math.isinf(p.f_max) for p in inf)
    over = [s for s, r in zip(seen, rows, strict=True) if r["preset"] == "recommended, grip overestimated 25 %"]
    assert [(s[1].mu, s[2].mu) for s in over] == [(0.625, 0.5)] * 2 + [(1.25, 1.0)] * 2
    assert len(capsys.readouterr().out.splitlines()) == len(rows)  # one JSON line per run
    seen.clear()
    assert study.main(["--sizes", "--seconds", "2"]) == 0
    robots = size_axis()
    assert [s[0] for s in seen[:2]] == [omrctl.Params.recommended(c, robots["2.5 kg, equal"]) for c in (1, 2)]
    assert [s[1] for s in seen] == [r for r in robots.values() for _ in (1, 2)]
