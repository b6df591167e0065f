"""omrctl.world.mujoco.slip: the slip figures a MuJoCo plant keeps, on made-up samples, and
on the engine: a wheel driven hard from rest spins, one driven gently rolls."""

from __future__ import annotations

import math

import numpy as np
import pytest

from omrctl.world.mujoco.slip import SLIP_FLOOR, SLIP_SETTLE, SLIP_SHARE, SlipTracker


def test_slip_counts_above_a_share_of_the_rim_speed_and_above_the_creep() -> None:
    tr = SlipTracker(4)
    rim = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    slip = np.array([
        [0.9 * SLIP_SHARE, 0.0, 0.0],  # under 10 % of a 1 m/s rim
        [1.1 * SLIP_SHARE, 0.0, 0.0],  # over it
        [0.0, 0.0, 0.9 * SLIP_FLOOR],  # creep on a still wheel
        [0.0, -1.1 * SLIP_FLOOR, 0.0],  # beyond the creep, either sign
    ])  # fmt: skip
    for k in range(3):
        tr.update(1e-3 * (k + 1), 1e-3, slip, rim)
    np.testing.assert_allclose(tr.slip_time, [0.0, 3e-3, 0.0, 3e-3])
    np.testing.assert_allclose(tr.max_slip, np.abs(slip).max(axis=1))
    assert not tr.max_slip_late.any()  # the first second is the transient


def test_the_late_maximum_starts_after_the_settling_time_from_the_reset() -> None:
    tr = SlipTracker(1)
    tr.reset(2.0)
    rim = np.ones((1, 3))
    tr.update(2.0 + SLIP_SETTLE, 1e-3, np.full((1, 3), 0.5), rim)
    tr.update(2.0 + SLIP_SETTLE + 1e-3, 1e-3, np.full((1, 3), 0.2), rim)
    assert (tr.max_slip[0], tr.max_slip_late[0]) == (0.5, 0.2)
    tr.update(2.0 + SLIP_SETTLE + 2e-3, 1e-3, np.full((1, 3), math.nan), rim)  # a dead row changes nothing
    assert (tr.max_slip[0], tr.max_slip_late[0]) == (0.5, 0.2)
    assert tr.slip_time[0] == pytest.approx(2e-3)
    tr.reset(0.0)
    assert not (tr.max_slip.any() or tr.max_slip_late.any() or tr.slip_time.any())


def test_on_the_engine_a_hard_driven_wheel_spins_and_a_gentle_one_rolls() -> None:
    pytest.importorskip("mujoco", minversion="4", reason="mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')")
    from omrctl.world.mujoco import MujocoPlant

    plant = MujocoPlant(n=2, track_slip=True)
    u = np.array([[0.0, 0.0, 12.0], [0.0, 0.0, 1.0]])  # 96 N of stall force against 33 N of grip; 8 N
    for _ in range(1200):
        plant.advance(u, 1e-3)
    assert plant.slip_time[0] > 0.1 and plant.max_slip[0] > 1.0
    assert plant.slip_time[1] == 0.0 and plant.max_slip[1] < SLIP_FLOOR
    assert 0.0 < plant.max_slip_late[0] <= plant.max_slip[0]
    plant.reset()
    assert not (plant.slip_time.any() or plant.max_slip.any())
