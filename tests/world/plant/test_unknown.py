"""The nonlinearity of Section 4 (omrctl.world.plant.unknown), scalar and array forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from omrctl.world.plant import section4_h, section4_h_array


def test_section4_h_values_and_array_version() -> None:
    xi, xid = (0.3, -0.2, 0.5), (0.1, 0.4, -0.3)
    z1, z2, z3 = xi
    d1, d2, _ = xid
    expect = (
        z2 * z3 * math.cos(z1 + d1 + d2 * z3),
        math.sin(z1 + 2) * z2 + z3 * math.cos(z2 + d1) + d2 * z3,
        z1 * d2 * z3 / (2 + math.sin(z1 * d2 + z3 + 2)),
    )
    assert section4_h(xi, xid) == pytest.approx(expect, rel=1e-15)
    arr = section4_h_array(np.array([xi, xi]), np.array([xid, xid]))
    np.testing.assert_allclose(arr, [expect, expect], rtol=1e-14)
