"""Shared by the identification's tests (tests/studies/identify, tests/app/test_identify_cli.py,
tests/view/test_log_plot.py): a robot unlike the paper's, its logs through the sensor
models, the fit's relative errors and the command line in a subprocess."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

import omrctl
from omrctl.loop.log import Log, Playback, RawTap, SensorSpec, log_of_run
from omrctl.world.plant import Plant, PlantParams

ROBOT = PlantParams(m=6.0, J=0.21, r=0.04, l=0.25, a=(0.15, 0.12, 0.18), b=(0.006, 0.009, 0.005))
"""A robot that is not the paper's."""


def _log(robot: PlantParams, t: np.ndarray, u: np.ndarray, spec: SensorSpec | None = None, seed: int = 1) -> Log:
    tap = RawTap(spec or SensorSpec(), 1000.0, seed=seed)
    res = omrctl.simulate(
        Playback(t, u), plant=Plant(robot, h=None), xi0=(0.0, 0.0, 0.0), duration=float(t[-1]), sensor=tap,
        progress=False,
    )  # fmt: skip
    return log_of_run(tap, res, closed_loop=False)


def _rel(fitted: PlantParams, truth: PlantParams) -> dict[str, float]:
    pairs = {"J": (fitted.J, truth.J)}
    pairs |= {f"a{i + 1}": (fitted.a[i], truth.a[i]) for i in range(3)}
    pairs |= {f"b{i + 1}": (fitted.b[i], truth.b[i]) for i in range(3)}
    return {k: abs(f / t - 1.0) for k, (f, t) in pairs.items()}


def _run(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "omrctl", *argv], capture_output=True, text=True, timeout=300, check=False
    )
