"""Fixtures shared across the layers' tests: an offscreen OpenGL probe and a short recorded
run (tests/view and tests/app animate and render it)."""

from __future__ import annotations

import subprocess
import sys

import pytest

import omrctl
from omrctl.loop import SimResult
from tests.system_deps import require

_GL_PROBE = (
    "import omrctl.world.mujoco, mujoco; mujoco.Renderer(mujoco.MjModel.from_xml_string('<mujoco/>'), 8, 8).close()"
)


@pytest.fixture(scope="session")
def offscreen_gl() -> None:
    """An offscreen OpenGL context can be opened (probed once, in a child process).

    Errors of the renderer itself are never turned into skips: only this probe decides.
    """
    probe = subprocess.run([sys.executable, "-c", _GL_PROBE], capture_output=True, text=True, timeout=120)
    why = "no offscreen OpenGL here: " + (probe.stderr.strip().splitlines() or ["?"])[-1]
    require(None if probe.returncode == 0 else why)


@pytest.fixture(scope="session")
def case1_run() -> SimResult:
    """1 s of the paper preset on the Case 1 circle, from the paper's start."""
    return omrctl.simulate(omrctl.Controller(omrctl.Params.paper(1)), xi0=(0.1, 0.1, 0.1), duration=1.0,
                           progress=False, label="Case 1")  # fmt: skip
