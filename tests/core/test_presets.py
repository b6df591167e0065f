"""omrctl.core.presets: the parameter presets by name, registered once."""

from __future__ import annotations

import pytest

import omrctl
from omrctl.core.presets import FILE_PRESETS, PRESETS, preset_params

MODEL = omrctl.RobotModel.paper()


@pytest.mark.parametrize("case", [1, 2])
def test_each_preset_is_its_params_constructor(case: int) -> None:
    paper = omrctl.Params.paper(case)
    assert preset_params("paper", case) == paper == omrctl.Params.paper(case, seed=omrctl.PAPER_SEED)
    assert preset_params("paper", case, seed=7) == omrctl.Params.paper(case, seed=7) != omrctl.Params.paper(case)
    assert preset_params("recommended", case) == omrctl.Params.recommended(case, MODEL)
    start = preset_params("model start", case)
    assert start == omrctl.Params.paper(case).replace(theta_a_hat_0=MODEL.theta_a)
    assert start != omrctl.Params.paper(case)


def test_the_seed_is_for_the_paper_preset_and_the_model_for_the_recommended_one() -> None:
    heavy = omrctl.RobotModel(m=14.0, J=MODEL.J, r=MODEL.r, l=MODEL.l, a=MODEL.a, b=MODEL.b)
    assert preset_params("recommended", 2, seed=3) == preset_params("recommended", 2)
    assert preset_params("recommended", 2, model=heavy) == omrctl.Params.recommended(2, heavy)
    assert preset_params("recommended", 2, model=heavy) != preset_params("recommended", 2)
    assert preset_params("paper", 1, model=heavy) == omrctl.Params.paper(1)
    # the model start is the paper's nominal model whatever model is passed
    assert preset_params("model start", 1, model=heavy) == preset_params("model start", 1)


def test_an_unknown_preset_names_the_field_and_the_choices() -> None:
    with pytest.raises(omrctl.ParamError, match=r"`preset` must be one of paper, recommended, model start, got 'nope'"):
        preset_params("nope")


def test_a_registered_variant_is_seen_by_preset_params() -> None:
    PRESETS["test_doubled"] = lambda case, seed, model: omrctl.Params.paper(case, seed=seed).replace(k_s=4.0)
    try:
        assert preset_params("test_doubled", 2, seed=5) == omrctl.Params.paper(2, seed=5).replace(k_s=4.0)
    finally:
        del PRESETS["test_doubled"]
    assert "test_doubled" not in PRESETS


def test_a_parameter_file_starts_from_the_paper_or_the_recommended_preset() -> None:
    assert FILE_PRESETS == ("paper", "recommended")
    assert set(FILE_PRESETS) <= set(PRESETS)
