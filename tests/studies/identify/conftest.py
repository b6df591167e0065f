"""The excitation profile the identification's tests fit, planned once per module."""

from __future__ import annotations

import numpy as np
import pytest

from omrctl.studies.identify import PlanSpec, plan
from tests.identify_helpers import ROBOT


@pytest.fixture(scope="module")
def profile() -> tuple[np.ndarray, np.ndarray]:
    t, u, _ = plan(ROBOT, PlanSpec(duration=10.0))
    return t, u
