"""The grip (omrctl.studies.identify.grip) shows where the log slips and bounds mu where it does not."""

from __future__ import annotations

import numpy as np
import pytest

from omrctl.studies.identify import PlanSpec, fit, wheel_force_limit
from tests.identify_helpers import ROBOT, _log


def test_no_slip_on_plant_11_gives_a_lower_bound(profile: tuple[np.ndarray, np.ndarray]) -> None:
    res = fit(_log(ROBOT, *profile), r=ROBOT.r, l=ROBOT.l, m=ROBOT.m, bootstrap=0)
    assert res.grip is not None and not res.grip.slipped
    assert res.grip.mu == pytest.approx(res.grip.max_force / wheel_force_limit(ROBOT, 1.0))


def test_slip_on_mujoco_shows_and_estimates_the_grip() -> None:
    """A profile planned for mu = 2 on a floor of mu = 0.3 slips: the fit says so, and the
    grip estimated with the constants of a log without slip is near 0.3; on a floor of
    mu = 2 the same profile does not slip and gives a lower bound below 2 (both sides)."""
    pytest.importorskip("mujoco", minversion="4", reason="mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')")
    from omrctl.loop.log.signals import signals_of
    from omrctl.studies.identify import estimate_grip
    from omrctl.studies.identify.study import excite, noisy_log
    from omrctl.world.mujoco.model import ModelOptions

    clean = fit(noisy_log(*excite(PlanSpec(duration=4.0, band=(0.5, 3.0))), 0), r=0.05, l=0.4, m=10.0, bootstrap=0)
    assert clean.grip is not None and not clean.grip.slipped and clean.warnings == []
    strong = PlanSpec(duration=4.0, mu=2.0, radius=3.0, band=(0.5, 3.0))
    out = {}
    for mu in (0.3, 2.0):
        log = noisy_log(*excite(strong, ModelOptions(mu=mu)), 0)
        out[mu] = estimate_grip(log, signals_of(log, 0.05, 0.4), clean.robot)
        if mu == 0.3:
            assert any("slip" in w for w in fit(log, r=0.05, l=0.4, m=10.0, bootstrap=0).warnings)
    assert out[0.3].slipped and 0.2 < out[0.3].mu < 0.5
    assert not out[2.0].slipped and 0.5 < out[2.0].mu < 2.0
