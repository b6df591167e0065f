"""The voltage limit D5 on numpy arrays (omrctl.core.saturation) against the core's.

The core's ``Output.u`` is its limit applied to ``u_a + u_s`` (no traction limit, f_max =
inf), so the numpy limit applied to the same sum must give the same bits and the same
``saturated`` flag.  A low u_max and a start far outside the funnel make most steps
saturate.
"""

from __future__ import annotations

import math

import numpy as np

import omrctl
from omrctl.core.saturation import saturate
from omrctl.world.plant import Plant
from omrctl.world.references import Circle


def core_outputs(u_max: float, n: int = 1500) -> list[omrctl.Output]:
    p = omrctl.Params.paper(1).replace(u_max=u_max)
    c = omrctl.Controller(p)
    plant = Plant()
    plant.reset((0.45, -0.4, 0.3), (0.5, -0.5, 1.0))
    ref = Circle()
    outs = []
    for k in range(n):
        t = k * 1e-3
        out = c.step(t, plant.xi, plant.xi_dot, *ref(t))
        outs.append(out)
        plant.advance(out.u.tolist(), 1e-3)
    return outs


def test_the_limit_is_the_cores_bit_for_bit() -> None:
    u_max = 2.0
    outs = core_outputs(u_max)
    before = np.array([o.u_a + o.u_s for o in outs])
    want = np.array([o.u for o in outs])
    flags = np.array([o.saturated for o in outs])
    assert 0.2 < flags.mean() < 1.0  # both branches are exercised
    # the peak ·(u_max/peak) product misses u_max on some steps: the pinned peak is seen
    kappa = u_max / np.abs(before).max(axis=1)
    assert np.any(np.abs(before * kappa[:, None]).max(axis=1)[flags] != u_max)
    got, k_rows, sat = saturate(before, u_max)
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(sat, flags)
    np.testing.assert_array_equal(k_rows, np.where(flags, kappa, 1.0))
    # one command at a time: the same bits
    for b, w, f in zip(before, want, flags, strict=True):
        u1, k1, s1 = saturate(b, u_max)
        np.testing.assert_array_equal(u1, w)
        assert bool(s1) == f and k1.shape == ()


def test_the_limit_keeps_the_direction_and_leaves_the_rest() -> None:
    u = np.array([[24.0, -6.0, 3.0], [1.0, 2.0, -3.0], [-30.0, 1.0, 2.0], [np.nan, 1.0, 50.0]])
    got, kappa, sat = saturate(u, 12.0)
    np.testing.assert_allclose(got[0], u[0] / 2.0)
    np.testing.assert_allclose(got[2], u[2] * 0.4)
    assert got[2, 0] == -12.0
    np.testing.assert_array_equal(got[1], u[1])
    np.testing.assert_array_equal(got[3], u[3])  # a non-finite command is not limited
    assert sat.tolist() == [True, False, True, False]
    np.testing.assert_allclose(kappa, [0.5, 1.0, 0.4, 1.0])
    unlimited, k, s = saturate(u[:3], math.inf)
    np.testing.assert_array_equal(unlimited, u[:3])
    assert not s.any() and np.all(k == 1.0)
