"""omrctl.loop.result: simulate() and its SimResult, with a dummy controller
(tests/dummy_controller.py); the engine beneath is tests/loop/test_engine.py, the progress bar
and the paper figures it feeds are tested in tests/core/test_progress.py and
tests/view/test_plots.py."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from omrctl.loop import SimResult, simulate
from omrctl.world.plant import Plant, SensorNoise
from omrctl.world.references import Circle, FigureEight, sample_reference
from tests.dummy_controller import ComputedTorquePD


def test_tracks_the_paper_circle_and_fills_arrays() -> None:
    res = simulate(ComputedTorquePD(), duration=20.0, rate_hz=1000.0, progress=False)
    n = 20001
    assert res.completed and res.n_samples == n
    for name in ("xi", "xi_dot", "xi_d", "xi_d_dot", "xi_d_ddot", "u", "u_a", "u_s", "s", "eps", "e", "rho", "s_hat"):
        arr = getattr(res, name)
        assert arr.shape == (n, 3), name
        assert np.isfinite(arr).all(), name
    for name in ("t", "switch", "det", "saturated", "funnel_violated"):
        assert getattr(res, name).shape == (n,), name
    np.testing.assert_allclose(np.diff(res.t), 1e-3, rtol=1e-9)
    assert res.t[-1] == pytest.approx(20.0)
    p, v, a = sample_reference(Circle(), res.t[::997])
    np.testing.assert_allclose(res.xi_d[::997], p, atol=1e-15)
    np.testing.assert_allclose(res.xi_d_dot[::997], v, atol=1e-15)
    np.testing.assert_allclose(res.xi_d_ddot[::997], a, atol=1e-15)
    np.testing.assert_array_equal(res.xi[0], [0.1, 0.1, 0.1])
    np.testing.assert_allclose(res.e, res.tracking_error, atol=1e-15)  # no noise/delay
    m = res.metrics
    assert m.funnel_held and not res.funnel_violated.any()
    assert max(m.tail_max_abs_e) < 5e-3
    assert 0.8 <= m.max_ratio[0] < 0.85  # e_1(0) / rho(0) = 0.4 / 0.5
    assert m.switch_share == 1.0 and m.finite
    # with the unknown h left uncompensated, the tail error is small but not zero
    assert m.tail_max_abs_e[1] > 1e-5


def test_a_paper_length_run_records_every_step() -> None:
    # the loop's speed is measured by benches/compare_python.py, not asserted here
    res = simulate(ComputedTorquePD(), duration=20.0, rate_hz=1000.0, progress=False)
    assert res.completed and res.n_samples == 20001 and res.wall_time > 0.0


def test_recorded_u_is_what_the_plant_received() -> None:
    res = simulate(ComputedTorquePD(), duration=1.0, rate_hz=200.0, progress=False)
    replay = Plant(xi0=(0.1, 0.1, 0.1))
    for k in range(res.n_samples - 1):  # last sample's u is not applied
        np.testing.assert_allclose(replay.xi, res.xi[k], atol=1e-14)
        replay.advance(res.u[k].tolist(), 1.0 / 200.0)
    np.testing.assert_allclose(replay.xi, res.xi[-1], atol=1e-14)
    # at 200 Hz each ZOH interval is split into 5 RK4 steps of 1 ms
    assert replay.t == pytest.approx(1.0)


def test_nonfinite_output_stops_and_truncates() -> None:
    res = simulate(ComputedTorquePD(nan_after=0.5), duration=2.0, rate_hz=100.0, progress=False)
    assert not res.completed
    assert res.n_samples == 52  # t = 0 .. 0.51; the NaN sample is kept
    assert math.isnan(res.u[-1, 1]) and not res.metrics.finite
    d = res.metrics.to_dict()
    assert d["max_abs_u"][1] is None
    # the NaN u was never applied, so the ZOH energy over [0, t_end] stays finite
    assert d["control_energy"] is not None and d["control_energy"] > 0.0


def test_measurement_delay_and_noise() -> None:
    ctl = ComputedTorquePD()
    res = simulate(ctl, duration=0.5, rate_hz=100.0, delay_steps=3, progress=False)
    seen = np.array([s[0] for s in ctl.seen])
    np.testing.assert_array_equal(seen[3:], res.xi[:-3])
    np.testing.assert_array_equal(seen[:3], np.repeat(res.xi[:1], 3, axis=0))

    ctl2 = ComputedTorquePD()
    noisy = simulate(
        ctl2, duration=2.0, rate_hz=200.0, progress=False, noise=SensorNoise(sigma_xi=1e-3, sigma_xi_dot=1e-2, seed=1)
    )
    diff = noisy.e - noisy.tracking_error  # controller's view vs truth
    assert 5e-4 < diff.std() < 2e-3
    assert noisy.metrics.funnel_held


def test_disturbance_and_other_reference() -> None:
    d = (2.0, -1.0, 0.2)
    ref = FigureEight(a=0.4, omega=0.5)
    res = simulate(
        ComputedTorquePD(),
        reference=ref,
        xi0=(0.0, 0.0, 0.0),
        duration=6.0,
        rate_hz=500.0,
        disturbance=lambda t: d,
        progress=False,
    )
    plain = simulate(
        ComputedTorquePD(), reference=ref, xi0=(0.0, 0.0, 0.0), duration=6.0, rate_hz=500.0, progress=False
    )
    # an unmodelled constant force leaves a PD steady-state offset ~ d / (m kp)
    tail = res.t > 4.0
    offset = res.tracking_error[tail].mean(axis=0) - plain.tracking_error[tail].mean(axis=0)
    np.testing.assert_allclose(offset, [2.0 / 250.0, -1.0 / 250.0, 0.2 / 12.5], rtol=0.15)


def test_npz_roundtrip(tmp_path: Path) -> None:
    res = simulate(ComputedTorquePD(), duration=0.5, rate_hz=100.0, progress=False, label="case 1")
    path = res.to_npz(tmp_path / "run.npz")
    back = SimResult.from_npz(path)
    for name in ("t", "xi", "u", "rho", "switch", "saturated", "det", "s_hat"):
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name))
    assert back.metrics == res.metrics
    assert back.label == "case 1" and back.rate_hz == 100.0 and back.completed
    assert back.meta["duration"] == 0.5
