"""omrctl.world.estimation: the on-board estimator as the loop's sensor, on plant (11) (the
MuJoCo study with its ablations is tests/studies/test_estimation_study.py)."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

import omrctl
from omrctl.world.estimation import EstimatedState, LastVoltage
from omrctl.world.plant import Plant
from omrctl.world.sensors import EncoderCounts, PoseFixes, RateGyro

XI0 = (0.1, 0.1, 0.1)


def test_last_voltage_keeps_the_last_advance_and_passes_the_rest_through() -> None:
    plant = LastVoltage(Plant())
    plant.reset(XI0, (0.0, 0.0, 0.0))
    assert plant.last_u is None and tuple(plant.xi) == XI0
    plant.advance((1.0, -2.0, 3.0), 1e-3)
    np.testing.assert_array_equal(plant.last_u, [1.0, -2.0, 3.0])
    assert plant.t == 1e-3 and len(plant.wheel_speeds()) == 3  # the wrapped plant's
    plant.reset(XI0, (0.0, 0.0, 0.0))
    assert plant.last_u is None


class _Spy:
    """An estimator that records what it is given and reports a fixed state."""

    def __init__(self) -> None:
        self.calls: list[dict[str, Any]] = []

    def update(self, t: float, counts: Any, gyro: float, *, u: Any, pose_fix: Any) -> SimpleNamespace:
        self.calls.append({"t": t, "counts": counts, "gyro": gyro, "u": u, "fix": pose_fix})
        return SimpleNamespace(xi=[1.0, 2.0, 3.0], xi_dot=[0.1, 0.2, 0.3], slip=[0.0] * 3,
                               slipping=(False, False, True), gyro_bias=0.01, fix_accepted=True,
                               fix_rejected=False)  # fmt: skip


def test_the_sensor_feeds_the_raw_signals_and_returns_the_estimate() -> None:
    plant = LastVoltage(Plant())
    plant.reset(XI0, (0.0, 0.0, 0.0))
    plant.advance((1.0, 1.0, 1.0), 1e-3)
    spy = _Spy()
    sensor = EstimatedState(spy, EncoderCounts(1024), RateGyro(sigma=0.0, bias=0.0), PoseFixes(seed=1))  # type: ignore[arg-type]
    xi, xi_dot = sensor(1e-3, plant)
    np.testing.assert_array_equal(xi, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(xi_dot, [0.1, 0.2, 0.3])
    call = spy.calls[-1]
    np.testing.assert_array_equal(call["u"], [1.0, 1.0, 1.0])  # the voltage of the last interval
    assert len(call["counts"]) == 3 and isinstance(call["gyro"], float)
    assert sensor.log is not None and sensor.log.fixes_accepted == 1
    a = sensor.log.arrays()
    assert a["xi"].shape == (1, 3) and a["slipping"].tolist() == [[False, False, True]]
    np.testing.assert_array_equal(a["xi_true"][0], plant.xi)
    blind = EstimatedState(spy, use_voltage=False, log=False)  # type: ignore[arg-type]
    blind(2e-3, plant)
    assert spy.calls[-1]["u"] is None and spy.calls[-1]["fix"] is None and blind.log is None


def test_in_the_loop_the_controller_tracks_on_the_estimate() -> None:
    """1 s on plant (11) with 2048-count encoders, a biased noisy gyro and pose fixes at
    50 Hz: the estimate stays within 1 cm and 20 mrad of the true pose (measured 0.34 mm
    and 0.49 mrad) and the funnel holds on the true error."""
    est = omrctl.Estimator(omrctl.EstimatorParams(pose_0=list(XI0)), omrctl.RobotModel.paper())
    sensor = EstimatedState(est, EncoderCounts(2048), RateGyro(seed=2), PoseFixes(seed=3))
    plant = LastVoltage(Plant())
    res = omrctl.simulate(omrctl.Controller(omrctl.Params.recommended(1)), plant=plant, xi0=XI0, duration=1.0,
                          sensor=sensor, progress=False)  # fmt: skip
    assert res.completed and res.metrics.funnel_held
    assert sensor.log is not None
    a = sensor.log.arrays()
    err = np.abs(a["xi"] - a["xi_true"]).max(axis=0)
    assert err[0] < 0.01 and err[1] < 0.01 and err[2] < 0.02, err
    assert sensor.log.fixes_accepted > 40
