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


def test_draws_around_another_robot_scale_its_constants_by_the_same_factors() -> None:
    sc = SCENARIOS["circle1"]
    base = PlantParams(m=2.5, J=0.02, r=0.03, l=0.12, a=(0.04, 0.05, 0.06), b=(0.002, 0.0025, 0.003))
    paper, small = draw_runs(sc, 5, 2023, 0.2), draw_runs(sc, 5, 2023, 0.2, base=base)
    np.testing.assert_array_equal(small.xi0, paper.xi0)
    for p, q in zip(paper.plants, small.plants, strict=True):
        assert q.m / base.m == p.m / 10.0 and q.J / base.J == p.J / 0.5 and (q.r, q.l) == (base.r, base.l)
    assert draw_runs(sc, 2, 2023, 0.0, base=base).plants == (base, base)
