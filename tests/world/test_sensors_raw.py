"""The raw sensor signals of omrctl.world.sensors: encoder counters from the wheel angles, the
rate gyro's bias, noise and scale error, pose fixes with rate, latency, noise and
dropouts."""

from __future__ import annotations

import math

import numpy as np
import pytest

import omrctl
from omrctl.world.sensors import EncoderCounts, PoseFixes, RateGyro


def test_counts_follow_the_wheels_of_plant_11_and_wrap() -> None:
    plant = omrctl.Plant()
    plant.reset((0.0, 0.0, 0.0), (0.2, 0.0, 0.0))
    offset = (1 << 32) - 10
    enc = EncoderCounts(2048, offset=offset)
    q = 2.0 * math.pi / 2048
    enc.read(0.0, plant)
    angle = np.zeros(3)
    w_prev = np.array(plant.wheel_speeds())
    dt = 1e-3
    wrapped = False
    for k in range(1, 1001):
        plant.advance((0.0, 0.0, 0.0), dt)
        w = np.array(plant.wheel_speeds())
        angle += 0.5 * (w_prev + w) * dt  # omega = r^-1 H xi_dot, integrated
        w_prev = w
        c = enc.read(k * dt, plant)
        assert list(c) == [(math.floor(a / q) + offset) % (1 << 32) for a in angle]
        wrapped |= any(x < 10 for x in c)
    assert wrapped  # the counters started 10 counts below the wrap and crossed it
    with pytest.raises(ValueError, match="counts_per_rev"):
        EncoderCounts(0)


def test_gyro_has_its_bias_noise_and_scale() -> None:
    plant = omrctl.Plant()
    plant.reset((0.0, 0.0, 0.0), (0.0, 0.0, 0.5))
    g = RateGyro(sigma=0.005, bias=0.01, scale=0.02, seed=3)
    r = np.array([g.read(plant) for _ in range(20000)])
    assert r.mean() == pytest.approx(1.02 * 0.5 + 0.01, abs=2e-4)
    assert r.std() == pytest.approx(0.005, rel=0.05)
    assert RateGyro(sigma=0.0, bias=0.0, seed=0).read(plant) == 0.5


def test_pose_fixes_come_at_their_rate_late_noisy_and_with_dropouts() -> None:
    plant = omrctl.Plant()
    plant.reset((0.0, 0.0, 0.0), (0.1, 0.0, 0.0))
    fixes = PoseFixes(rate_hz=50.0, latency=0.02, sigma=(0.0, 0.0, 0.0), seed=1)
    got = []
    dt = 1e-3
    for k in range(1000):
        t = k * dt
        f = fixes.read(t, plant)
        if f is not None:
            got.append((t, f))
        plant.advance((0.0, 0.0, 0.0), dt)
    assert len(got) == 50
    t, (xi, age) = got[10]
    assert age == pytest.approx(0.02, abs=1e-9)
    assert xi[0] == pytest.approx(0.1 * (t - 0.02), abs=2e-3)  # the pose 20 ms before
    lossy = PoseFixes(50.0, 0.0, dropout=0.5, seed=2)
    n = sum(lossy.read(k * dt, plant) is not None for k in range(10000))
    assert 200 < n < 300
    with pytest.raises(ValueError, match="dropout"):
        PoseFixes(dropout=1.5)
    assert math.isfinite(float(got[0][1][1]))
