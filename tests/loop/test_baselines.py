"""The baselines of the evaluation (omrctl.loop.baselines): computed torque, the PID bank
and the voltage limit, and that their funnel, limit and robot model are the shared ones
(omrctl.core.funnel, omrctl.core.saturation, omrctl.world.plant.rows)."""

from __future__ import annotations

import math

import numpy as np

import omrctl
from omrctl.core.funnel import Funnel
from omrctl.core.saturation import saturate
from omrctl.loop import baselines
from omrctl.loop.baselines import ComputedTorque, ComputedTorqueBank, PDGains, PIDBank, PIDGains, limit_voltage
from omrctl.world.plant import Plant, PlantBank, PlantParams, PlantRows


def test_computed_torque_with_the_true_model_commands_the_wanted_acceleration() -> None:
    p = PlantParams().perturbed(3)
    plant = Plant(p, xi0=(0.3, -0.2, 0.4), xi_dot0=(0.1, 0.2, -0.3))
    ct = ComputedTorque(PDGains.from_bandwidth(5.0), p, u_max=math.inf)
    out = ct.step(0.0, plant.xi, plant.xi_dot, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    e, e_dot = np.asarray(plant.xi), np.asarray(plant.xi_dot)
    np.testing.assert_allclose(plant.acceleration(out.u.tolist()), -25.0 * e - 10.0 * e_dot, atol=1e-12)
    # the reported eta is (24): the acceleration at u = 0
    np.testing.assert_allclose(out.eta_hat, plant.acceleration((0.0, 0.0, 0.0)), atol=1e-12)
    assert out.switch == 0.0 and math.isnan(out.det)


def test_pid_decouples_the_nominal_robot_and_winds_up_only_when_unsaturated() -> None:
    plant = Plant(PlantParams(), h=None, xi0=(0.3, -0.2, 0.4), xi_dot0=(0.1, 0.2, -0.3))
    pid = PIDBank(PIDGains.from_bandwidth(2.0), 1, u_max=math.inf)
    z = np.zeros((1, 3))
    out = pid.step(0.0, np.array([plant.xi]), np.array([plant.xi_dot]), z, z, z)
    e, e_dot = np.asarray(plant.xi), np.asarray(plant.xi_dot)
    np.testing.assert_allclose(plant.acceleration(out.u[0].tolist()), -12.0 * e - 6.0 * e_dot, atol=1e-12)

    big = np.array([[5.0, 0.0, 0.0]])
    sat = PIDBank(PIDGains.from_bandwidth(2.0), 1, u_max=1.0)
    first = sat.step(0.0, big, z, z, z, z)
    assert first.saturated[0]
    sat.step(0.1, big, z, z, z, z)  # held: the previous step saturated
    free = PIDBank(PIDGains.from_bandwidth(2.0), 1, u_max=math.inf)
    free.step(0.0, big, z, z, z, z)
    a = free.step(0.1, big, z, z, z, z)
    b = sat.step(0.2, z, z, z, z, z)  # integrator still zero: no windup left
    assert np.all(np.abs(b.u) < 1e-12)
    assert np.any(np.abs(a.u) > 1.0)


def test_limit_voltage_keeps_the_direction() -> None:
    u = np.array([[24.0, -6.0, 3.0], [1.0, 2.0, -3.0]])
    lim, sat = limit_voltage(u, 12.0)
    np.testing.assert_allclose(lim[0], u[0] / 2.0)
    np.testing.assert_array_equal(lim[1], u[1])
    assert sat.tolist() == [True, False]


def test_the_funnel_limit_and_model_are_the_shared_ones() -> None:
    assert baselines.Funnel is Funnel and baselines.RobotModel is PlantRows
    p = omrctl.Params.paper(1)
    pid = PIDBank(PIDGains.from_bandwidth(2.0), 2)
    assert pid.funnel == Funnel.of(p) and pid.u_max == p.u_max
    z = np.zeros((2, 3))
    out = pid.step(0.25, np.full((2, 3), 0.01), z, z, z, z)
    np.testing.assert_array_equal(out.rho, np.broadcast_to(Funnel.of(p).rho(0.0), (2, 3)))


def test_the_baselines_limit_their_voltage_as_the_core_does() -> None:
    # many saturating commands: the limited u is the shared limit's, bit for bit (the peak
    # wheel at u_max exactly, as the core's D5)
    rng = np.random.default_rng(4)
    n = 400
    xi, xi_dot = rng.uniform(-1, 1, (n, 3)), rng.normal(0, 1, (n, 3))
    z = np.zeros((n, 3))
    model = PlantRows.of(PlantParams(), n)
    free = ComputedTorqueBank(PDGains.from_bandwidth(8.0), model, u_max=math.inf).step(0.0, xi, xi_dot, z, z, z)
    limited = ComputedTorqueBank(PDGains.from_bandwidth(8.0), model, u_max=3.0).step(0.0, xi, xi_dot, z, z, z)
    want, _, sat = saturate(free.u, 3.0)
    assert 0.5 < sat.mean() < 1.0
    np.testing.assert_array_equal(limited.u, want)
    np.testing.assert_array_equal(limited.saturated, sat)
    assert np.all(np.abs(limited.u).max(axis=1)[sat] == 3.0)


def test_computed_torque_bank_inverts_the_plant_it_is_given() -> None:
    rng = np.random.default_rng(8)
    params = [PlantParams().perturbed(rng) for _ in range(6)]
    plant = PlantBank(params)
    plant.reset(rng.uniform(-1, 1, (6, 3)), rng.normal(0, 1, (6, 3)))
    ct = ComputedTorqueBank(PDGains.from_bandwidth(4.0), PlantRows.of(params), u_max=math.inf)
    z = np.zeros((6, 3))
    out = ct.step(0.0, plant.xi, plant.xi_dot, z, z, z)
    np.testing.assert_allclose(plant.acceleration(out.u), -16.0 * plant.xi - 8.0 * plant.xi_dot, atol=1e-12)
