"""MuJoCo plant against plant (11): direction, short-horizon agreement, traction, time
step, determinism, and the plant interface (state, reset, disturbance, rows).

Skips without mujoco (>= 4).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import omrctl.world.mujoco  # noqa: F401  (first: picks MUJOCO_GL=egl on a headless machine)

pytest.importorskip("mujoco", minversion="4", reason="mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')")

from omrctl.loop.baselines import ComputedTorque, PDGains
from omrctl.world.mujoco import ModelOptions, MujocoPlant, equivalent_params
from omrctl.world.plant import PlantBank, PlantParams, h_matrix

XI0 = np.array([0.1, 0.1, 0.1])
DT = 1e-3

# voltage patterns, at most 6 V on a wheel: translations, turns and mixtures
PATTERNS = 2.0 * np.array(
    [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, -1, 0], [2, -1, -1], [1, 1, 1], [3, -2, 1]], dtype=float
)


def _run(plant: MujocoPlant | PlantBank, u: np.ndarray, seconds: float, xi0: np.ndarray = XI0) -> None:
    plant.reset(xi0)
    for _ in range(round(seconds / DT)):
        plant.advance(u, DT)


def test_one_wheel_moves_the_robot_along_its_column_of_h_transpose() -> None:
    """Voltage on wheel i alone pushes with force f_i along row i of H(theta) (6): the
    start of the motion points along M_eff^-1 H^T e_i (M_eff with the wheel inertia)."""
    theta0 = 0.3
    eq = equivalent_params(PlantParams())
    m_inv = np.array([1 / eq.m, 1 / eq.m, 1 / eq.J])
    hmat = h_matrix(theta0, 0.4)
    scale = np.array([1.0, 1.0, 0.4])  # compare x, y and l theta: all in metres
    plant = MujocoPlant(n=3)
    _run(plant, 4.0 * np.eye(3), 0.04, np.array([0.0, 0.0, theta0]))
    for i in range(3):
        moved = (plant.xi[i] - [0.0, 0.0, theta0]) * scale
        predicted = m_inv * hmat[i] * scale
        cos = float(moved @ predicted / (np.linalg.norm(moved) * np.linalg.norm(predicted)))
        assert cos > 0.998, (i, moved, predicted)
        big = np.abs(predicted) > 0.2 * np.abs(predicted).max()
        assert np.all(np.sign(moved[big]) == np.sign(predicted[big]))


def test_short_horizon_agrees_with_plant_11_once_the_wheel_inertia_is_added() -> None:
    """Displacement after 0.5 s from rest within 3 % of plant (11) with M_eff.

    The bound: M_eff drops two things, the workless force 1.5 (I_w / r^2) theta_dot v
    of wheels whose speed changes while the robot turns (I_w / r^2 = 0.09 kg; here
    theta_dot <= 4 rad/s and v <= 0.8 m/s give <= 0.4 N against drive forces of 10-40 N,
    1-4 % at the end of the run, less on average) and the contacts' rolling resistance
    (0.6 % of the steady wheel speed, docs/mujoco.md).  Measured: 0.5-1.2 %.
    Without the wheel inertia, plant (11) is off by more in every pattern: the inertia
    is what the comparison sees.
    """
    n = len(PATTERNS)
    mj = MujocoPlant(n=n)
    eq = PlantBank(equivalent_params(PlantParams()), n=n, h=None)
    bare = PlantBank(PlantParams(), n=n, h=None)
    for p in (mj, eq, bare):
        _run(p, PATTERNS, 0.5)
    d_mj, d_eq, d_bare = mj.xi - XI0, eq.xi - XI0, bare.xi - XI0
    rel_eq = np.linalg.norm(d_mj - d_eq, axis=1) / np.linalg.norm(d_eq, axis=1)
    rel_bare = np.linalg.norm(d_mj - d_bare, axis=1) / np.linalg.norm(d_bare, axis=1)
    assert rel_eq.max() < 0.03, rel_eq
    assert np.all(rel_bare > rel_eq), (rel_bare, rel_eq)


def _slip_ratio(plant: MujocoPlant, u: np.ndarray, seconds: float) -> np.ndarray:
    """Per row: integral of |slip| over integral of |rim speed|, all wheels."""
    plant.reset(XI0)
    slip = np.zeros(plant.n)
    rim = np.zeros(plant.n)
    for _ in range(round(seconds / DT)):
        plant.advance(u, DT)
        slip += np.abs(plant.slip()).sum(axis=1)
        rim += 0.05 * np.abs(plant.wheel_speeds()).sum(axis=1)
    return slip / rim


def test_no_slip_below_a_few_volts_and_spinning_at_stall() -> None:
    """The stall rim force a_i u / r reaches the grip mu m g / 3 = 32.7 N at 8.2, 5.5 and
    4.1 V on wheels 1-3: below 3 V the wheels roll (slip < 1 % of the rim travel;
    measured 0.1-0.2 %); 12 V on wheel 3 (96 N) spins it (70 % over the first 0.2 s)."""
    low = 1.5 * PATTERNS  # at most 9 V ...
    low = low / np.abs(low).max(axis=1, keepdims=True) * 3.0  # ... scaled to 3 V peak
    assert _slip_ratio(MujocoPlant(n=len(low)), low, 1.0).max() < 0.01
    stall = np.array([[0.0, 0.0, 12.0]])
    assert _slip_ratio(MujocoPlant(), stall, 0.2)[0] > 0.3
    # with enough friction (4 x 32.7 N > 96 N) the same voltage does not spin the wheel
    assert _slip_ratio(MujocoPlant(options=ModelOptions(mu=4.0)), stall, 0.2)[0] < 0.05


def test_timestep_convergence_and_determinism() -> None:
    u = PATTERNS[[0, 4, 6]] / 2.0
    finals = {}
    for step in (1e-3, 2.5e-4, 6.25e-5):
        p = MujocoPlant(n=3, options=ModelOptions(timestep=step))
        _run(p, u, 0.5)
        finals[step] = p.xi.copy()
    err_coarse = np.abs(finals[1e-3] - finals[6.25e-5]).max()
    err_fine = np.abs(finals[2.5e-4] - finals[6.25e-5]).max()
    assert err_fine < 0.6 * err_coarse
    assert err_fine < 1e-3
    again = MujocoPlant(n=3, options=ModelOptions(timestep=2.5e-4))
    _run(again, u, 0.5)
    assert np.array_equal(again.xi, finals[2.5e-4])


def test_rows_are_independent_robots() -> None:
    both = MujocoPlant(n=2)
    one = MujocoPlant(n=1)
    both.reset([[0.1, 0.1, 0.1], [0.3, -0.2, 1.0]])
    one.reset([0.3, -0.2, 1.0])
    for _ in range(200):
        both.advance([[3.0, -1.0, 2.0], [1.0, 2.0, -2.0]], DT)
        one.advance([[1.0, 2.0, -2.0]], DT)
    assert np.array_equal(both.xi[1], one.xi[0])
    assert np.array_equal(both.xi_dot[1], one.xi_dot[0])


def test_heading_is_unwrapped_and_velocity_is_world_frame() -> None:
    plant = MujocoPlant()
    plant.reset([0.0, 0.0, 7.0])
    assert plant.xi[0, 2] == pytest.approx(7.0, abs=1e-12)
    thetas, xs, vs = [], [], []
    for _ in range(2500):
        plant.advance([6.0, 6.0, 8.0], DT)
        thetas.append(plant.xi[0, 2])
        xs.append(plant.xi[0].copy())
        vs.append(plant.xi_dot[0].copy())
    th = np.array(thetas)
    assert th[-1] > 7.0 + 2 * math.pi  # more than a full turn, no wrap
    assert np.abs(np.diff(th)).max() < 0.02
    # xi_dot is the derivative of xi (central differences), theta_dot included
    x = np.array(xs)
    v = np.array(vs)
    fd = (x[2:] - x[:-2]) / (2 * DT)
    np.testing.assert_allclose(fd, v[1:-1], atol=0.02 * np.abs(v).max(axis=0).max())


def test_reset_starts_at_rest_on_the_floor_or_rolling() -> None:
    plant = MujocoPlant()
    plant.reset([0.2, -0.1, 0.5])
    start = plant.xi.copy()
    for _ in range(200):
        plant.advance([0.0, 0.0, 0.0], DT)
    assert np.abs(plant.xi - start).max() < 1e-4  # resting, no drop or drift
    # a start with velocity: wheels and rollers already turn, so the robot rolls on
    # (losing speed to back-EMF, without the jolt of a skidding start)
    v0 = np.array([0.2, -0.1, 0.3])
    plant.reset([0.0, 0.0, 0.4], v0)
    np.testing.assert_allclose(plant.xi_dot[0], v0, atol=1e-9)
    slips = []
    for _ in range(50):
        plant.advance([0.0, 0.0, 0.0], DT)
        slips.append(np.abs(plant.slip()).max())
    assert max(slips) < 0.01


def test_disturbance_is_a_world_force_on_the_chassis() -> None:
    """A constant push moves the MuJoCo robot as it moves plant (11) with M_eff, within
    3 %: the contacts' rolling resistance, about 0.04 N per wheel (docs/mujoco.md), is
    about 1.5 % of this push."""
    force = np.array([12.0, -8.0, 3.0])
    mj = MujocoPlant(disturbance=lambda t: force)
    eq = PlantBank(equivalent_params(PlantParams()), h=None, disturbance=lambda t: force)
    for p in (mj, eq):
        _run(p, np.zeros(3), 0.4)
    d_mj, d_eq = mj.xi[0] - XI0, eq.xi[0] - XI0
    assert np.linalg.norm(d_mj - d_eq) < 0.03 * np.linalg.norm(d_eq)
    # the push is re-evaluated inside the control period: a force switched on at
    # t = 0.5 ms moves the robot less in the first period than one on from t = 0
    late = MujocoPlant(disturbance=lambda t: force * (t >= 0.5e-3))
    early = MujocoPlant(disturbance=lambda t: force)
    for p in (late, early):
        p.reset(XI0)
        p.advance(np.zeros(3), DT)
    assert 0.0 < late.xi_dot[0, 0] < 0.75 * early.xi_dot[0, 0]


def test_gear_friction_holds_small_voltages() -> None:
    u = np.array([0.05, 0.0, 0.0])  # 0.01 N m on wheel 1, below 0.02 N m of friction
    held = MujocoPlant(options=ModelOptions(gear_friction=0.02))
    free = MujocoPlant()
    for p in (held, free):
        _run(p, u, 0.5)
    # MuJoCo's dry friction is a soft constraint: it creeps, an order of magnitude less
    assert np.abs(held.xi[0] - XI0).max() < 0.1 * np.abs(free.xi[0] - XI0).max()
    assert np.abs(free.xi[0] - XI0).max() > 1e-3


def test_slope_pulls_downhill() -> None:
    plant = MujocoPlant(options=ModelOptions(slope=0.05, slope_direction=math.pi / 2))
    _run(plant, np.zeros(3), 0.5)
    moved = plant.xi[0] - XI0
    assert moved[1] > 1e-3 and abs(moved[0]) < 0.1 * moved[1]


def test_setting_the_state_moves_only_the_rows_that_change() -> None:
    plant = MujocoPlant(n=2)
    twin = MujocoPlant(n=2)
    for p in (plant, twin):
        p.reset(XI0)
        for _ in range(100):
            p.advance([[2.0, 1.0, 0.0], [2.0, 1.0, 0.0]], DT)
    new = plant.xi.copy()
    new[1] = [1.0, 1.0, 0.0]
    plant.xi = new
    assert np.array_equal(plant.xi[0], twin.xi[0])
    np.testing.assert_allclose(plant.xi[1], [1.0, 1.0, 0.0], atol=1e-12)
    for p in (plant, twin):
        for _ in range(100):
            p.advance([[2.0, 1.0, 0.0], [2.0, 1.0, 0.0]], DT)
    assert np.array_equal(plant.xi[0], twin.xi[0])  # row 0 kept its full state


def test_a_non_finite_state_reads_as_nan_until_reset() -> None:
    plant = MujocoPlant(n=2)
    bad = plant.xi.copy()
    bad[0] = np.nan
    plant.xi = bad
    plant.advance(np.zeros((2, 3)), DT)
    assert np.isnan(plant.xi[0]).all() and np.isfinite(plant.xi[1]).all()
    plant.reset(XI0)
    assert np.isfinite(plant.xi).all()
    with pytest.raises(ValueError, match="u"):
        plant.advance([np.nan, 0.0, 0.0], DT)
    with pytest.raises(ValueError, match="dt"):
        plant.advance([0.0, 0.0, 0.0], 0.0)


def test_params_per_row_and_baselines_built_from_them() -> None:
    rows = [PlantParams(), PlantParams().perturbed(7), PlantParams()]
    plant = MujocoPlant(rows)
    assert plant.params == tuple(rows)
    assert plant.model(0) is plant.model(2) and plant.model(1) is not plant.model(0)
    ctrl = ComputedTorque(PDGains.from_bandwidth(5.0), plant.params[1], h=None)
    out = ctrl.step(0.0, (0.1, 0.1, 0.1), (0.0, 0.0, 0.0), (0.5, 0.0, 0.0), (0.0, 0.2, 0.0), (-0.08, 0.0, 0.0))
    assert np.isfinite(out.u).all()
    with pytest.raises(ValueError, match="options"):
        MujocoPlant(rows, options=[ModelOptions(), ModelOptions()])
