"""The robot's constants for N robots and (11) read backwards (omrctl.world.plant.rows),
against the plant itself: voltages from :meth:`PlantRows.voltage_for` applied to
:class:`PlantBank` give back the requested generalised force, and the damping term is the
plant's acceleration at zero voltage.  The two evaluate different expressions (the plant
the forward law on its precomputed a_i/r and b_i/r^2), so they agree to rounding: 1e-12
relative to the size of the force."""

from __future__ import annotations

import numpy as np
import pytest

from omrctl.world.plant import (
    PlantBank,
    PlantParams,
    PlantRows,
    h_inv_t_times_rows,
    h_matrix,
    h_rows,
    h_t_times_rows,
    h_times_rows,
)

N = 12


def robots() -> list[PlantParams]:
    rng = np.random.default_rng(11)
    return [PlantParams().perturbed(rng, spread=0.5, names=("m", "J", "r", "l", "a", "b")) for _ in range(N)]


def states() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(12)
    return rng.uniform(-4, 4, (N, 3)), rng.normal(0, 2, (N, 3)), rng.normal(0, 20, (N, 3))


def test_voltage_for_inverts_the_plant() -> None:
    params = robots()
    model = PlantRows.of(params)
    xi, xi_dot, force = states()
    u = model.voltage_for(xi, xi_dot, force)
    plant = PlantBank(params, h=None)
    plant.reset(xi, xi_dot)
    acc = plant.acceleration(u)
    back = model.mass_times(acc)
    np.testing.assert_allclose(back, force, rtol=0, atol=1e-12 * np.abs(force).max())
    # the model's M is the plant parameters' (12), and M^-1 undoes it
    for i, p in enumerate(params):
        np.testing.assert_allclose(p.mass_matrix() @ acc[i], back[i], rtol=1e-15)
    np.testing.assert_allclose(model.mass_inv_times(back), acc, rtol=1e-15)


def test_the_damping_term_is_the_plants_acceleration_at_zero_voltage() -> None:
    params = robots()
    xi, xi_dot, _ = states()
    plant = PlantBank(params, h=None)
    plant.reset(xi, xi_dot)
    np.testing.assert_allclose(
        PlantRows.of(params).damping_accel(xi, xi_dot), -plant.acceleration(np.zeros((N, 3))), rtol=1e-12, atol=1e-14
    )


def test_the_rows_kinematics_are_h_of_eq6() -> None:
    xi, xi_dot, force = states()
    l = np.array([p.l for p in robots()])
    sin, cos = h_rows(xi[:, 2])
    for i in range(N):
        h = h_matrix(float(xi[i, 2]), float(l[i]))
        one = (slice(i, i + 1),)
        np.testing.assert_allclose(h_times_rows(sin[one], cos[one], l[one], xi_dot[one])[0], h @ xi_dot[i], rtol=1e-14)
        np.testing.assert_allclose(
            h_t_times_rows(sin[one], cos[one], l[one], force[one])[0], h.T @ force[i], rtol=1e-13
        )
        f = h_inv_t_times_rows(sin[one], cos[one], l[one], force[one])[0]
        np.testing.assert_allclose(h.T @ f, force[i], atol=1e-12 * np.abs(force[i]).max())


def test_the_banks_wheel_speeds_are_the_same_kinematics() -> None:
    params = robots()
    xi, xi_dot, _ = states()
    plant = PlantBank(params)
    plant.reset(xi, xi_dot)
    sin, cos = h_rows(xi[:, 2])
    inv_r = np.array([1.0 / p.r for p in params])
    l = np.array([p.l for p in params])
    np.testing.assert_array_equal(plant.wheel_speeds(), h_times_rows(sin, cos, l, xi_dot) * inv_r[:, None])


def test_of_repeats_one_robot_and_rejects_none() -> None:
    m = PlantRows.of(PlantParams(), 4)
    assert len(m) == 4 and m.a.shape == (4, 3)
    with pytest.raises(ValueError, match="at least one robot"):
        PlantRows.of([])
