"""omrctl.studies.mujoco_study: the MuJoCo robot against plant (11), on the study's quick
parts: the open-loop response with and without the wheels' spin inertia, the floor's
normal forces, and light rollers (the full study, minutes long, is ``python -m
omrctl.studies.mujoco_study``; docs/mujoco.md has its figures)."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

pytest.importorskip("mujoco", minversion="4", reason="mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')")

from omrctl.world.mujoco.plant import MujocoPlant
from omrctl.world.plant import PlantParams

study = importlib.import_module("omrctl.studies.mujoco_study")


def test_the_wheels_spin_inertia_brings_plant_11_to_mujocos_response() -> None:
    """0.3 s from rest under the seven voltage patterns: plant (11) without the wheels'
    spin inertia moves 4-6 % further than MuJoCo, with it within 1.5 % (measured: 0.940-0.962
    and 0.986-0.997 of the displacement); asserted: closer with it, within 3 %."""
    r = study.open_loop_response(0.3)
    assert len(r["rows"]) == len(study.PATTERNS) == 7
    for row in r["rows"]:
        bare, with_inertia = row["response_vs_11"], row["response_vs_11_with_wheel_inertia"]
        assert abs(1.0 - with_inertia) < abs(1.0 - bare), row
        assert row["rel_error_vs_11_with_wheel_inertia"] < 0.03, row
    assert r["m_eff"] > PlantParams().m and r["J_eff"] > PlantParams().J and r["wheel_spin_inertia"] > 0.0


def test_at_rest_the_three_wheels_carry_the_weight() -> None:
    plant = MujocoPlant()
    for _ in range(100):
        plant.advance((0.0, 0.0, 0.0), 1e-3)
    forces = study._wheel_normal_forces(plant)
    assert forces.sum() == pytest.approx(PlantParams().m * 9.81, rel=1e-3)
    np.testing.assert_allclose(forces, forces.mean(), rtol=1e-3)  # the centre of mass at the wheel centre


def test_roller_mass_barely_changes_the_steady_spin() -> None:
    """1 V on every wheel for 1.5 s: the yaw rate within 2 % of the free spin with 15 g and
    with 1.5 g rollers (measured 0.994 and 0.993)."""
    rows = study.light_rollers((0.002,))["rows"]
    assert [(row["timeconst_s"], row["roller_mass_kg"]) for row in rows] == [(0.002, 0.015), (0.002, 0.0015)]
    ratios = [row["speed_ratio"] for row in rows]
    assert all(0.98 < q <= 1.0 for q in ratios) and abs(ratios[0] - ratios[1]) < 0.01
