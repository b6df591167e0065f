"""omrctl.studies.eval.conditions: which conditions count as a nominal Monte Carlo, and where
each set puts its disturbance."""

from __future__ import annotations

import pytest

from omrctl.studies.eval import spec
from omrctl.studies.eval.conditions import (
    GRIP_OVERESTIMATE,
    conditions,
    mujoco_conditions,
    plant_conditions,
    sensing_conditions,
    traction_conditions,
)


def test_only_the_exact_and_the_spread_plant_are_undisturbed() -> None:
    main = conditions(20.0)
    assert {k for k, c in main.items() if c.undisturbed} == {"exact", "mc"}
    push = main["push"].push
    assert push is not None and push.start == 10.0  # half time
    for others in (plant_conditions(), mujoco_conditions(), traction_conditions(), sensing_conditions(10.0)):
        assert others and not [k for k, c in others.items() if c.undisturbed]


def test_the_traction_axis_gives_the_model_the_floors_grip_or_overestimates_it() -> None:
    for key, c in traction_conditions().items():
        floor = c.mujoco.mu
        want = GRIP_OVERESTIMATE * floor if key.startswith("tr_over") else floor
        assert c.engine == "mujoco" and c.model_mu == pytest.approx(want), key


def test_the_sensing_events_come_at_half_time() -> None:
    events = [c.sensing for c in sensing_conditions(8.0).values() if c.sensing is not None and c.sensing.event]
    assert events and all(s.t0 == 4.0 for s in events)


def test_spec_re_exports_the_conditions() -> None:
    assert spec.Condition is __import__("omrctl.studies.eval.conditions", fromlist=["Condition"]).Condition
    assert spec.traction_conditions is traction_conditions
