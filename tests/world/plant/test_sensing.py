"""The plant's sensor models (omrctl.world.plant.sensing): noise and delay line."""

from __future__ import annotations

import numpy as np

from omrctl.world.plant import DelayLine, SensorNoise, WheelSpeedNoise


def test_sensor_noise_statistics_and_delay_line() -> None:
    noise = SensorNoise(sigma_xi=(0.01, 0.02, 0.0), sigma_xi_dot=0.1, seed=0)
    samples = np.array([sum(noise((1.0, 2.0, 3.0), (0.0, 0.0, 0.0)), ()) for _ in range(20000)])
    np.testing.assert_allclose(samples.mean(axis=0), [1, 2, 3, 0, 0, 0], atol=4e-3)
    np.testing.assert_allclose(samples.std(axis=0), [0.01, 0.02, 0.0, 0.1, 0.1, 0.1], rtol=0.03)

    enc = WheelSpeedNoise(sigma_omega=0.0)
    xi, xid = (0.1, 0.2, 0.9), (0.3, -0.1, 0.2)
    m_xi, m_xid = enc(xi, xid)
    assert m_xi == xi
    np.testing.assert_allclose(m_xid, xid, atol=1e-12)

    line: DelayLine[int] = DelayLine(2)
    assert [line.push(k) for k in range(5)] == [0, 0, 0, 1, 2]
    passthrough: DelayLine[int] = DelayLine(0)
    assert [passthrough.push(k) for k in range(3)] == [0, 1, 2]
