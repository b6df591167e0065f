"""The Monte Carlo draws of the evaluation, seeded per run.

Run i uses the same draws for every controller, scenario and condition wherever they
apply, and they depend only on (seed, i), so a job's results do not depend on where or
in which order it runs:

* initial pose ``xi(0) ~ U[0, 0.2]^3`` ("the initials are randomly generated within
  [0, 0.2]"), redrawn until ``|e_i(0)| < 0.95 rho_0`` on every axis (strictly inside the
  funnel: on the circle ``xi_1(0) = 0`` is on the wall, docs/errata.md item 8),
  ``xi_dot(0) = 0``;
* initial estimates from the preset with ``seed = seed * 10000 + i`` (for the paper's
  preset, ``U[0, 0.2)``);
* plant constants m, J, a_i, b_i each times ``U[0.7, 1.3]`` (:meth:`PlantParams.perturbed`;
  r and l exact), except in the "exact plant" condition.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core._typing import FloatArray
from ...world.plant import PlantParams
from .spec import Scenario

__all__ = ["Draws", "draw_runs"]


@dataclass(frozen=True)
class Draws:
    """The Monte Carlo draws of n runs (see the module docstring)."""

    xi0: FloatArray
    seeds: tuple[int, ...]
    plants: tuple[PlantParams, ...]


def draw_runs(
    scenario: Scenario, n: int, seed: int, spread: float, margin: float = 0.95, base: PlantParams | None = None
) -> Draws:
    """Initial poses (strictly inside the funnel), estimate seeds and plant constants of
    runs 0..n-1 (``base``'s constants, Section 4's by default, times the spread).  Run i's
    draws depend only on (seed, i), the reference's start, ``spread`` and ``base``."""
    robot = base if base is not None else PlantParams()
    r0 = np.asarray(scenario.reference(0.0)[0], dtype=np.float64)
    rho0 = np.asarray(scenario.funnel.rho_0)
    xi0 = np.empty((n, 3))
    for i in range(n):
        rng = np.random.default_rng([seed, 0, i])
        while True:
            x = rng.uniform(0.0, 0.2, 3)
            if np.all(np.abs(x - r0) < margin * rho0):
                break
        xi0[i] = x
    plants = tuple(
        robot.perturbed(np.random.default_rng([seed, 2, i]), spread=spread) if spread > 0.0 else robot for i in range(n)
    )
    return Draws(xi0, tuple(seed * 10000 + i for i in range(n)), plants)
