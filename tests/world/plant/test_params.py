"""The plant's parameters (omrctl.world.plant.params): perturbation, scaling, validation."""

from __future__ import annotations

import numpy as np
import pytest

from omrctl.world.plant import PlantParams


def test_perturbed_params_bounds_and_determinism() -> None:
    base = PlantParams()
    a = base.perturbed(42, spread=0.3)
    b = base.perturbed(np.random.default_rng(42), spread=0.3)
    assert a == b
    assert a != base
    assert a.r == base.r and a.l == base.l  # geometry exact by default
    for name in ("m", "J"):
        assert 0.7 * getattr(base, name) <= getattr(a, name) <= 1.3 * getattr(base, name)
    for name in ("a", "b"):
        for x, x0 in zip(getattr(a, name), getattr(base, name), strict=True):
            assert 0.7 * x0 <= x <= 1.3 * x0
    g = base.perturbed(1, names=("l",))
    assert g.m == base.m and g.l != base.l
    s = base.scaled({"m": 2.0, "a": (1.0, 0.5, 2.0)})
    assert s.m == 20.0 and s.a == pytest.approx((0.2, 0.15, 0.8))
    with pytest.raises(KeyError):
        base.scaled({"q": 1.0})
    with pytest.raises(ValueError):
        PlantParams(m=-1.0)
