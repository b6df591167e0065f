"""The pieces of the numpy transcription (omrctl.core.numpy_law), each against an
independent statement of what it computes: linear algebra against numpy's, the funnel's
clamp against (18), the memberships against their definition (25). The transcription as a
whole is compared with the core in tests/core/test_numpy_step.py."""

from __future__ import annotations

import math

import numpy as np
import pytest

import omrctl
from omrctl.core import numpy_law as law

RNG = np.random.default_rng(7)


def _spd(n: int) -> np.ndarray:
    m = RNG.normal(size=(n, 3, 3))
    out: np.ndarray = m @ np.swapaxes(m, -1, -2) + 0.5 * np.eye(3)
    return out


def test_the_cholesky_solve_solves_symmetric_positive_definite_systems() -> None:
    a, b = _spd(50), RNG.normal(size=(50, 3))
    x = law._cholesky_solve(a, b)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", a, x), b, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(x, np.linalg.solve(a, b[..., None])[..., 0], rtol=1e-8, atol=1e-10)


def test_the_cofactor_determinant_and_adjugate_agree_with_the_matrix_identity() -> None:
    a = RNG.normal(size=(50, 3, 3))
    det = law._det3(a)
    np.testing.assert_allclose(det, np.linalg.det(a), rtol=1e-9, atol=1e-12)
    # A adj(A) = det(A) I, the identity the core's implicit step relies on
    np.testing.assert_allclose(a @ law._adjugate(a), det[:, None, None] * np.eye(3), atol=1e-10)


def test_the_memberships_are_normalised_gaussians_also_far_from_every_centre() -> None:
    centres, widths = np.array([-1.0, 0.0, 1.0]), np.array([0.5, 0.5, 0.5])
    x = np.array([[0.2, -0.7, 3.0]])
    mu = law._normalised(x, centres, widths)
    g = np.exp(-(((x[..., None] - centres) / widths) ** 2))
    np.testing.assert_allclose(mu, g / g.sum(axis=-1, keepdims=True), rtol=1e-12)
    # 60 widths out every Gaussian underflows to 0; log-sum-exp still gives a partition of one
    far = law._normalised(np.array([[30.0, -30.0, 0.0]]), centres, widths)
    assert np.all(np.isfinite(far)) and np.allclose(far.sum(axis=-1), 1.0)
    assert far[0, 0].argmax() == 2 and far[0, 1].argmax() == 0


def test_the_funnel_clamps_the_ratio_at_x_max_and_differentiates_e_over_rho() -> None:
    p = law._Gains(omrctl.Params.paper(1))
    e, e_dot = np.array([0.0, 0.3, -5.0]), np.array([0.1, 0.0, 0.0])
    rho, rho_dot, _, x, over, x_dot = law._funnel(p, 0.0, e, e_dot)
    assert np.allclose(rho, p.rho_0) and np.all(rho_dot < 0.0)
    assert over.tolist() == [False, False, True] and x[2] == -p.x_max
    assert x[1] == pytest.approx(0.3 / rho[1])
    np.testing.assert_allclose(x_dot, e_dot / rho - e * rho_dot / rho**2)


def test_a_finite_traction_limit_is_refused_by_name() -> None:
    assert math.isinf(law._no_traction_limit(law._Gains(omrctl.Params.paper(1))).f_max)
    finite = law._Gains(omrctl.Params.paper(1).replace(f_max=30.0))
    with pytest.raises(ValueError, match="f_max"):
        law._no_traction_limit(finite)
