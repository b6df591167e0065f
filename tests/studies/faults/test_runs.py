"""omrctl.studies.faults.runs: a run's figures of merit and its verdict, on traces made by
hand (the runs with faults are in test_hooks.py), and the frozen-adaptation wrapper."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import omrctl
from omrctl.studies.faults import FreezeAbove, Trace, identical, recovered, run, summarise, verdict
from omrctl.studies.faults.hooks import Fault

DT = 0.01
T = np.arange(0, 2001) * DT  # 20 s at 100 Hz, the fault at t_f = 10 s


def _trace(e1: Any, *, u: float = 1.0, t_f: float = 10.0, completed: bool = True) -> Trace:
    n = T.size
    e = np.zeros((n, 3))
    e[:, 0] = e1
    switch = np.zeros(n)
    switch[T >= t_f] = 0.25
    saturated = np.zeros(n, dtype=np.bool_)
    saturated[(T >= t_f) & (T < t_f + 0.5)] = True  # a quarter of the first 2 s after t_f
    return Trace("x", "a fault", T, e, np.full((n, 3), 0.1), np.full((n, 3), u), np.full((n, 3), u), switch,
                 np.ones(n), saturated, np.zeros((n, 2)), 0.0, completed, Fault(t_f=t_f))  # fmt: skip


NOMINAL = _trace(0.01)


def test_the_figures_of_merit_of_a_run_that_leaves_the_funnel_and_comes_back() -> None:
    """|e_1| = 0.3 (3 ρ) on [10, 11) s, 0.05 (2.5x the nominal band of 0.02) until 12 s, then 0.01."""
    e1 = np.where((T >= 10.0) & (T < 11.0 - 1e-9), 0.3, np.where((T >= 11.0 - 1e-9) & (T < 12.0 - 1e-9), 0.05, 0.01))
    s = summarise(_trace(e1), NOMINAL, u_max=12.0, tail=2.0)
    assert (s["name"], s["title"], s["finite"], s["u_ok"]) == ("x", "a fault", True, True)
    assert s["peak_ratio"] == pytest.approx(3.0) and s["peak_e"] == pytest.approx(0.3)
    assert s["time_outside"] == pytest.approx(1.0)  # 100 samples of 10 ms
    assert s["reenter"] == pytest.approx(1.0)  # back inside for good 1 s after t_f
    assert s["band"] == pytest.approx(0.02)
    assert s["recover"] == pytest.approx(2.0)  # within 2x the nominal error from t = 12 s on
    assert s["sat_share"] == pytest.approx(0.25)
    assert s["peak_u"] == 1.0 and s["peak_switch"] == 0.25
    assert s["tail_e"] == pytest.approx(0.01) and s["nominal_tail_e"] == pytest.approx(0.01)
    assert summarise(_trace(e1, u=13.0), NOMINAL, u_max=12.0)["u_ok"] is False


def test_a_run_is_recovered_when_inside_for_the_whole_tail_within_1_5x_the_nominal_error() -> None:
    back = _trace(np.where((T >= 10.0) & (T < 11.0), 0.3, 0.01))
    assert recovered(back, summarise(back, NOMINAL, 12.0, tail=2.0), tail=2.0)
    late = _trace(np.where(T >= 10.0, np.where(T < 19.5, 0.3, 0.01), 0.01))  # outside until 0.5 s before the end
    assert not recovered(late, summarise(late, NOMINAL, 12.0, tail=2.0), tail=2.0)
    assert recovered(late, summarise(late, NOMINAL, 12.0, tail=0.4), tail=0.4)
    off = _trace(np.where(T >= 10.0, 0.016, 0.01))  # inside, but 1.6x the nominal tail error
    assert not recovered(off, summarise(off, NOMINAL, 12.0, tail=2.0), tail=2.0)
    broken = _trace(np.where(T >= 10.0, 0.3, 0.01), completed=False)
    assert not recovered(broken, summarise(broken, NOMINAL, 12.0, tail=2.0), tail=2.0)


def test_identical_compares_every_signal_bit_for_bit_with_nans_equal() -> None:
    a, b = _trace(0.01), _trace(0.01)
    a.e[-1], b.e[-1] = np.nan, np.nan
    assert identical(a, b)
    b.theta_norm[5, 1] = np.nextafter(0.0, 1.0)
    assert not identical(a, b)
    c = _trace(0.01)
    c.saturated[0] = True
    assert not identical(_trace(0.01), c)


def _s(**kw: Any) -> dict[str, Any]:
    base = {"finite": True, "time_outside": 0.0, "reenter": 0.0, "duration_after": 20.0, "tail": 5.0,
            "snapshot_rejected": None, "rejected": 0, "intact": True}  # fmt: skip
    return base | kw


def test_the_verdict_of_a_run() -> None:
    assert verdict(_s()) == "funnel held"
    assert verdict(_s(time_outside=0.5, reenter=1.234)) == "recovered within 1.23 s"
    assert verdict(_s(time_outside=0.5, reenter=15.5)) == "**not recovered**"  # outside within the tail
    assert verdict(_s(finite=False)) == "**not finite**"
    assert verdict(_s(rejected=1)) == "clear error, state intact; funnel held"
    assert verdict(_s(rejected=1, intact=False)) == "**error changed the state**; funnel held"
    assert verdict(_s(snapshot_rejected="bad `checksum`", rejected=1)) == (
        "snapshot rejected, cold start; clear error, state intact; funnel held"
    )


def test_freeze_above_a_ratio_never_reached_is_the_free_run() -> None:
    """Below the threshold the wrapper only passes through: the run is the free one bit for
    bit, and the wrapper shows the inner controller's parameters and state."""
    params = omrctl.Params.recommended(1)
    free = run(None, duration=1.0, params=params)
    never = run(None, duration=1.0, params=params, freeze_above=10.0)
    assert identical(never, free) and free.completed
    assert free.theta_norm[1000, 1] > free.theta_norm[0, 1] + 0.1  # the free run adapts
    wrapped = FreezeAbove(omrctl.Controller(params), threshold=0.5)
    assert wrapped.params == params and wrapped.snapshot() == omrctl.Controller(params).snapshot()


def test_freeze_above_zero_keeps_the_estimates_and_nothing_else() -> None:
    """Above the threshold on every step, the estimates stay where they started while the
    rest of the state (the model ŝ, the clock, the step count) moves on: the freeze acts,
    and only on ϑ̂."""
    params = omrctl.Params.recommended(1)
    start = omrctl.Controller(params).snapshot().to_dict()
    frozen = FreezeAbove(omrctl.Controller(params), threshold=0.0)
    free = omrctl.Controller(params)
    xi_d = np.array([0.01, 0.0, 0.0])  # small enough that the adaptation is not held by saturation
    for k in range(200):
        t = k * 1e-3
        for c in (frozen, free):
            c.step(t, np.zeros(3), np.zeros(3), xi_d, np.zeros(3), np.zeros(3))
    f, g = frozen.snapshot().to_dict(), free.snapshot().to_dict()
    for key in ("theta_a_hat", "theta_b_hat"):
        assert np.array_equal(f[key], start[key])
        assert not np.array_equal(g[key], start[key])  # the free controller adapted
    assert f["steps"] == g["steps"] == 200 and f["t_prev"] == g["t_prev"]
    assert not np.array_equal(f["s_hat"], start["s_hat"])
