"""Reference trajectories: analytic derivatives vs. central finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest

from omrctl.world.references import (
    Circle,
    FigureEight,
    LineWithHeading,
    Reference,
    sample_reference,
    smootherstep,
)

REFERENCES: list[Reference] = [
    Circle(),
    Circle(radius=0.8, omega=-1.3, center=(0.2, -0.1), phase=0.4, heading=0.5),
    FigureEight(),
    FigureEight(a=0.6, b=0.4, omega=0.7, heading="tangent"),
    FigureEight(a=0.6, b=0.4, omega=-0.7, heading="tangent", heading0=0.3),
    FigureEight(a=-0.5, omega=0.5, heading="tangent"),
    LineWithHeading(),
    LineWithHeading(
        start=(1.0, -1.0), direction=2.0, speed=0.3, heading_start=-1.0, heading_end=2.0, t_turn=1.0, turn_duration=2.5
    ),
]
TIMES = np.linspace(0.0, 20.0, 41) + 0.0123  # off-grid, includes LineWithHeading ramps


@pytest.mark.parametrize("ref", REFERENCES, ids=repr)
def test_derivatives_match_central_differences(ref: Reference) -> None:
    h = 1e-5
    for t in TIMES:
        p, v, a = ref(float(t))
        pp, vp, _ = ref(float(t) + h)
        pm, vm, _ = ref(float(t) - h)
        np.testing.assert_allclose(v, (np.array(pp) - pm) / (2 * h), atol=1e-7, rtol=1e-6)
        np.testing.assert_allclose(a, (np.array(vp) - vm) / (2 * h), atol=1e-7, rtol=1e-6)
        assert all(isinstance(x, float) for x in (*p, *v, *a))


def test_circle_is_the_paper_reference() -> None:
    c = Circle()
    for t in (0.0, 1.0, 7.3):
        p, v, a = c(t)
        assert p == pytest.approx((0.5 * math.cos(0.4 * t), 0.5 * math.sin(0.4 * t), 0.0))
        assert v == pytest.approx((-0.2 * math.sin(0.4 * t), 0.2 * math.cos(0.4 * t), 0.0))
        assert a == pytest.approx((-0.08 * math.cos(0.4 * t), -0.08 * math.sin(0.4 * t), 0.0))


def test_figure_eight_shape_and_continuous_tangent_heading() -> None:
    ref = FigureEight(a=0.5, omega=0.4, heading="tangent")
    ts = np.linspace(0.0, 2 * 2 * math.pi / 0.4, 20001)
    pos, vel, _ = sample_reference(ref, ts)
    # lemniscate of Gerono (b = a): implicit equation x^4 = a^2 (x^2 - y^2)
    x, y = pos[:, 0], pos[:, 1]
    np.testing.assert_allclose(x**4, 0.25 * (x**2 - y**2), atol=1e-12)
    th = pos[:, 2]
    # heading points along the velocity ...
    np.testing.assert_allclose(np.cos(th) * vel[:, 1] - np.sin(th) * vel[:, 0], 0.0, atol=1e-12)
    assert np.all(np.cos(th) * vel[:, 0] + np.sin(th) * vel[:, 1] > 0.0)
    # ... is continuous (no 2 pi jumps) and periodic
    assert np.abs(np.diff(th)).max() < 0.01
    assert th[0] == pytest.approx(th[-1], abs=1e-9)
    assert th[0] == pytest.approx(math.pi / 4)


def test_line_with_heading_is_c2_and_reaches_end_heading() -> None:
    ref = LineWithHeading(speed=0.2, heading_start=0.1, heading_end=1.1, t_turn=2.0, turn_duration=4.0)
    assert ref(0.0)[0] == pytest.approx((0.0, 0.0, 0.1))
    assert ref(10.0)[0] == pytest.approx((2.0, 0.0, 1.1))
    # second derivative continuous at the ramp ends (quintic smoothstep)
    for tk in (2.0, 6.0):
        assert ref(tk - 1e-9)[2][2] == pytest.approx(ref(tk + 1e-9)[2][2], abs=1e-6)
    # mid-ramp rate: S'(1/2) = 30/16
    assert ref(4.0)[1][2] == pytest.approx(1.0 * (30.0 / 16.0) / 4.0)
    assert smootherstep(-1.0) == (0.0, 0.0, 0.0) and smootherstep(2.0) == (1.0, 0.0, 0.0)
    with pytest.raises(ValueError):
        LineWithHeading(turn_duration=0.0)


def test_sample_reference_shapes() -> None:
    p, v, a = sample_reference(Circle(), np.linspace(0, 1, 11))
    assert p.shape == v.shape == a.shape == (11, 3)
    assert isinstance(Circle(), Reference)


@pytest.mark.parametrize(
    "ref", [r for r in REFERENCES if isinstance(r, FigureEight) and r.heading == "tangent"], ids=repr
)
def test_tangent_heading_has_no_branch_jumps(ref: FigureEight) -> None:
    period = 2 * math.pi / abs(ref.omega)
    pos, vel, _ = sample_reference(ref, np.linspace(0.0, period, 50001))
    th = pos[:, 2] - ref.heading0
    assert np.abs(np.diff(th)).max() < 0.01
    np.testing.assert_allclose(np.cos(th) * vel[:, 1] - np.sin(th) * vel[:, 0], 0.0, atol=1e-12)
    assert np.all(np.cos(th) * vel[:, 0] + np.sin(th) * vel[:, 1] > 0.0)
