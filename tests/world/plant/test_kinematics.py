"""The kinematics H(θ) of (7) and the wheel speeds (omrctl.world.plant.kinematics)."""

from __future__ import annotations

import numpy as np

from omrctl.world.plant import h_matrix, h_matrix_inv, velocity_from_wheel_speeds, wheel_speeds


def test_h_inverse_closed_form_eq7_and_wheel_speed_roundtrip() -> None:
    rng = np.random.default_rng(5)
    for theta in rng.uniform(-4, 4, 5):
        H = h_matrix(theta, 0.4)
        np.testing.assert_allclose(h_matrix_inv(theta, 0.4), np.linalg.inv(H), atol=1e-12)
        xid = rng.normal(size=3)
        om = wheel_speeds(theta, xid, 0.05, 0.4)
        np.testing.assert_allclose(om, H @ xid / 0.05, atol=1e-12)
        np.testing.assert_allclose(velocity_from_wheel_speeds(theta, om, 0.05, 0.4), xid, atol=1e-12)
