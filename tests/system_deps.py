"""Shared by the tests that need a system library or tool (tests/conftest.py's fixtures,
tests/view/test_animate.py): skip where it is missing, fail where it must be there."""

from __future__ import annotations

import os

import pytest


def require(missing: str | None) -> None:
    """Skip with the reason where a system dependency is missing, except under
    OMRCTL_REQUIRE_SYSTEM_DEPS=1 (scripts/test installs them and sets it), where it fails."""
    if missing is None:
        return
    if os.environ.get("OMRCTL_REQUIRE_SYSTEM_DEPS") == "1":
        pytest.fail(missing)
    pytest.skip(missing)
