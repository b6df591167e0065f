"""The plant options (omrctl.world.plant.PlantOptions): unmodelled dynamics beyond (11).

Each option off is the paper's plant bit for bit; each on changes the trajectory; the
scalar plant and the bank agree with every option; the payload's coupled equations keep
the energy balance and, without friction, the momenta; the slope and the friction have
their closed-form limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from omrctl.world.plant import (
    Payload,
    Plant,
    PlantBank,
    PlantOptions,
    PlantParams,
    Slope,
    WheelFriction,
    section4_h,
)

EQUAL = PlantParams(a=(0.3, 0.3, 0.3), b=(0.015, 0.015, 0.015))
XI0, V0 = (0.2, -0.1, 0.3), (0.3, 0.2, -0.5)
ZERO = PlantOptions(WheelFriction(coulomb=0.0, viscous=0.0), Payload(mass=0.0), Slope(angle=0.0), h_scale=1.0)
ONE_EACH = {
    "friction": PlantOptions(friction=WheelFriction()),
    "payload": PlantOptions(payload=Payload()),
    "slope": PlantOptions(slope=Slope()),
    "h10": PlantOptions(h_scale=10.0),
    "harder": PlantOptions.harder(),
}


def _inputs(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-6.0, 6.0, (n, 3))


def _run_scalar(options: PlantOptions | None, steps: int = 500, **kw: object) -> Plant:
    plant = Plant(options=options, xi0=XI0, xi_dot0=V0, **kw)  # type: ignore[arg-type]
    for u in _inputs(steps):
        plant.advance(u.tolist(), 1e-3)
    return plant


def test_options_that_are_off_are_the_paper_plant_bit_for_bit() -> None:
    a, b = _run_scalar(None), _run_scalar(ZERO)
    assert a.xi == b.xi and a.xi_dot == b.xi_dot
    assert not ZERO.active and ZERO.describe() == "the paper's plant (11)"
    bank_a, bank_b = PlantBank(n=3), PlantBank(n=3, options=ZERO)
    for bank in (bank_a, bank_b):
        bank.reset(XI0, V0)
        for u in _inputs(300):
            bank.advance(u, 1e-3)
    np.testing.assert_array_equal(bank_a.xi, bank_b.xi)
    np.testing.assert_array_equal(bank_a.xi_dot, bank_b.xi_dot)


@pytest.mark.parametrize("key", sorted(ONE_EACH))
def test_each_option_changes_the_trajectory(key: str) -> None:
    a, b = _run_scalar(None), _run_scalar(ONE_EACH[key])
    assert np.abs(np.subtract(a.xi, b.xi)).max() > 1e-3, key
    assert ONE_EACH[key].active and ONE_EACH[key].describe() != "the paper's plant (11)"


@pytest.mark.parametrize("key", sorted(ONE_EACH))
def test_the_scalar_plant_and_the_bank_agree_with_every_option(key: str) -> None:
    """One description, two backends: the same operations on floats and on rows (equal
    wherever numpy's transcendental functions equal math's)."""
    opts = ONE_EACH[key]
    rng = np.random.default_rng(4)
    params = [PlantParams().perturbed(rng) for _ in range(3)]
    bank = PlantBank(params, options=opts)
    bank.reset(XI0, V0)
    singles = [Plant(p, options=opts, xi0=XI0, xi_dot0=V0) for p in params]
    for u in _inputs(400, 1):
        bank.advance(np.tile(u, (3, 1)), 1e-3)
        for s in singles:
            s.advance(u.tolist(), 1e-3)
    np.testing.assert_allclose(bank.xi, [s.xi for s in singles], rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(bank.xi_dot, [s.xi_dot for s in singles], rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(bank.kinetic_energy(), [s.kinetic_energy() for s in singles], rtol=1e-12)


def _rim_dissipation(plant: Plant) -> float:
    """sum_i b_i omega_i^2: the power the motors' back-EMF takes (u = 0)."""
    om = plant.wheel_speeds()
    return sum(b * w * w for b, w in zip(plant.params.b, om, strict=True))


def test_the_payload_keeps_the_energy_balance() -> None:
    """With u = 0, h = 0, no friction: dT/dt = Q . xi_dot = -sum_i b_i omega_i^2, for the
    coupled mass matrix of the offset payload (trapezoid over 0.1 ms steps)."""
    plant = Plant(h=None, options=PlantOptions(payload=Payload()), xi0=(0.0, 0.0, 0.4), xi_dot0=(0.5, -0.3, 2.0))
    e0 = plant.kinetic_energy()
    lost = 0.0
    p0 = _rim_dissipation(plant)
    for _ in range(10000):
        plant.advance((0.0, 0.0, 0.0), 1e-4)
        p1 = _rim_dissipation(plant)
        lost += 0.5 * (p0 + p1) * 1e-4
        p0 = p1
    assert plant.kinetic_energy() < 0.7 * e0  # it did dissipate
    # the trapezoid's own error is 2.5e-7 here; a coupling term left out is 1e-2 or more
    assert plant.kinetic_energy() == pytest.approx(e0 - lost, rel=1e-6)


def test_without_wheel_forces_the_payload_conserves_both_momenta() -> None:
    """b -> 0: the centre of mass moves at constant velocity and theta_dot is constant,
    while the wheel centre circles around it (the coupling the uncoupled model lacks)."""
    free = PlantParams(b=(1e-12, 1e-12, 1e-12))
    pay = Payload()
    plant = Plant(free, h=None, options=PlantOptions(payload=pay), xi0=(0.0, 0.0, 0.0), xi_dot0=(0.2, 0.0, 3.0))
    m = free.m + pay.mass
    c = (pay.mass * pay.offset[0] / m, pay.mass * pay.offset[1] / m)

    def com_velocity(p: Plant) -> np.ndarray:
        _, _, th = p.xi
        vx, vy, w = p.xi_dot
        q = (math.cos(th) * c[0] - math.sin(th) * c[1], math.sin(th) * c[0] + math.cos(th) * c[1])
        return np.array([vx - w * q[1], vy + w * q[0]])

    v0, w0 = com_velocity(plant), plant.xi_dot[2]
    vy = []
    for _ in range(2000):
        plant.advance((0.0, 0.0, 0.0), 1e-3)
        vy.append(plant.xi_dot[1])
    np.testing.assert_allclose(com_velocity(plant), v0, atol=1e-9)
    assert plant.xi_dot[2] == pytest.approx(w0, rel=1e-9)
    assert max(vy) - min(vy) > 0.2  # the wheel centre swings around the centre of mass


def test_on_a_slope_the_robot_rolls_down_at_the_back_emf_terminal_velocity() -> None:
    """Equal motors, u = 0, h = 0: the downhill force m g sin(alpha) balances the back-EMF
    drag 1.5 b v / r^2 (as a constant disturbance does, tests/world/plant/test_scalar.py)."""
    slope = Slope(angle=math.radians(5.0), direction=math.pi / 2)
    plant = Plant(EQUAL, h=None, options=PlantOptions(slope=slope))
    plant.advance((0.0, 0.0, 0.0), 30.0)
    v_inf = EQUAL.m * 9.81 * math.sin(math.radians(5.0)) * EQUAL.r**2 / (1.5 * EQUAL.b[0])
    assert plant.xi_dot[1] == pytest.approx(v_inf, rel=1e-4)
    assert abs(plant.xi_dot[0]) < 1e-9 and abs(plant.xi_dot[2]) < 1e-9


def test_wheel_friction_adds_the_rim_torques_to_11() -> None:
    """The acceleration with friction minus without is M^-1 H^T f_fric, with
    f_i = (-tau_c tanh(omega_i / omega_eps) - b_v,i omega_i) / r."""
    fr = WheelFriction()
    a = Plant(h=None, xi0=XI0, xi_dot0=V0)
    b = Plant(h=None, options=PlantOptions(friction=fr), xi0=XI0, xi_dot0=V0)
    u = (1.0, -2.0, 0.5)
    p = a.params
    om = np.asarray(a.wheel_speeds())
    f = (-fr.coulomb * np.tanh(om / fr.omega_eps) - np.asarray(fr.viscous) * om) / p.r
    th = XI0[2]
    H = np.array([[-math.sin(th + ph), math.cos(th + ph), p.l] for ph in (0.0, 2 * math.pi / 3, -2 * math.pi / 3)])
    want = np.linalg.solve(p.mass_matrix(), H.T @ f)
    np.testing.assert_allclose(np.subtract(b.acceleration(u), a.acceleration(u)), want, rtol=1e-9, atol=1e-12)


def test_h_scale_multiplies_the_unknown_term() -> None:
    a = Plant(xi0=XI0, xi_dot0=V0)
    b = Plant(options=PlantOptions(h_scale=10.0), xi0=XI0, xi_dot0=V0)
    h = np.asarray(section4_h(XI0, V0))
    want = 9.0 * h / np.array([a.params.m, a.params.m, a.params.J])
    np.testing.assert_allclose(np.subtract(b.acceleration((0, 0, 0)), a.acceleration((0, 0, 0))), want, rtol=1e-12)


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: WheelFriction(omega_eps=0.0), "WheelFriction.omega_eps"),
        (lambda: WheelFriction(coulomb=-1.0), "WheelFriction.coulomb"),
        (lambda: WheelFriction(viscous=(0.1, math.nan, 0.1)), "WheelFriction.viscous"),
        (lambda: Payload(mass=-1.0), "Payload.mass"),
        (lambda: Payload(offset=(0.1, 0.2, 0.3)), "Payload.offset"),
        (lambda: Slope(angle=2.0), "Slope.angle"),
        (lambda: PlantOptions(h_scale=math.inf), "PlantOptions.h_scale"),
        (lambda: PlantOptions(friction=0.08), "PlantOptions.friction"),  # type: ignore[arg-type]
    ],
)
def test_a_bad_option_names_its_field(make: object, field: str) -> None:
    with pytest.raises((ValueError, TypeError), match=field.replace(".", r"\.")):
        make()  # type: ignore[operator]
