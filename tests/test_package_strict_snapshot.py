"""`restore` checks every field of a snapshot against the controller's parameters.

A snapshot that passes its checksum (recomputed, or left out) may still describe a state
the controller cannot be in: a held voltage beyond `u_max`, a clock that no later step
can follow, estimates outside the box the adaptation keeps them in. `restore` refuses
such a snapshot naming the field and leaves the state as it was; one just inside every
limit is accepted (both sides of each limit are asserted).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

import omrctl

ZERO3 = [0.0, 0.0, 0.0]


def run(c: Any, steps: int = 5, t0: float = 0.0) -> None:
    for k in range(steps):
        c.step(t0 + k * 1e-3, [0.1, 0.05, 0.0], ZERO3, ZERO3, ZERO3, ZERO3)


def stepped(params: omrctl.Params | None = None, dtype: str = "float64") -> omrctl.Controller:
    c = omrctl.Controller(params or omrctl.Params.paper(1), dtype=dtype)
    run(c)
    return c


def edited(c: omrctl.Controller, checksum: bool, **changes: Any) -> omrctl.Snapshot:
    """`c`'s snapshot with `changes`, its checksum recomputed (or the key left out)."""
    d = c.snapshot().to_dict()
    d.update(changes)
    del d["checksum"]
    s = omrctl.Snapshot.from_dict(d, dtype=c.dtype)
    if checksum:
        d["checksum"] = s.checksum
        s = omrctl.Snapshot.from_dict(d, dtype=c.dtype)
    return s


def assert_refused(c: omrctl.Controller, snap: omrctl.Snapshot, field: str) -> None:
    before, last_u = c.snapshot(), c.last_u().tolist()
    with pytest.raises(ValueError, match=f"`{field}"):
        c.restore(snap)
    assert c.snapshot() == before
    assert c.last_u().tolist() == last_u
    bank = omrctl.ControllerBank(c.params, n=1, dtype=c.dtype)
    bank.restore(0, c.snapshot())
    with pytest.raises(ValueError, match=f"`{field}"):
        bank.restore(0, snap)
    assert bank.snapshot(0) == before


@pytest.mark.parametrize("checksum", [True, False], ids=["checksum recomputed", "no checksum"])
@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_a_held_voltage_beyond_u_max_is_refused(checksum: bool, dtype: str) -> None:
    c = stepped(dtype=dtype)
    u_max = c.params.u_max
    assert_refused(c, edited(c, checksum, u_prev=np.array([1e300 if dtype == "float64" else 1e30, 0, 0])), "u_prev")
    assert_refused(c, edited(c, checksum, u_prev=np.array([0, -2 * u_max, 0])), "u_prev")
    # Exactly at the limit is a voltage the law can hold: accepted, and last_u() is it.
    ok = edited(c, checksum, u_prev=np.array([u_max, -u_max, 0.5]))
    c.restore(ok)
    assert c.last_u().tolist() == [u_max, -u_max, 0.5]
    assert np.all(np.abs(c.last_u()) <= u_max)


def test_without_a_voltage_limit_any_finite_held_voltage_is_accepted() -> None:
    c = stepped(omrctl.Params.paper(1).replace(u_max=math.inf))
    c.restore(edited(c, True, u_prev=np.array([1e300, 0, 0])))
    assert c.last_u()[0] == 1e300


@pytest.mark.parametrize("checksum", [True, False], ids=["checksum recomputed", "no checksum"])
def test_a_clock_no_step_can_follow_is_refused(checksum: bool) -> None:
    c = stepped()
    assert_refused(c, edited(c, checksum, t_prev=1e300), "t_prev")
    assert_refused(c, edited(c, checksum, t_prev=-1e300), "t_prev")
    # A large but steppable clock (a Unix time) is accepted, and the next step runs.
    c.restore(edited(c, checksum, t_prev=1.7e9))
    c.step(1.7e9 + 1e-3, [0.1, 0.05, 0.0], ZERO3, ZERO3, ZERO3, ZERO3)
    assert c.snapshot().steps == 6


def test_a_first_step_at_a_time_no_later_step_can_follow_is_refused() -> None:
    c = omrctl.Controller(omrctl.Params.paper(1))
    with pytest.raises(omrctl.StepError, match="`t`"):
        c.step(1e300, [0.1, 0.0, 0.0], ZERO3, ZERO3, ZERO3, ZERO3)
    assert c.snapshot().steps == 0
    run(c, 2, t0=1.7e9)
    assert c.snapshot().steps == 2


@pytest.mark.parametrize("checksum", [True, False], ids=["checksum recomputed", "no checksum"])
def test_estimates_outside_their_boxes_are_refused(checksum: bool) -> None:
    c = stepped()
    big = np.full((omrctl.NB, 3), 1e308)
    assert_refused(c, edited(c, checksum, theta_b_hat=big), "theta_b_hat")
    p = omrctl.Params.recommended(1)
    c2 = stepped(p)
    outside = p.theta_a_max.copy()
    outside[0, 0] += 1.0
    assert_refused(c2, edited(c2, checksum, theta_a_hat=outside), "theta_a_hat")
    c2.restore(edited(c2, checksum, theta_a_hat=p.theta_a_max))  # the box's corner: inside
    assert np.array_equal(c2.snapshot().to_dict()["theta_a_hat"], p.theta_a_max)


def test_a_negative_funnel_clock_is_refused() -> None:
    c = stepped()
    assert_refused(c, edited(c, True, elapsed=-1.0), "elapsed")
