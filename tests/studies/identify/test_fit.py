"""The identification's fit (omrctl.studies.identify.fit): it recovers a known robot on plant
(11) through the sensor models, the modulated integral resists coarse encoders, the
condition number flags poor excitation, pose fixes take out a gyro bias. The plan, the
grip and the commands are tested beside it (test_plan.py, test_grip.py) and in
tests/app/test_identify_cli.py and tests/view/test_log_plot.py."""

from __future__ import annotations

import numpy as np
import pytest

from omrctl.loop.log import LogError, SensorSpec
from omrctl.studies.identify import COND_WARN, PlanSpec, fit, plan
from omrctl.studies.identify.study import differentiated_fit
from omrctl.world.plant import PlantParams
from tests.identify_helpers import ROBOT, _log, _rel


def test_fit_recovers_a_known_robot_on_plant_11(profile: tuple[np.ndarray, np.ndarray]) -> None:
    res = fit(_log(ROBOT, *profile), r=ROBOT.r, l=ROBOT.l, m=ROBOT.m, bootstrap=50)
    assert max(_rel(res.robot, ROBOT).values()) < 0.005
    assert res.cond < COND_WARN and not res.warnings
    for name, (lo, hi) in res.ci.items():
        assert lo < res.values()[name] < hi and hi - lo < 0.05 * res.values()[name]


def test_only_ratios_are_identified_m_sets_the_scale(profile: tuple[np.ndarray, np.ndarray]) -> None:
    """Doubling the given m doubles every fitted constant: the log fixes a_i / m etc."""
    log = _log(ROBOT, *profile)
    one = fit(log, r=ROBOT.r, l=ROBOT.l, m=ROBOT.m, bootstrap=0)
    two = fit(log, r=ROBOT.r, l=ROBOT.l, m=2.0 * ROBOT.m, bootstrap=0)
    for k, v in one.values().items():
        assert two.values()[k] == pytest.approx(2.0 * v, rel=1e-9)


def test_the_modulated_integral_resists_coarse_encoders(profile: tuple[np.ndarray, np.ndarray]) -> None:
    """Ablation: at 256 counts/rev the fit (no derivative) stays within 1 %; the end-velocity
    form (one derivative) and the acceleration form (two) are each worse."""
    log = _log(ROBOT, *profile, spec=SensorSpec(counts_per_rev=256))
    mod = max(_rel(fit(log, r=ROBOT.r, l=ROBOT.l, m=ROBOT.m, bootstrap=0).robot, ROBOT).values())
    ends = max(_rel(fit(log, r=ROBOT.r, l=ROBOT.l, m=ROBOT.m, bootstrap=0, form="endpoints").robot, ROBOT).values())
    d = differentiated_fit(log, ROBOT.r, ROBOT.l, ROBOT.m)
    diff = max(
        abs(d[k] / v - 1.0) for k, v in {"J": ROBOT.J, "a1": ROBOT.a[0], "b1": ROBOT.b[0], "b2": ROBOT.b[1]}.items()
    )
    assert mod < 0.01
    assert ends > 2.0 * mod and diff > 2.0 * mod


def test_poor_excitation_is_flagged() -> None:
    """The same voltage on every wheel of a robot whose wheels are almost alike mostly
    turns it: a_i and b_i are barely separated, and the fit says so; the plan's own
    signals (one per wheel) separate them.  With identical wheels the same voltage only
    turns the robot, the scale m is lost and the log is refused."""
    near = PlantParams(m=6.0, J=0.21, r=0.04, l=0.25, a=(0.15, 0.152, 0.148), b=(0.006,) * 3)
    t, u, _ = plan(near, PlanSpec(duration=10.0))
    same = np.repeat(u[:, :1], 3, axis=1)
    poor = fit(_log(near, t, same), r=near.r, l=near.l, m=near.m, bootstrap=0)
    good = fit(_log(near, t, u), r=near.r, l=near.l, m=near.m, bootstrap=0)
    assert poor.cond > COND_WARN and "poor excitation" in poor.warnings[0]
    assert good.cond < COND_WARN and good.warnings == []
    alike = PlantParams(m=6.0, J=0.21, r=0.04, l=0.25, a=(0.15,) * 3, b=(0.006,) * 3)
    with pytest.raises(LogError, match="poor excitation"):
        fit(_log(alike, t, same), r=alike.r, l=alike.l, m=alike.m, bootstrap=0)


def test_pose_fixes_take_out_the_gyro_bias(profile: tuple[np.ndarray, np.ndarray]) -> None:
    """A 0.05 rad/s gyro bias: with pose fixes the fit estimates it and stays within 0.05 %;
    without fixes the heading drifts by 0.5 rad and the error grows (the isotropic M keeps
    it small: a slowly turning frame leaves the x-y equations nearly unchanged)."""
    import dataclasses

    log = _log(ROBOT, *profile, spec=SensorSpec(gyro_bias=0.05))
    with_fixes = fit(log, r=ROBOT.r, l=ROBOT.l, m=ROBOT.m, bootstrap=0)
    without = fit(dataclasses.replace(log, pose=None), r=ROBOT.r, l=ROBOT.l, m=ROBOT.m, bootstrap=0)
    assert with_fixes.signals is not None and with_fixes.signals.gyro_bias == pytest.approx(0.05, rel=0.01)
    e_with, e_without = max(_rel(with_fixes.robot, ROBOT).values()), max(_rel(without.robot, ROBOT).values())
    assert e_with < 5e-4 and e_without > 3.0 * e_with
