"""omrctl.studies.eval.draws: the Monte Carlo draws, seeded per run."""

from __future__ import annotations

import numpy as np

from omrctl.studies.eval import SCENARIOS, draw_runs
from omrctl.world.plant import PlantParams


def test_draws_start_strictly_inside_the_funnel_and_repeat() -> None:
    sc = SCENARIOS["circle1"]
    d = draw_runs(sc, 50, 2023, 0.3)
    e0 = d.xi0 - np.asarray(sc.reference(0.0)[0])
    assert np.all(np.abs(e0) < 0.95 * 0.5)
    assert np.all((d.xi0 >= 0.0) & (d.xi0 <= 0.2))
    again = draw_runs(sc, 50, 2023, 0.0)
    np.testing.assert_array_equal(again.xi0, d.xi0)  # the spread does not change the poses
    assert again.seeds == d.seeds
    assert all(p == PlantParams() for p in again.plants)
    for p in d.plants:
        assert 0.7 * 10.0 <= p.m <= 1.3 * 10.0 and p.r == PlantParams().r
