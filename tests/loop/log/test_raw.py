"""omrctl.loop.log.raw: the simulated robot's raw signals (counters, gyro, pose fixes), the
sensor hook that records them, the log of a run and the open-loop playback."""

from __future__ import annotations

import math

import numpy as np
import pytest

import omrctl
from omrctl.loop.log import Playback, RawTap, SensorSpec, log_of_run, raw_sample
from omrctl.world.plant import Plant

XI = np.array([0.1, 0.2, 0.3])
XI_DOT = np.array([0.0, 0.0, 0.5])


def test_the_counters_are_the_floored_angle_in_counts_modulo_the_width() -> None:
    spec = SensorSpec(counts_per_rev=1000, counter_bits=8, gyro_noise_density=0.0, fix_every=0)
    q = 2.0 * math.pi / 1000
    angles = np.array([2.5 * q, -0.5 * q, 300.5 * q])
    counts, gyro, fix = raw_sample(spec, np.random.default_rng(0), 0, 1000.0, angles, XI, XI_DOT)
    np.testing.assert_array_equal(counts, [2.0, 255.0, 44.0])  # -1 mod 256, 300 mod 256
    assert gyro == 0.5 + spec.gyro_bias
    assert np.isnan(fix).all()
    wide = SensorSpec(counts_per_rev=1000, counter_bits=0, fix_every=0)
    np.testing.assert_array_equal(raw_sample(wide, np.random.default_rng(0), 0, 1000.0, angles, XI, XI_DOT)[0],
                                  [2.0, -1.0, 300.0])  # fmt: skip


def test_the_gyro_noise_scales_with_the_root_of_the_rate_and_fixes_come_every_nth_sample() -> None:
    spec = SensorSpec(gyro_bias=0.0, gyro_noise_density=1e-2, fix_every=4, fix_sigma=(0.0, 0.0, 0.0))
    rng = np.random.default_rng(1)
    g = np.array([raw_sample(spec, rng, k, 400.0, np.zeros(3), XI, XI_DOT)[1] for k in range(4000)]) - 0.5
    assert np.std(g) == pytest.approx(1e-2 * math.sqrt(400.0), rel=0.05)
    fixes = [raw_sample(spec, rng, k, 400.0, np.zeros(3), XI, XI_DOT)[2] for k in range(8)]
    assert [bool(np.isfinite(f).all()) for f in fixes] == [True, False, False, False] * 2
    np.testing.assert_array_equal(fixes[4], XI)  # no fix noise: the pose itself


def test_the_tap_records_every_sample_and_passes_the_true_state_on() -> None:
    tap = RawTap(SensorSpec(), 1000.0, seed=3)
    res = omrctl.simulate(omrctl.Controller(omrctl.Params.paper(1)), plant=Plant(), duration=0.2, sensor=tap,
                          progress=False)  # fmt: skip
    plain = omrctl.simulate(omrctl.Controller(omrctl.Params.paper(1)), plant=Plant(), duration=0.2, progress=False)
    np.testing.assert_array_equal(res.xi, plain.xi)  # the tap does not change what the controller sees
    assert len(tap.t) == res.n_samples == 201
    np.testing.assert_array_equal(tap.t, res.t)
    # the counters follow the wheels' integrated speeds: the wheels turned, by whole counts
    counts = np.array(tap.counts)
    assert np.all(counts == np.floor(counts)) and np.ptp(counts, axis=0).max() > 10
    log = log_of_run(tap, res, source="test")
    assert log.n == 201 and log.meta == {"source": "test"} and log.counts_per_rev == 8192
    assert set(log.outputs) == {n for n, _, _ in omrctl.Output.schema()} - {"u", "dt"}
    np.testing.assert_array_equal(log.outputs["rho"], res.rho)
    open_loop = log_of_run(tap, res, closed_loop=False)
    assert open_loop.reference is None and open_loop.outputs == {}


def test_playback_holds_each_voltage_over_its_interval_and_is_zero_outside() -> None:
    t = np.array([0.0, 0.1, 0.2])
    u = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]])
    p = Playback(t, u)
    assert p.end == pytest.approx(0.3)
    assert p.voltage(-0.01) == (0.0, 0.0, 0.0)
    assert p.voltage(0.0) == p.voltage(0.0999) == (1.0, 2.0, 3.0)
    assert p.voltage(0.1) == (4.0, 5.0, 6.0) and p.voltage(0.25) == (7.0, 8.0, 9.0)
    assert p.voltage(0.31) == (0.0, 0.0, 0.0)  # past the last interval
    out = p.step(0.15, (0.0, 0.0, 0.0))
    assert out.u == (4.0, 5.0, 6.0) and math.isnan(out.switch) and out.saturated is False
    assert all(math.isnan(v) for v in out.rho)
