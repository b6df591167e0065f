"""A bank of plants (omrctl.world.plant.bank) against single plants."""

from __future__ import annotations

import numpy as np
import pytest

from omrctl.world.plant import Plant, PlantBank, PlantParams


def test_plant_bank_matches_scalar_plants() -> None:
    rng = np.random.default_rng(3)
    params = [PlantParams().perturbed(rng) for _ in range(4)]
    xi0 = rng.uniform(-0.3, 0.3, (4, 3))
    v0 = rng.uniform(-0.3, 0.3, (4, 3))
    u = rng.uniform(-3, 3, (4, 3))
    bank = PlantBank(params)
    bank.reset(xi0, v0)
    singles = [Plant(p, xi0=xi0[i], xi_dot0=v0[i]) for i, p in enumerate(params)]
    for _ in range(200):
        bank.advance(u, 1e-3)
        for i, s in enumerate(singles):
            s.advance(u[i].tolist(), 1e-3)
    np.testing.assert_allclose(bank.xi, [s.xi for s in singles], rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(bank.xi_dot, [s.xi_dot for s in singles], rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(bank.wheel_speeds(), [s.wheel_speeds() for s in singles], rtol=1e-11, atol=1e-12)
    assert bank.t == pytest.approx(0.2)
