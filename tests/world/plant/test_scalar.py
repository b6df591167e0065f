"""The OMR plant (11) with the DC-motor model (9), one robot (omrctl.world.plant.scalar):
structure, energy, RK4 (omrctl.world.plant.dynamics through it)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

from omrctl.world.plant import (
    Nonlinearity,
    Plant,
    PlantParams,
    Vec3,
    Vec3Like,
    h_matrix,
    section4_h,
)

EQUAL = PlantParams(a=(0.3, 0.3, 0.3), b=(0.015, 0.015, 0.015))


FArr = npt.NDArray[np.float64]


def accel_reference(
    p: PlantParams,
    xi: Vec3Like,
    xi_dot: Vec3Like,
    u: Vec3Like,
    h: Nonlinearity | None = section4_h,
    d: Sequence[float] = (0.0, 0.0, 0.0),
) -> FArr:
    """xi_ddot from (11) written with matrices, independent of the plant's inlining."""
    H = h_matrix(xi[2], p.l)
    M = p.mass_matrix()
    Ia = np.diag(p.a)
    Ib = np.diag(p.b)
    rhs = (
        H.T @ Ia @ np.asarray(u) / p.r
        - H.T @ Ib @ H @ np.asarray(xi_dot) / p.r**2
        + (np.asarray(h(_v3(xi), _v3(xi_dot))) if h is not None else 0.0)
        + np.asarray(d)
    )
    out: FArr = np.linalg.solve(M, rhs)
    return out


def _v3(x: Vec3Like) -> Vec3:
    return (float(x[0]), float(x[1]), float(x[2]))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_acceleration_matches_matrix_form_of_eq11(seed: int) -> None:
    rng = np.random.default_rng(seed)
    p = PlantParams().perturbed(rng)
    xi = rng.uniform(-2, 2, 3)
    xid = rng.uniform(-1, 1, 3)
    u = rng.uniform(-5, 5, 3)
    d = tuple(rng.uniform(-1, 1, 3).tolist())
    fast = Plant(p, xi0=xi, xi_dot0=xid)  # inlined Section 4 h
    generic = Plant(p, h=lambda a, b: section4_h(a, b), xi0=xi, xi_dot0=xid)
    nominal = Plant(p, h=None, xi0=xi, xi_dot0=xid)
    disturbed = Plant(p, disturbance=lambda t: d, xi0=xi, xi_dot0=xid)
    np.testing.assert_allclose(fast.acceleration(u), accel_reference(p, xi, xid, u), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(generic.acceleration(u), accel_reference(p, xi, xid, u), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(nominal.acceleration(u), accel_reference(p, xi, xid, u, h=None), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(disturbed.acceleration(u), accel_reference(p, xi, xid, u, d=d), rtol=1e-12, atol=1e-12)


def test_back_emf_dissipates_energy_with_zero_input() -> None:
    # u = 0, h = 0: d/dt (1/2 xi_dot^T M xi_dot) = -r^-2 |I_b^(1/2) H xi_dot|^2 <= 0
    plant = Plant(h=None, xi0=(0.0, 0.0, 0.3), xi_dot0=(0.5, -0.3, 1.0))
    energies = [plant.kinetic_energy()]
    for _ in range(3000):
        plant.advance((0.0, 0.0, 0.0), 1e-3)
        energies.append(plant.kinetic_energy())
    diffs = np.diff(energies)
    assert np.all(diffs <= 1e-15)
    assert energies[-1] < 0.2 * energies[0]
    # long horizon: the robot coasts to rest
    plant.advance((0.0, 0.0, 0.0), 30.0)
    assert max(abs(v) for v in plant.xi_dot) < 1e-4


def _analytic_equal_motors(p: PlantParams, xi0: Sequence[float], v0: Sequence[float], t: float) -> tuple[FArr, FArr]:
    """u = 0, h = 0 and equal b_i: H^T H = diag(3/2, 3/2, 3 l^2), so each axis decays."""
    b = p.b[0]
    k_lin = 1.5 * b / (p.r**2 * p.m)
    k_rot = 3.0 * p.l**2 * b / (p.r**2 * p.J)
    ks = (k_lin, k_lin, k_rot)
    xi = [xi0[i] + v0[i] / ks[i] * (1.0 - math.exp(-ks[i] * t)) for i in range(3)]
    v = [v0[i] * math.exp(-ks[i] * t) for i in range(3)]
    return np.array(xi), np.array(v)


def _run(
    p: PlantParams,
    xi0: Sequence[float],
    v0: Sequence[float],
    t_end: float,
    dt: float,
    **kw: Any,
) -> Plant:
    plant = Plant(p, xi0=xi0, xi_dot0=v0, max_step=10.0, **kw)
    n = round(t_end / dt)
    for _ in range(n):
        plant.advance((0.0, 0.0, 0.0), dt)
    return plant


def test_matches_analytic_solution_for_equal_motors() -> None:
    xi0, v0 = (0.1, -0.2, 0.7), (0.4, 0.2, -0.8)
    plant = _run(EQUAL, xi0, v0, 2.0, 1e-3, h=None)
    xi, v = _analytic_equal_motors(EQUAL, xi0, v0, 2.0)
    np.testing.assert_allclose(plant.xi, xi, atol=1e-11)
    np.testing.assert_allclose(plant.xi_dot, v, atol=1e-11)


def test_rk4_fourth_order_convergence_on_analytic_case() -> None:
    xi0, v0 = (0.0, 0.0, 0.0), (0.4, 0.2, -0.8)
    xi_ex, v_ex = _analytic_equal_motors(EQUAL, xi0, v0, 2.0)
    errs = []
    for dt in (0.05, 0.025, 0.0125):
        pl = _run(EQUAL, xi0, v0, 2.0, dt, h=None)
        errs.append(np.abs(np.r_[pl.xi, pl.xi_dot] - np.r_[xi_ex, v_ex]).max())
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(2)]
    assert all(3.75 < q < 4.25 for q in orders), (errs, orders)


def test_rk4_fourth_order_with_input_and_nonlinearity() -> None:
    # Richardson-style: errors against a fine solution shrink ~16x per halving.
    xi0, v0, u = (0.2, -0.1, 0.3), (0.1, 0.2, -0.3), (2.0, -1.0, 1.5)

    def final(dt: float) -> FArr:
        pl = Plant(xi0=xi0, xi_dot0=v0, max_step=10.0)
        for _ in range(round(1.0 / dt)):
            pl.advance(u, dt)
        return np.array(pl.xi + pl.xi_dot)

    ref = final(1e-3)
    e1 = np.abs(final(0.04) - ref).max()
    e2 = np.abs(final(0.02) - ref).max()
    assert 12.0 < e1 / e2 < 20.0, (e1, e2)


def test_internal_step_is_bounded_by_max_step() -> None:
    u = (1.0, 2.0, -1.0)
    a = Plant(xi0=(0.1, 0.1, 0.1))
    b = Plant(xi0=(0.1, 0.1, 0.1))
    a.advance(u, 0.01)  # 10 internal steps of 1 ms
    for _ in range(10):
        b.advance(u, 1e-3)
    np.testing.assert_allclose(a.xi, b.xi, rtol=0, atol=1e-14)
    np.testing.assert_allclose(a.xi_dot, b.xi_dot, rtol=0, atol=1e-13)
    assert a.t == pytest.approx(0.01)
    c = Plant(xi0=(0.1, 0.1, 0.1), max_step=10.0)
    c.advance(u, 0.01, substeps=10)
    np.testing.assert_allclose(c.xi, b.xi, rtol=0, atol=1e-14)


def test_constant_disturbance_gives_terminal_velocity() -> None:
    F = 0.3
    plant = Plant(EQUAL, h=None, disturbance=lambda t: (F, 0.0, 0.0))
    plant.advance((0.0, 0.0, 0.0), 25.0)
    v_inf = F * EQUAL.r**2 / (1.5 * EQUAL.b[0])
    assert plant.xi_dot[0] == pytest.approx(v_inf, rel=1e-4)
    assert abs(plant.xi_dot[1]) < 1e-9 and abs(plant.xi_dot[2]) < 1e-9


def test_voltage_drives_expected_direction() -> None:
    # pure rotation: equal voltages give H^T I_a u ∝ [.., .., l sum(a_i u_i)] only in theta for equal a
    plant = Plant(EQUAL, h=None)
    acc = plant.acceleration((1.0, 1.0, 1.0))
    assert abs(acc[0]) < 1e-12 and abs(acc[1]) < 1e-12
    assert acc[2] == pytest.approx(EQUAL.l * 3 * EQUAL.a[0] / EQUAL.r / EQUAL.J)
