"""The world's setting checks: a good value comes back as a float, a bad one is refused
with the setting's name and the value."""

from __future__ import annotations

import math

import numpy as np
import pytest

from omrctl.world.checks import nonnegative, positive


def test_good_values_come_back_as_floats() -> None:
    assert positive("timestep", 2) == 2.0 and type(positive("timestep", np.float32(0.5))) is float
    assert nonnegative("motor_lag", 0) == 0.0 and nonnegative("motor_lag", 1e-3) == 1e-3


@pytest.mark.parametrize("bad", [0.0, -1.0, math.inf, math.nan])
def test_positive_refuses_zero_negative_and_non_finite_by_name(bad: float) -> None:
    with pytest.raises(ValueError, match=r"^timestep must be positive and finite, got"):
        positive("timestep", bad)


@pytest.mark.parametrize("bad", [-1e-12, math.inf, -math.inf, math.nan])
def test_nonnegative_refuses_negative_and_non_finite_by_name(bad: float) -> None:
    with pytest.raises(ValueError, match=r"^gear_friction must be >= 0 and finite, got"):
        nonnegative("gear_friction", bad)


def test_the_world_refuses_through_them() -> None:
    from omrctl.world.mujoco import ModelOptions
    from omrctl.world.sensors import RateGyro

    with pytest.raises(ValueError, match="timestep must be positive"):
        ModelOptions(timestep=0.0)
    with pytest.raises(ValueError, match="sigma must be >= 0"):
        RateGyro(sigma=-1.0)
