"""Metrics on hand-made signals with known answers."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from omrctl.loop.metrics import Metrics, MetricsAccumulator, compute_metrics


def _grid(n: int = 11, t_end: float = 10.0) -> np.ndarray:
    return np.linspace(0.0, t_end, n)  # dt = 1


def test_known_values_on_hand_made_arrays() -> None:
    t = _grid()
    e = np.zeros((11, 3))
    e[:, 0] = 0.1  # constant
    e[:, 1] = np.linspace(0.0, 1.0, 11)  # ramp 0 -> 1
    e[5, 2] = -0.4  # single spike
    rho = np.full((11, 3), 0.5)
    u = np.zeros((11, 3))
    u[:, 0] = 2.0
    u[::2, 1] = 1.0  # 1, 0, 1, 0, ... (10 jumps of size 1)
    u[:, 2] = -3.0
    switch = np.r_[np.ones(4), np.zeros(7)]
    m = compute_metrics(t, e, rho, u, switch)

    assert m.duration == 10.0 and m.n_samples == 11 and m.finite
    assert m.max_ratio == pytest.approx([0.2, 2.0, 0.8])
    assert m.funnel_held is False  # e_2 leaves the funnel at t >= 5
    # tail: t >= 5 -> samples 5..10
    assert m.tail_max_abs_e == pytest.approx([0.1, 1.0, 0.4])
    # trapezoid: constant 0.1 over 10 s; ramp -> 5; triangle spike of height .4, base 2
    assert m.iae == pytest.approx([1.0, 5.0, 0.4])
    assert m.rms == pytest.approx([0.1, math.sqrt(np.mean(np.linspace(0, 1, 11) ** 2)), math.sqrt(0.16 / 11)])
    assert m.max_abs_u == pytest.approx([2.0, 1.0, 3.0])
    # ZOH left sum over samples 0..9: 4 + 9 each second; u_2 = 1 on 5 of them
    assert m.control_energy == pytest.approx(10 * (4.0 + 9.0) + 5 * 1.0)
    assert m.chattering_index == pytest.approx([0.0, 1.0, 0.0])
    # tail window [5, 10]: 5 jumps over 5 s
    assert m.tail_chattering_index == pytest.approx([0.0, 1.0, 0.0])
    # varrho > 0.5 on [0, 4)
    assert m.switch_share == pytest.approx(0.4)


def test_funnel_held_and_strictness() -> None:
    t = _grid()
    rho = np.full((11, 3), 0.5)
    e = np.full((11, 3), 0.49)
    u = np.zeros((11, 3))
    sw = np.ones(11)
    m = compute_metrics(t, e, rho, u, sw)
    assert m.funnel_held and m.max_ratio == pytest.approx([0.98] * 3)
    assert m.switch_share == 1.0
    e[3, 1] = -0.5  # touching the wall is a violation of (14)
    assert not compute_metrics(t, e, rho, u, sw).funnel_held


def test_sinusoid_integrals_on_fine_grid() -> None:
    t = np.linspace(0.0, 2 * math.pi, 20001)
    s = np.sin(t)
    e = np.c_[s, 2 * s, np.zeros_like(t)]
    rho = np.ones((t.size, 3)) * 3
    u = np.c_[s, np.cos(t), np.ones_like(t)]
    m = compute_metrics(t, e, rho, u, np.zeros_like(t))
    assert m.iae == pytest.approx([4.0, 8.0, 0.0], rel=1e-6)
    assert m.rms == pytest.approx([1 / math.sqrt(2), 2 / math.sqrt(2), 0.0], rel=1e-3)
    # |u|^2 = sin^2 + cos^2 + 1 = 2 -> 4 pi
    assert m.control_energy == pytest.approx(4 * math.pi, rel=1e-6)
    # total variation of sin and cos over a period is 4 -> 4 / (2 pi) per second
    assert m.chattering_index == pytest.approx([4 / (2 * math.pi)] * 2 + [0.0], rel=1e-6)
    assert m.switch_share == 0.0


def test_bang_bang_chattering_scale() -> None:
    # +-A at every sample of a 1 kHz loop -> 2 A * 1000 V/s
    t = np.arange(1001) / 1000.0
    A = 2.5
    u = np.c_[A * (-1.0) ** np.arange(1001), np.zeros(1001), np.zeros(1001)]
    z = np.zeros((1001, 3))
    m = compute_metrics(t, z, z + 1, u, np.zeros(1001))
    assert m.chattering_index[0] == pytest.approx(2 * A * 1000.0)


def test_nonfinite_runs_and_json() -> None:
    t = _grid()
    e = np.zeros((11, 3))
    e[7, 0] = np.nan
    m = compute_metrics(t, e, np.ones((11, 3)), np.zeros((11, 3)), np.zeros(11))
    assert not m.finite and not m.funnel_held
    d = m.to_dict()
    assert d["max_ratio"][0] is None and d["max_ratio"][1] == 0.0
    text = json.dumps(d, allow_nan=False)
    assert json.loads(text)["n_samples"] == 11
    assert set(d) == set(Metrics.__dataclass_fields__)
    assert all(type(v) in (bool, int, float, list) or v is None for v in d.values())


def test_input_validation() -> None:
    t = _grid()
    z = np.zeros((11, 3))
    with pytest.raises(ValueError):
        compute_metrics(t, z[:5], z, z, np.zeros(11))
    with pytest.raises(ValueError):
        compute_metrics(t[::-1], z, z, z, np.zeros(11))
    with pytest.raises(ValueError):
        compute_metrics(t, z, z, z, np.zeros(3))


def test_cap_and_late_switch_shares_count_their_intervals() -> None:
    """2 s at 1 ms: the cap flag on for t < 0.5 s, varrho = 1 from t = 1.5 s on: the cap
    share is 0.25 of the run and the late share (after t = 1 s) is 0.5 of [1, 2] s."""
    t = np.arange(2001) * 1e-3
    k = t.size
    acc = MetricsAccumulator(1, t_end=float(t[-1]), tail_window=0.5, period=1e-3, settle_time=1.0)
    z = np.zeros((k, 1, 3))
    q = np.where(t >= 1.5 - 1e-9, 1.0, 0.0)[:, None]
    cap = (t < 0.5 - 1e-9)[:, None]
    for part in (slice(0, 700), slice(700, k)):  # two blocks: the sums carry over
        acc.update(t[part], z[part], z[part] + 1.0, z[part], q[part], dt=1e-3, capped=cap[part])
    s = acc.summary()
    assert s["cap_share"][0] == pytest.approx(0.25, abs=1e-9)
    assert s["late_switch_share"][0] == pytest.approx(0.5, abs=1e-9)
    assert s["switch_share"][0] == pytest.approx(0.25, abs=1e-9)
