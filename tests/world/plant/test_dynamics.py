"""omrctl.world.plant.dynamics: the constants of a robot, (11)'s acceleration against its
matrix form, the payload's coupled mass matrix against its kinetic energy, the two
backends (floats, numpy rows) and the RK4 step count."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from omrctl.world.plant import PlantOptions, PlantParams
from omrctl.world.plant.dynamics import (
    PHI,
    build_accel,
    kinetic_energy,
    rk4,
    row_constants,
    section4,
    substeps_for,
)
from omrctl.world.plant.options import Payload, Slope

P = PlantParams()
STATE = (0.3, -0.2, 0.7, 0.4, -0.1, 0.5)  # x, y, theta, x_dot, y_dot, theta_dot
U = (3.0, -2.0, 1.0)


def _accel(options: PlantOptions, h: object = None, d: object = None, backend: object = math) -> object:
    return build_accel(row_constants(P, options), options, h=h, d=d, sin=backend.sin, cos=backend.cos,  # type: ignore[attr-defined,arg-type]
                       tanh=backend.tanh)  # type: ignore[attr-defined]  # fmt: skip


def _h_matrix(theta: float) -> np.ndarray:
    return np.array([[-math.sin(theta + p), math.cos(theta + p), P.l] for p in PHI])


def test_the_acceleration_is_eq_11_in_matrix_form() -> None:
    """M xi_ddot = (1/r) H^T I_a u - (1/r^2) H^T I_b H xi_dot + h + d."""
    h = section4(math.sin, math.cos)
    d = (1.0, -2.0, 0.3)
    acc = _accel(PlantOptions(), h=h, d=lambda t: d)
    got = np.array(acc(*STATE, 0.0, *(P.a[i] * U[i] / P.r for i in range(3))))  # type: ignore[operator]
    H = _h_matrix(STATE[2])
    xi_dot = np.array(STATE[3:])
    rhs = H.T @ (np.array(P.a) * U) / P.r - H.T @ np.diag(P.b) @ H @ xi_dot / P.r**2 + np.array(h(*STATE)) + d
    np.testing.assert_allclose(got, rhs / np.array([P.m, P.m, P.J]), rtol=1e-12, atol=1e-12)


def test_section_4s_h_at_a_point() -> None:
    x, y, th, vx, vy, _ = STATE
    want = (y * th * math.cos(x + vx + vy * th), math.sin(x + 2.0) * y + th * math.cos(y + vx) + vy * th,
            x * vy * th / (2.0 + math.sin(x * vy + th + 2.0)))  # fmt: skip
    assert section4(math.sin, math.cos)(*STATE) == want
    assert section4(math.sin, math.cos)(x, y, th, vx, vy, 99.0) == want  # the yaw rate does not enter


def test_a_payload_combines_mass_centre_and_inertia() -> None:
    pay = Payload(mass=4.0, offset=(0.2, -0.1), inertia=0.3)
    k = row_constants(P, PlantOptions(payload=pay))
    assert k.mass == P.m + 4.0
    assert k.com == pytest.approx((4.0 * 0.2 / k.mass, -4.0 * 0.1 / k.mass))
    assert k.inertia == pytest.approx(P.J + 0.3 + 4.0 * 0.05 - k.mass * (k.com[0] ** 2 + k.com[1] ** 2))
    plain = row_constants(P, PlantOptions())
    assert (plain.mass, plain.com, plain.inertia) == (P.m, (0.0, 0.0), P.J)
    assert (plain.gravity, plain.coulomb) == ((0.0, 0.0), 0.0)
    assert plain.ka == tuple(a / P.r for a in P.a) and plain.kb == pytest.approx(tuple(b / P.r**2 for b in P.b))
    slope = row_constants(P, PlantOptions(slope=Slope(angle=math.radians(10.0), direction=0.0)))
    assert slope.gravity == pytest.approx((P.m * 9.81 * math.sin(math.radians(10.0)), 0.0), abs=1e-12)


def test_without_forces_a_payload_keeps_energy_and_momentum() -> None:
    """No wheel damping, no h: the coupled equations conserve T (the module docstring's
    kinetic energy) and the total linear momentum m'(p_dot + theta_dot rho)."""
    opts = PlantOptions(payload=Payload(mass=4.0, offset=(0.2, -0.1), inertia=0.3))
    k = replace(row_constants(P, opts), kb=(0.0, 0.0, 0.0))  # no back-EMF damping
    acc = build_accel(k, opts, h=None, d=None, sin=math.sin, cos=math.cos, tanh=math.tanh)
    state = (0.0, 0.0, 0.3, 0.2, -0.1, 2.0)
    end, t = rk4(acc, state, 0.0, 0.0, 0.0, 0.0, 1e-3, 1000)
    assert t == pytest.approx(1.0)

    def momentum(s: tuple[float, ...]) -> np.ndarray:
        th, vx, vy, w = s[2], s[3], s[4], s[5]
        qx = math.cos(th) * k.com[0] - math.sin(th) * k.com[1]
        qy = math.sin(th) * k.com[0] + math.cos(th) * k.com[1]
        return k.mass * np.array([vx - w * qy, vy + w * qx])

    e0 = kinetic_energy(k, *state[2:], cos=math.cos, sin=math.sin)
    e1 = kinetic_energy(k, *end[2:], cos=math.cos, sin=math.sin)
    assert e1 == pytest.approx(e0, rel=1e-9)
    np.testing.assert_allclose(momentum(end), momentum(state), rtol=1e-9, atol=1e-12)
    plain = row_constants(P, PlantOptions())
    xi_dot = np.array(STATE[3:])
    assert kinetic_energy(plain, *STATE[2:], cos=math.cos, sin=math.sin) == pytest.approx(
        0.5 * xi_dot @ np.diag([P.m, P.m, P.J]) @ xi_dot
    )


def test_floats_and_numpy_rows_give_the_same_step() -> None:
    h_f, h_n = section4(math.sin, math.cos), section4(np.sin, np.cos)
    f = [P.a[i] * U[i] / P.r for i in range(3)]
    one, _ = rk4(_accel(PlantOptions(), h=h_f), STATE, 0.0, *f, 1e-3, 5)  # type: ignore[arg-type]
    rows = tuple(np.array([v, v]) for v in STATE)
    two, _ = rk4(_accel(PlantOptions(), h=h_n, backend=np), rows, 0.0, *(np.array([v, v]) for v in f), 1e-3, 5)  # type: ignore[arg-type]
    for a, b in zip(one, two, strict=True):
        np.testing.assert_allclose(b, [a, a], rtol=1e-14, atol=1e-15)


def test_the_substeps_cover_the_period_within_the_largest_step() -> None:
    assert substeps_for(1e-3, 1e-3) == 1
    assert substeps_for(1e-3, 4e-4) == 3  # ceil(2.5)
    assert substeps_for(2e-3, 1e-3) == 2
    assert substeps_for(1 / 300, 1 / 3000) == 10  # 10.000000000000002 in floats: no extra step from rounding
    assert substeps_for(1e-3, 1.0, substeps=4) == 4
    assert substeps_for(5e-3, 1e-3, substeps=2) == 5
