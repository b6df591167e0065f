"""The traction limit on the MuJoCo robot (docs/derivation.md §10): the recommended preset
at 12 V with the model's grip holds the funnel and its wheels barely slip; with the limit
off (f_max = inf) the same preset spins its wheels and leaves the funnel."""

from __future__ import annotations

import math

import numpy as np
import pytest

import omrctl.world.mujoco

pytest.importorskip("mujoco", minversion="4", reason="mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')")

import omrctl
from omrctl.world.mujoco import MujocoPlant


def _run(params: omrctl.Params, robot: omrctl.RobotModel) -> tuple[omrctl.SimResult, np.ndarray]:
    plant = MujocoPlant(robot).single(record_slip=True)
    res = omrctl.simulate(omrctl.Controller(params), plant=plant, xi0=(0.1, 0.1, 0.1), duration=2.0, progress=False)
    return res, np.abs(np.asarray(plant.slips)).max(axis=1)


@pytest.mark.parametrize("mu", [0.8, 1.0])
def test_the_traction_limit_holds_what_its_absence_loses(mu: float) -> None:
    """Measured (2 s, Case 1): with the limit, max e/rho 0.81, largest slip 0.01-0.13 m/s,
    no slip above 0.05 m/s for more than 1 ms; without it, max e/rho 1.05-1.12 and the
    wheels spin (13 m/s) for 1.0-1.3 s."""
    robot = omrctl.RobotModel.paper().replace(mu=mu)
    params = omrctl.Params.recommended(1, robot)
    held, slip = _run(params, robot)
    assert held.completed and held.metrics.funnel_held
    assert np.mean(held.traction_limited) > 0.1
    assert slip.max() < 0.3 and (slip > 0.05).sum() * 1e-3 <= 0.02

    lost, spin = _run(params.replace(f_max=math.inf), robot)
    assert not lost.metrics.funnel_held
    assert not np.any(lost.traction_limited)
    assert spin.max() > 1.0 and (spin > 0.05).sum() * 1e-3 > 0.5
