"""The identification's plan (omrctl.studies.identify.plan) keeps its traction and workspace bounds."""

from __future__ import annotations

import numpy as np
import pytest

from omrctl.studies.identify import PlanSpec, plan, simulate_profile, wheel_force_limit
from tests.identify_helpers import ROBOT


@pytest.mark.parametrize("kind", ["multisine", "prbs"])
def test_the_plan_keeps_the_traction_and_workspace_bounds(kind: str) -> None:
    tight = PlanSpec(kind=kind, mu=0.3, radius=0.5)  # type: ignore[arg-type]
    loose = PlanSpec(kind=kind, mu=3.0, radius=50.0)  # type: ignore[arg-type]
    t, u, rep = plan(ROBOT, tight)
    xi, force = simulate_profile(ROBOT, t, u)
    limit = wheel_force_limit(ROBOT, tight.mu)
    assert np.abs(force).max() <= tight.margin * limit * (1 + 1e-9)
    assert np.hypot(xi[:, 0], xi[:, 1]).max() <= tight.radius
    assert abs(u.mean(axis=0)).max() < 1e-9 and np.abs(u[[0, -1]]).max() < 1e-9
    # ablation: planned for a grippy floor, the profile would exceed the slippery floor's limit
    t2, u2, _ = plan(ROBOT, loose)
    assert np.abs(simulate_profile(ROBOT, t2, u2)[1]).max() > limit
    assert rep.amplitude < np.abs(u2).max()


def test_the_workspace_bound_shrinks_the_profile() -> None:
    """Ablation: a 5 cm radius binds (the robot reaches it, and no farther); without it the
    same profile goes beyond 5 cm."""
    small, free = PlanSpec(radius=0.05), PlanSpec(radius=50.0)
    t, u, _ = plan(ROBOT, small)
    reach = np.hypot(*simulate_profile(ROBOT, t, u)[0][:, :2].T).max()
    assert 0.9 * small.radius < reach <= small.radius
    t2, u2, _ = plan(ROBOT, free)
    assert np.hypot(*simulate_profile(ROBOT, t2, u2)[0][:, :2].T).max() > 2.0 * small.radius
