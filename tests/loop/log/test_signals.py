"""omrctl.loop.log.signals: the heading, wheel speeds and velocity a fit reads from a log,
against the true state of the simulated run that made the log."""

from __future__ import annotations

import numpy as np
import pytest

import omrctl
from omrctl.loop.log import RawTap, SensorSpec, log_of_run
from omrctl.loop.log.signals import h_rows, signals_of, yaw_rate_from_encoders
from omrctl.world.plant import PHI, Plant, PlantParams

ROBOT = PlantParams()


def _logged(spec: SensorSpec) -> tuple[omrctl.SimResult, object]:
    tap = RawTap(spec, 1000.0, seed=4)
    res = omrctl.simulate(omrctl.Controller(omrctl.Params.paper(1)), plant=Plant(ROBOT), duration=2.0, sensor=tap,
                          progress=False)  # fmt: skip
    return res, log_of_run(tap, res)


def test_the_rows_of_h_are_the_wheel_directions_and_the_lever() -> None:
    theta = np.array([0.0, 0.7])
    rows = h_rows(theta, 0.3)
    assert rows.shape == (2, 3, 3)
    for k, th in enumerate(theta):
        for i, phi in enumerate(PHI):
            np.testing.assert_allclose(rows[k, i], [-np.sin(th + phi), np.cos(th + phi), 0.3], rtol=0, atol=1e-15)


def test_the_derived_signals_follow_the_true_state() -> None:
    """Encoders of 8192 counts, a gyro with a 1 mrad/s bias and noise, a fix every 20 ms:
    the heading within 5 mrad, the fitted bias within 0.5 mrad/s of 1 mrad/s, and after
    the start's spin-up (the first 0.1 s, which a 20 ms difference cannot follow) the
    velocity within 5 mm/s and 5 mrad/s (measured: 1.9, 2.0 mm/s and 2.6 mrad/s)."""
    res, log = _logged(SensorSpec())
    sig = signals_of(log, ROBOT.r, ROBOT.l)  # type: ignore[arg-type]
    assert sig.half == 10 and sig.t is log.t  # type: ignore[attr-defined]
    assert np.abs(sig.theta - res.xi[:, 2]).max() < 5e-3
    assert sig.gyro_bias == pytest.approx(1e-3, abs=5e-4)
    inner = slice(sig.half, -sig.half)
    assert np.isnan(sig.omega[: sig.half]).all() and np.isfinite(sig.omega[inner]).all()
    m = (res.t >= 0.1) & np.isfinite(sig.omega[:, 0])
    assert np.abs(sig.xi_dot[m] - res.xi_dot[m]).max() < 5e-3
    yaw = yaw_rate_from_encoders(sig.omega[m], ROBOT.r, ROBOT.l)
    assert np.abs(yaw - res.xi_dot[m, 2]).max() < 5e-3


def test_without_fixes_the_heading_starts_at_zero_and_keeps_the_bias() -> None:
    res, log = _logged(SensorSpec(fix_every=0, gyro_noise_density=0.0, gyro_bias=0.05))
    sig = signals_of(log, ROBOT.r, ROBOT.l)  # type: ignore[arg-type]
    assert sig.theta[0] == 0.0 and sig.gyro_bias == 0.0
    drift = sig.theta - (res.xi[:, 2] - res.xi[0, 2])
    assert drift[-1] == pytest.approx(0.05 * 2.0, rel=0.01)  # 2 s of the 0.05 rad/s bias
