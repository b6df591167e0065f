"""omrctl.core.robots: the robot-size axis and the preset every robot of it gets."""

from __future__ import annotations

import math

import numpy as np
import pytest

import omrctl
from omrctl.core.robots import SIZE_AXIS_MU, size_axis


def test_the_size_axis_has_each_size_with_equal_and_unequal_motors() -> None:
    axis = size_axis()
    assert list(axis) == [
        "2.5 kg, equal", "2.5 kg, unequal", "compact 10 kg, equal", "compact 10 kg, unequal", "60 kg, equal",
        "60 kg, unequal", "Section 4 + 30 kg, unequal", "Section 4 + 30 kg, equal",
    ]  # fmt: skip
    sizes = {"2.5 kg": (2.5, 0.02, 0.03, 0.12), "compact 10 kg": (10.0, 0.15, 0.05, 0.2),
             "60 kg": (60.0, 4.0, 0.1, 0.45), "Section 4 + 30 kg": (40.0, 0.85, 0.05, 0.4)}  # fmt: skip
    for size, constants in sizes.items():
        eq, uneq = axis[f"{size}, equal"], axis[f"{size}, unequal"]
        for robot in (eq, uneq):
            assert (robot.m, robot.J, robot.r, robot.l) == constants and robot.mu == SIZE_AXIS_MU
            np.testing.assert_allclose(robot.b, 0.05 * np.asarray(robot.a))  # Section 4's b_i / a_i
        assert np.ptp(eq.a) == 0.0 < np.ptp(uneq.a) and np.mean(eq.a) == pytest.approx(np.mean(uneq.a), rel=1e-12)
    paper = omrctl.RobotModel.paper()
    np.testing.assert_array_equal(axis["Section 4 + 30 kg, unequal"].a, paper.a)


def test_every_robot_gets_its_own_preset_with_a_finite_traction_limit() -> None:
    presets = []
    for name, robot in size_axis().items():
        for case in (1, 2):
            p = omrctl.Params.recommended(case, robot)
            grip = float(np.min(robot.grip_force))
            assert math.isfinite(p.f_max) and p.f_max == omrctl.RECOMMENDED_GRIP_MARGIN * grip, name
            presets.append(p)
    assert all(a != b for i, a in enumerate(presets) for b in presets[i + 1 :])
