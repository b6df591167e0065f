"""The performance bound (15) on numpy arrays (omrctl.core.funnel) against the core's own
``Output.rho`` over real step sequences.

The formula is the core's in the core's order of operations, so with the core's
exponential (the C library's ``exp``, :func:`math.exp`) the bits agree exactly.  With
numpy's float64 ``exp``, which is not the C library's (it differs by one ulp on a few
per cent of arguments), ρ agrees to 2 ulp: one ulp from the decay, carried by one
multiplication and one addition of positive terms.  The step times are dyadic, so the
core's funnel clock (the sum of the intervals) equals ``t - t_0`` exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import omrctl
from omrctl.core.funnel import Funnel, bound

C_EXP = np.vectorize(math.exp, otypes=[np.float64])

PARAMS = {
    "paper case 1": omrctl.Params.paper(1),
    "paper case 2": omrctl.Params.paper(2),
    # distinct rates per axis: the core's one-exponential-per-rate branch takes the other path
    "per-axis rates": omrctl.Params.paper(1).replace(alpha_0=[0.3, 0.7, 1.1], rho_0=[0.5, 0.4, 0.6]),
}


def core_rho(p: omrctl.Params, t: np.ndarray) -> np.ndarray:
    """The core's ``Output.rho`` along the step times t (the error stays inside the funnel)."""
    c = omrctl.Controller(p)
    z = np.zeros(3)
    return np.array([c.step(float(tk), [0.01, 0.02, 0.03], z, z, z, z).rho for tk in t])


def times(n: int = 6000) -> np.ndarray:
    # dyadic step and start, 12 s in all, past the point where ρ = ρ_∞ in f64 for α = 1.1
    return 0.375 + np.arange(n) * 2.0**-9


@pytest.mark.parametrize("name", list(PARAMS))
def test_the_funnel_is_the_cores_bit_for_bit_with_the_cores_exp(name: str) -> None:
    p = PARAMS[name]
    t = times()
    f = Funnel.of(p)
    rho, _, _ = bound(np.asarray(f.rho_0), np.asarray(f.rho_inf), np.asarray(f.alpha_0), (t - t[0])[:, None], C_EXP)
    np.testing.assert_array_equal(rho, core_rho(p, t))


@pytest.mark.parametrize("name", list(PARAMS))
def test_the_funnel_with_numpys_exp_is_within_two_ulp_of_the_cores(name: str) -> None:
    p = PARAMS[name]
    t = times()
    want = core_rho(p, t)
    got = Funnel.of(p).rho(t - t[0])
    assert got.shape == want.shape
    assert np.all(np.abs(got - want) <= 2.0 * np.spacing(want))


def test_the_derivatives_are_those_of_the_formula() -> None:
    p = PARAMS["per-axis rates"]
    r0, ri, a0 = p.rho_0, p.rho_inf, p.alpha_0
    t = np.linspace(0.0, 8.0, 81)[:, None]
    rho, rho_dot, rho_ddot = bound(r0, ri, a0, t)
    np.testing.assert_allclose(rho, (r0 - ri) * np.exp(-a0 * t) + ri, rtol=1e-15)
    np.testing.assert_allclose(rho_dot, -a0 * (r0 - ri) * np.exp(-a0 * t), rtol=1e-15)
    np.testing.assert_allclose(rho_ddot, a0 * a0 * (r0 - ri) * np.exp(-a0 * t), rtol=1e-15)
    # and they are derivatives: central differences of rho and rho_dot
    h = 1e-5
    up, dn = bound(r0, ri, a0, t + h), bound(r0, ri, a0, t - h)
    np.testing.assert_allclose((up[0] - dn[0]) / (2 * h), rho_dot, rtol=1e-8)
    np.testing.assert_allclose((up[1] - dn[1]) / (2 * h), rho_ddot, rtol=1e-8)


def test_the_default_funnel_is_the_paper_presets() -> None:
    p = omrctl.Params.paper(1)
    assert Funnel() == Funnel.of(p)
    assert Funnel().rho(0.0).tolist() == p.rho_0.tolist()
    assert Funnel().rho(np.array([0.0, 1e3])).shape == (2, 3)
