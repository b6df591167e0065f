"""Grip in RobotModel, the traction limit's parameters and outputs, and the recommended
preset for robots unlike Section 4's, from Python."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

import omrctl
from omrctl.core.params_io import dump_params, parse_params, preset_file


def test_the_grip_follows_the_mass_and_mu() -> None:
    # Section 4's robot never slips (the non-slip condition of (10)); a real floor's mu
    # gives the grip.
    assert omrctl.RobotModel.paper().mu == math.inf
    assert np.all(np.isinf(omrctl.RobotModel.paper().grip_force))
    paper = omrctl.RobotModel.paper().replace(mu=1.0)
    np.testing.assert_allclose(paper.load_share, [1 / 3] * 3)
    np.testing.assert_allclose(paper.normal_load, [10 * omrctl.GRAVITY / 3] * 3)
    heavy = paper.replace(m=30.0, mu=0.5)
    np.testing.assert_allclose(heavy.grip_force, [0.5 * 30 * omrctl.GRAVITY / 3] * 3)
    np.testing.assert_allclose(paper.rim_gain, np.asarray(paper.a) / paper.r)
    assert omrctl.RobotModel.from_dict(heavy.to_dict()) == heavy


@pytest.mark.parametrize(
    ("change", "field"),
    [({"mu": 0.0}, "model.mu"), ({"mu": math.nan}, "model.mu"), ({"load_share": (0.5, 0.4, 0.3)}, "model.load_share")],
)
def test_a_bad_grip_is_refused_by_name(change: dict[str, object], field: str) -> None:
    with pytest.raises(omrctl.ParamError, match=field.replace(".", r"\.")):
        omrctl.RobotModel.paper().replace(**change)  # type: ignore[arg-type]


@pytest.mark.parametrize("change", [{"m": 30.0}, {"m": 50.0}, {"J": 0.2}, {"J": 0.05}])
def test_the_recommended_preset_serves_robots_unlike_the_papers(change: dict[str, float]) -> None:
    model = omrctl.RobotModel.paper().replace(mu=1.0, **change)  # type: ignore[arg-type]
    p = omrctl.Params.recommended(1, model)
    assert p.g_o > 0 and p.b_max > p.g_o
    assert math.isfinite(p.f_max)
    assert p.f_max == pytest.approx(omrctl.RECOMMENDED_GRIP_MARGIN * min(model.grip_force))
    omrctl.Controller(p)


def test_a_robot_that_cannot_be_served_names_its_property() -> None:
    weak = omrctl.RobotModel.paper().replace(a=1e-6)
    with pytest.raises(omrctl.ParamError, match=r"model\.a"):
        omrctl.Params.recommended(1, weak)


def test_the_paper_preset_has_no_limit_and_the_outputs_report_it() -> None:
    p = omrctl.Params.paper(1)
    assert p.f_max == math.inf
    # So has the recommended preset of a robot that never slips (Section 4's).
    assert omrctl.Params.recommended(1, omrctl.RobotModel.paper()).f_max == math.inf
    c = omrctl.Controller(p)
    out = c.step(0.0, (0.1, 0.1, 0.1), (0, 0, 0), (0.5, 0, 0), (0, 0.2, 0), (-0.08, 0, 0))
    assert not out.traction_limited and out.force_scale == 1.0
    limited = omrctl.Controller(p.replace(f_max=1.0))
    out = limited.step(0.0, (0.1, 0.1, 0.1), (0, 0, 0), (0.5, 0, 0), (0, 0.2, 0), (-0.08, 0, 0))
    f = np.asarray(p.rim_gain) * np.asarray(out.u)  # at rest: no back-EMF
    assert out.traction_limited and 0 < out.force_scale < 1
    assert np.abs(f).max() <= 1.0 + 1e-9


def test_the_grip_is_in_parameter_files() -> None:
    model = omrctl.RobotModel.paper().replace(mu=0.6)
    text = dump_params(preset_file("recommended", 1, model), "toml")
    assert "mu = 0.6" in text and "load_share" in text and "f_max" in text
    back = parse_params(tomllib.loads(text))
    assert back.model == model
    assert back.params.f_max == pytest.approx(0.8 * 0.6 * 10 * omrctl.GRAVITY / 3)
