"""omrctl.studies.eval.spec: what is compared: controller rows and their presets, the
conditions (the harder plants)."""

from __future__ import annotations

import numpy as np
import pytest

import omrctl
from omrctl.studies.eval import PRESETS, ControllerSpec, Job, conditions, plant_conditions, run_job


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
