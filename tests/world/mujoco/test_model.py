"""The MJCF generator: the golden file in sync, the rollers' envelope, the whole robot's
m and J, wheel placement, and the motor law (9) with and without electrical lag.

The golden-file and geometry tests need no MuJoCo; the others skip without it.
Regenerate the golden file with ``scripts/codegen``.
"""

from __future__ import annotations

import math
import subprocess
import sys
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from omrctl.world.mujoco.model import (
    ModelOptions,
    _axle_height,
    golden_xml,
    mass_properties,
    mjcf,
    roller_geometry,
)
from omrctl.world.plant import PHI, PlantParams

A = np.array([0.2, 0.3, 0.4])
B = np.array([0.01, 0.015, 0.02])


def _mujoco() -> Any:
    return pytest.importorskip(
        "mujoco", minversion="4", reason="mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')"
    )


def test_the_core_package_never_imports_mujoco() -> None:
    code = (
        "import sys, omrctl, omrctl.world.plant, omrctl.simulate, omrctl.world.sensors, omrctl.view.animate, "
        "omrctl.world.mujoco.model; assert 'mujoco' not in sys.modules, 'mujoco was imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_golden_file_is_what_the_generator_writes() -> None:
    assert golden_xml() == mjcf(), (
        "omr_paper.xml differs from mjcf(); if the change is meant, regenerate it with scripts/codegen"
    )


def test_generator_follows_the_constants() -> None:
    # the golden comparison above could not fail if the text ignored its inputs
    assert mjcf(PlantParams(m=12.0)) != mjcf()
    assert mjcf(options=ModelOptions(mu=0.5)) != mjcf()


def test_any_object_with_the_six_constants_gives_the_same_model() -> None:
    duck = SimpleNamespace(m=10.0, J=0.5, r=0.05, l=0.4, a=A.copy(), b=B.copy())
    assert mjcf(duck) == mjcf(PlantParams())


def test_roller_envelope_stays_within_a_twentieth_of_a_millimetre() -> None:
    geo = roller_geometry(0.05, 8)
    assert geo.max_deviation < 5e-5
    assert math.isclose(geo.centre_distance + geo.semi_minor, 0.05)
    # the minimax fit beats matching the circle's curvature at the roller's middle
    psi = np.linspace(0.0, math.pi / 8, 513)
    osculating = float(
        np.abs(_axle_height(math.sqrt(0.05 * geo.semi_minor), geo.semi_minor, geo.centre_distance, psi) - 0.05).max()
    )
    assert osculating > 3.0 * geo.max_deviation


def test_sphere_rollers_bob_by_millimetres() -> None:
    """Spheres of radius B at the same centres leave the axle d (1 - cos(pi/8)) = 2.3 mm
    lower between rollers: fifty times the ellipsoids' deviation."""
    geo = roller_geometry(0.05, 8, shape="sphere")
    assert geo.max_deviation == pytest.approx(0.03 * (1 - math.cos(math.pi / 8)), rel=1e-6)
    assert geo.max_deviation > 50 * roller_geometry(0.05, 8).max_deviation
    assert 'type="sphere"' in mjcf(options=ModelOptions(roller_shape="sphere"))


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("mu", 0.0),
        ("motor_lag", -1e-3),
        ("gear_friction", float("nan")),
        ("armature", -1.0),
        ("slope", 2.0),
        ("payload_mass", -1.0),
        ("rollers", 2),
        ("roller_shape", "mesh"),
        ("roller_radius", 0.0),
        ("wheel_mass", 0.0),
        ("timestep", 0.0),
        ("contact_timeconst", 5e-4),
    ],
)
def test_bad_option_names_its_field(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        ModelOptions(**{field: value})


def test_engine_variants_cover_the_grid() -> None:
    from omrctl.world.mujoco import engine_variants

    grid = engine_variants()
    assert len(grid) == 12 and len(set(grid.values())) == 12
    picked = grid["mu 0.8, lag 2 ms, friction 0.02 N m"]
    assert (picked.mu, picked.motor_lag, picked.gear_friction) == (0.8, 0.002, 0.02)
    assert picked.timestep == ModelOptions().timestep


def test_bad_robot_names_its_field() -> None:
    with pytest.raises(ValueError, match=r"a\[1\]"):
        mjcf(SimpleNamespace(m=10.0, J=0.5, r=0.05, l=0.4, a=(0.2, -0.3, 0.4), b=B))
    with pytest.raises(ValueError, match="wheel_mass"):
        mjcf(PlantParams(m=0.5))
    with pytest.raises(ValueError, match="J"):
        mjcf(PlantParams(J=0.1))


def _mass_matrix(mj: Any, model: Any) -> np.ndarray:
    data = mj.MjData(model)
    mj.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mj.mj_fullM(model, data, full)
    return full


@pytest.mark.parametrize(
    "robot",
    [PlantParams(), PlantParams(m=13.0, J=0.61, r=0.06, l=0.33, a=(0.25, 0.2, 0.3), b=(0.02, 0.01, 0.012))],
)
def test_whole_robot_has_exactly_m_and_j(robot: PlantParams) -> None:
    mj = _mujoco()
    model = mj.MjModel.from_xml_string(mjcf(robot))
    full = _mass_matrix(mj, model)
    # free joint: translation block = total mass, yaw entry = inertia of the whole tree about z
    np.testing.assert_allclose(np.diag(full)[:3], robot.m, rtol=1e-12)
    assert full[5, 5] == pytest.approx(robot.J, rel=1e-9)
    assert full[0, 5] == pytest.approx(0.0, abs=1e-12)  # centre of mass on the axis
    spin = mass_properties(robot).wheel_spin_inertia
    for i in (1, 2, 3):
        k = model.joint(f"wheel{i}").dofadr[0]
        assert full[k, k] == pytest.approx(spin, rel=1e-9)


def test_armature_adds_to_the_wheel_spin_inertia() -> None:
    mj = _mujoco()
    options = ModelOptions(armature=3e-3)
    full = _mass_matrix(mj, mj.MjModel.from_xml_string(mjcf(options=options)))
    model = mj.MjModel.from_xml_string(mjcf(options=options))
    k = model.joint("wheel2").dofadr[0]
    assert full[k, k] == pytest.approx(mass_properties(PlantParams()).wheel_spin_inertia + 3e-3, rel=1e-9)
    assert full[5, 5] == pytest.approx(0.5, rel=1e-9)  # the robot's J is unchanged


def test_payload_adds_its_mass() -> None:
    mj = _mujoco()
    model = mj.MjModel.from_xml_string(mjcf(options=ModelOptions(payload_mass=2.0, payload_offset=(0.1, 0.0, 0.1))))
    full = _mass_matrix(mj, model)
    np.testing.assert_allclose(np.diag(full)[:3], 12.0, rtol=1e-12)
    assert full[5, 5] == pytest.approx(0.5 + 2.0 * 0.1**2 + 0.4 * 2.0 * 0.05**2, rel=1e-9)


def test_slope_and_payload_come_from_plant_11s_description() -> None:
    from omrctl.world.plant import Payload, PlantOptions, Slope, WheelFriction

    base = ModelOptions(mu=0.5)
    slope = ModelOptions.from_plant(PlantOptions(slope=Slope(angle=math.radians(3.0), direction=0.5)), base)
    assert (slope.slope, slope.slope_direction, slope.mu, slope.payload_mass) == (math.radians(3.0), 0.5, 0.5, 0.0)
    payload = ModelOptions.from_plant(PlantOptions(payload=Payload(mass=4.0, offset=(0.1, -0.05), inertia=0.02)))
    assert (payload.payload_mass, payload.payload_offset, payload.payload_inertia) == (4.0, (0.1, -0.05, 0.1), 0.02)
    assert payload.slope == 0.0 and ModelOptions.from_plant(PlantOptions()) == ModelOptions()
    with pytest.raises(ValueError, match="gear_friction"):
        ModelOptions.from_plant(PlantOptions(friction=WheelFriction()))
    with pytest.raises(ValueError, match="h_scale"):
        ModelOptions.from_plant(PlantOptions(h_scale=2.0))
    with pytest.raises(ValueError, match="gravity"):
        ModelOptions.from_plant(PlantOptions(slope=Slope(g=9.0)))
    with pytest.raises(ValueError, match="payload_inertia"):
        ModelOptions(payload_inertia=-1.0)
    mj = _mujoco()
    full = _mass_matrix(mj, mj.MjModel.from_xml_string(mjcf(options=payload)))
    np.testing.assert_allclose(np.diag(full)[:3], 14.0, rtol=1e-12)
    assert full[5, 5] == pytest.approx(0.5 + 4.0 * (0.1**2 + 0.05**2) + 0.02, rel=1e-9)  # its own inertia counts


def test_wheels_sit_at_phi_with_their_axes_pointing_inwards() -> None:
    mj = _mujoco()
    model = mj.MjModel.from_xml_string(mjcf())
    data = mj.MjData(model)
    mj.mj_forward(model, data)
    for i, phi in enumerate(PHI, start=1):
        n = np.array([math.cos(phi), math.sin(phi), 0.0])
        np.testing.assert_allclose(data.body(f"wheel{i}").xpos, 0.4 * n + [0, 0, 0.05], atol=1e-12)
        jid = model.joint(f"wheel{i}").id
        np.testing.assert_allclose(data.xaxis[jid], -n, atol=1e-12)


def test_motor_torque_is_a_u_minus_b_omega() -> None:
    mj = _mujoco()
    model = mj.MjModel.from_xml_string(mjcf())
    data = mj.MjData(model)
    dofs = [model.joint(f"wheel{i}").dofadr[0] for i in (1, 2, 3)]
    rng = np.random.default_rng(3)
    for _ in range(5):
        u = rng.uniform(-12, 12, 3)
        omega = rng.uniform(-60, 60, 3)
        data.ctrl[:] = u
        data.qvel[dofs] = omega
        mj.mj_forward(model, data)
        np.testing.assert_allclose(data.actuator_force, A * u - B * omega, rtol=1e-9, atol=1e-12)


def test_motor_lag_is_a_first_order_lag_of_the_whole_torque() -> None:
    """With L/R = T the torque follows tau' = (a u - b omega - tau) / T from 0, back-EMF
    included: checked against that ODE integrated along the simulated wheel speeds."""
    mj = _mujoco()
    lag = 0.004
    model = mj.MjModel.from_xml_string(mjcf(options=ModelOptions(motor_lag=lag)))
    data = mj.MjData(model)
    mj.mj_forward(model, data)
    dofs = [model.joint(f"wheel{i}").dofadr[0] for i in (1, 2, 3)]
    u = np.array([6.0, -4.0, 3.0])
    data.ctrl[:] = u
    h = model.opt.timestep
    tau_ref = np.zeros(3)
    taus, refs = [], []
    for _ in range(int(0.04 / h)):
        omega = data.qvel[dofs].copy()
        mj.mj_step(model, data)
        target = A * u - B * omega
        tau_ref = target + (tau_ref - target) * math.exp(-h / lag)
        taus.append(data.actuator_force.copy())
        refs.append(tau_ref.copy())
    taus_a, refs_a = np.array(taus), np.array(refs)
    scale = np.abs(A * u)
    assert np.abs(taus_a - refs_a).max(axis=0) == pytest.approx(0.0, abs=0.02 * scale.max())
    # one time constant in: about 63 % of the stall torque, not all of it
    k = round(lag / h) - 1
    np.testing.assert_allclose(taus_a[k] / (A * u), 1.0 - math.exp(-1.0), atol=0.05)
