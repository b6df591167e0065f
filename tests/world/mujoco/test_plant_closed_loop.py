"""Closed loop on the MuJoCo plant through omrctl.simulate: the paper controller holds
its funnel; the tuned world-frame PID, which holds on plant (11), asks for more than
the tyres give, spins its wheels and leaves the funnel.  20 s runs are marked slow."""

from __future__ import annotations

import numpy as np
import pytest

import omrctl.world.mujoco

pytest.importorskip("mujoco", minversion="4", reason="mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')")

import omrctl
from omrctl.loop import SimResult
from omrctl.loop.baselines import PID, PIDGains
from omrctl.world.mujoco import ModelOptions, MujocoPlant

XI0 = (0.1, 0.1, 0.1)


def _run(controller: object, plant: object, seconds: float) -> SimResult:
    return omrctl.simulate(controller, plant=plant, xi0=XI0, duration=seconds, progress=False)  # type: ignore[arg-type]


@pytest.mark.parametrize("case", [1, 2])
def test_paper_controller_holds_the_funnel_on_mujoco(case: int) -> None:
    """6 s: inside the funnel throughout, and within 3 mm / 3 mrad from t = 4 s
    (plant (11) settles to 1.7-2.1 mm; MuJoCo's 20 s tail is 1.7 mm, docs/mujoco.md)."""
    res = _run(omrctl.Controller(omrctl.Params.paper(case)), MujocoPlant().single(), 6.0)
    assert res.completed and res.metrics.funnel_held
    late = np.abs(res.tracking_error[res.t >= 4.0]).max(axis=0)
    assert np.all(late < 3e-3), late


def _pid() -> PID:
    return PID(PIDGains.from_bandwidth(12.7))


def test_tuned_pid_spins_its_wheels_and_leaves_the_funnel() -> None:
    """PID at 12.7 rad/s from the paper's start: on plant (11) it holds; on MuJoCo at
    mu = 1 its 12 V demands (stall rim forces up to 96 N, grip about 33 N per wheel)
    spin the wheels and the heading leaves the funnel (docs/mujoco.md: max e/rho 2.1
    at 0.8 s); with mu = 4 the same PID holds on MuJoCo too, so traction is the cause."""
    on_11 = _run(_pid(), omrctl.Plant(), 2.0)
    assert on_11.metrics.funnel_held

    slipping = MujocoPlant().single(record_slip=True)
    res = _run(_pid(), slipping, 2.0)
    assert not res.metrics.funnel_held
    ratio = np.abs(res.tracking_error) / res.rho
    assert ratio[:, 2].max() > 1.5
    slip = np.abs(np.array(slipping.slips)).max(axis=1)
    assert slip.max() > 0.2  # m/s of wheel spin
    assert (slip > 0.05).sum() * 1e-3 > 0.3  # seconds spent spinning

    gripping = MujocoPlant(options=ModelOptions(mu=4.0)).single(record_slip=True)
    res = _run(_pid(), gripping, 2.0)
    assert res.metrics.funnel_held
    assert np.abs(np.array(gripping.slips)).max() < 0.5 * slip.max()


@pytest.mark.slow
@pytest.mark.parametrize("case", [1, 2])
def test_paper_controller_twenty_seconds_on_mujoco(case: int) -> None:
    """The paper's 20 s run: funnel held, tail (last 5 s) within 2.5 mm / 2.5 mrad."""
    res = _run(omrctl.Controller(omrctl.Params.paper(case)), MujocoPlant().single(), 20.0)
    assert res.completed and res.metrics.funnel_held
    assert max(res.metrics.tail_max_abs_e) < 2.5e-3, res.metrics.tail_max_abs_e
