"""The reduced evaluation (tests/eval_helpers.py's tiny configuration), run once for the
tests of the report's parts."""

from __future__ import annotations

import pytest

from omrctl.studies.eval import Evaluation, evaluate
from tests.eval_helpers import tiny


@pytest.fixture(scope="session")
def tiny_evaluation() -> Evaluation:
    """Every group of jobs, 2 runs of 1 s at 500 Hz, in this process. Tests must not change it."""
    return evaluate(tiny(), workers=1, progress=False)
