"""The Python bindings (omrctl._omrctl): parameters, one controller, snapshots, the bank.

Needs the compiled module: `pip install .` or `maturin develop --release`.
"""

from __future__ import annotations

import copy
import math
import pickle
import re
import sys
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import omrctl

VECTOR_OUTPUTS = tuple(n for n, kind, _ in omrctl.Output.schema() if kind == "vec3")
SCALAR_OUTPUTS = tuple(n for n, kind, _ in omrctl.Output.schema() if kind == "scalar")
FLAG_OUTPUTS = tuple(n for n, kind, _ in omrctl.Output.schema() if kind == "flag")
INPUTS = ("xi", "xi_dot", "xi_d", "xi_d_dot", "xi_d_ddot")


def reference(t: float) -> tuple[list[float], list[float], list[float]]:
    """A smooth reference (circle of radius 0.5 with a turning heading) and derivatives."""
    w = 0.4
    xi_d = [0.5 * math.cos(w * t), 0.5 * math.sin(w * t), 0.1 * t]
    xi_d_dot = [-0.5 * w * math.sin(w * t), 0.5 * w * math.cos(w * t), 0.1]
    xi_d_ddot = [-0.5 * w * w * math.cos(w * t), -0.5 * w * w * math.sin(w * t), 0.0]
    return xi_d, xi_d_dot, xi_d_ddot


def measurement(t: float) -> tuple[list[float], list[float]]:
    """A 'measured' pose converging onto the reference (open loop, deterministic)."""
    xi_d, xi_d_dot, _ = reference(t)
    k = math.exp(-t)
    xi = [xi_d[0] + 0.1 * k, xi_d[1] - 0.08 * k, xi_d[2] + 0.05 * k]
    xi_dot = [xi_d_dot[0] - 0.1 * k, xi_d_dot[1] + 0.08 * k, xi_d_dot[2] - 0.05 * k]
    return xi, xi_dot


def inputs(t: float) -> tuple[float, list[float], list[float], list[float], list[float], list[float]]:
    xi, xi_dot = measurement(t)
    xi_d, xi_d_dot, xi_d_ddot = reference(t)
    return t, xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot


def run(ctrl: omrctl.Controller, n: int, t0: float = 0.0, dt: float = 1e-3) -> list[omrctl.Output]:
    return [ctrl.step(*inputs(t0 + k * dt)) for k in range(n)]


def bits(x: Any) -> bytes:
    """Exact bit pattern (so -0.0 != 0.0 and NaN == NaN of the same payload)."""
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64)).tobytes()


def assert_outputs_identical(a: omrctl.Output, b: omrctl.Output) -> None:
    for f in VECTOR_OUTPUTS + SCALAR_OUTPUTS:
        assert bits(getattr(a, f)) == bits(getattr(b, f)), f
    for f in FLAG_OUTPUTS:
        assert getattr(a, f) is getattr(b, f), f


def splitmix64(seed: int):
    """The core's SplitMix64 (omrctl_core::rng), to check the estimates' layout."""
    mask = (1 << 64) - 1
    state = seed
    while True:
        state = (state + 0x9E3779B97F4A7C15) & mask
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
        z ^= z >> 31
        yield 0.0 + 0.2 * ((z >> 11) * (1.0 / (1 << 53)))


# --- Params -------------------------------------------------------------------------


def test_paper_case_1_values() -> None:
    p = omrctl.Params.paper(case=1)
    scalars = dict(
        lambda_s=1.0,
        k_s=1.0,
        gamma_1=1.0,
        gamma_2=1.0,
        sigma_1=0.1,
        g_o=0.1,
        b_max=8.0,
        w=0.5,
        beta=1.0,
        l=0.4,
        boundary_layer=0.05,
        u_max=12.0,
        x_max=0.999,
    )
    for name, value in scalars.items():
        got = getattr(p, name)
        assert isinstance(got, float) and got == value, name
    np.testing.assert_array_equal(p.rho_0, [0.5] * 3)
    np.testing.assert_array_equal(p.rho_inf, [0.05] * 3)
    np.testing.assert_array_equal(p.alpha_0, [0.5] * 3)
    assert p.realisation == "implicit"
    assert p.prescribed_performance is True and p.smooth_switch is True
    np.testing.assert_array_equal(p.fls_position_centres, [-0.6, -0.3, 0.0, 0.3, 0.6])
    np.testing.assert_array_equal(p.fls_position_widths, [0.45] * 5)
    np.testing.assert_array_equal(p.fls_velocity_centres, [-0.5, 0.0, 0.5])
    np.testing.assert_array_equal(p.fls_velocity_widths, [0.75] * 3)
    assert p.theta_a_hat_0.shape == (6, 3) and p.theta_b_hat_0.shape == (omrctl.NB, 3) == (45, 3)
    assert p.theta_a_hat_0.dtype == np.float64


def test_paper_case_2_differs_only_in_the_funnel() -> None:
    p1, p2 = omrctl.Params.paper(1), omrctl.Params.paper(case=2)
    np.testing.assert_array_equal(p2.rho_inf, [0.02] * 3)
    np.testing.assert_array_equal(p2.alpha_0, [1.0] * 3)
    assert p2.replace(rho_inf=p1.rho_inf, alpha_0=p1.alpha_0) == p1
    with pytest.raises(ValueError, match="case"):
        omrctl.Params.paper(3)


def test_initial_estimates_follow_the_core_rng_in_column_major_order() -> None:
    """theta_a_hat_0 is drawn column by column, then theta_b_hat_0: element (i, j) of the
    Rust matrix must be [i, j] of the numpy array."""
    for seed in (omrctl.PAPER_SEED, 7):
        p = omrctl.Params.paper(1, seed=seed)
        g = splitmix64(seed)
        a = np.empty((6, 3))
        b = np.empty((45, 3))
        for m in (a, b):
            for j in range(3):
                for i in range(m.shape[0]):
                    m[i, j] = next(g)
        np.testing.assert_array_equal(p.theta_a_hat_0, a)
        np.testing.assert_array_equal(p.theta_b_hat_0, b)
    assert omrctl.Params.paper(1, seed=omrctl.PAPER_SEED) == omrctl.Params.paper(1)
    assert omrctl.Params.paper(1, seed=1) != omrctl.Params.paper(1)


def test_replace_copies_broadcasts_and_checks_shapes() -> None:
    p = omrctl.Params.paper(1)
    q = p.replace(k_s=2.0, rho_inf=[0.05, 0.04, 0.03], alpha_0=0.7, realisation="forward_euler")
    assert q.k_s == 2.0 and p.k_s == 1.0
    np.testing.assert_array_equal(q.rho_inf, [0.05, 0.04, 0.03])
    np.testing.assert_array_equal(q.alpha_0, [0.7] * 3)
    assert q.realisation == "forward_euler"
    theta = np.arange(18.0).reshape(6, 3) / 100
    np.testing.assert_array_equal(p.replace(theta_a_hat_0=theta).theta_a_hat_0, theta)
    # A returned array is a copy: writing to it does not change the parameters.
    arr = p.rho_0
    arr[:] = 9.0
    np.testing.assert_array_equal(p.rho_0, [0.5] * 3)

    with pytest.raises(ValueError, match="rho_inf"):
        p.replace(rho_inf=[0.05, 0.05])
    with pytest.raises(ValueError, match="theta_b_hat_0"):
        p.replace(theta_b_hat_0=np.zeros((44, 3)))
    with pytest.raises(ValueError, match="realisation"):
        p.replace(realisation="rk4")
    with pytest.raises(TypeError, match="k_x"):
        p.replace(k_x=1.0)
    with pytest.raises(TypeError, match="k_s"):
        p.replace(k_s="big")
    with pytest.raises(TypeError, match="smooth_switch"):
        p.replace(smooth_switch=1)
    ablation = p.replace(prescribed_performance=False, smooth_switch=False)
    assert ablation.prescribed_performance is False and ablation.smooth_switch is False
    assert "smooth_switch=False" in repr(ablation)


def test_params_dict_and_pickle_round_trip() -> None:
    p = omrctl.Params.paper(2, seed=11).replace(k_s=1.5, u_max=math.inf)
    d = p.to_dict()
    assert list(d) == list(omrctl.Params.FIELDS) == [name for name, _, _ in omrctl.Params.schema()]
    assert {"lambda_s", "k_s", "gamma_1", "theta_a_prior", "leak", "dt_max", "theta_b_hat_0"} <= set(d)
    assert omrctl.Params.from_dict(d) == p
    assert pickle.loads(pickle.dumps(p)) == p
    assert copy.deepcopy(p) == p
    del d["beta"]
    with pytest.raises(ValueError, match="beta"):
        omrctl.Params.from_dict(d)
    assert "k_s=1.5" in repr(p) and "u_max=inf" in repr(p)


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        (dict(beta=0.4), "beta"),
        (dict(beta=0.5), "beta"),
        (dict(rho_inf=[0.05, 0.5, 0.05]), "rho_inf[1]"),
        (dict(rho_inf=[0.05, 0.05, 0.6]), "rho_inf[2]"),
        (dict(k_s=math.nan), "k_s"),
        (dict(lambda_s=math.inf), "lambda_s"),
        (dict(gamma_1=0.0), "gamma_1"),
        (dict(sigma_1=-0.1), "sigma_1"),
        (dict(rho_0=[0.5, math.nan, 0.5]), "rho_0[1]"),
        (dict(alpha_0=-1.0), "alpha_0[0]"),
        (dict(x_max=1.0), "x_max"),
        (dict(u_max=0.0), "u_max"),
        (dict(b_max=math.nan), "b_max"),
        (dict(theta_b_hat_0=np.full((45, 3), math.inf)), "theta_b_hat_0"),
        (dict(fls_position_widths=0.0), "fls_position_widths"),
    ],
)
@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_bad_params_raise_value_error_naming_the_field(changes: dict[str, Any], field: str, dtype: str) -> None:
    p = omrctl.Params.paper(1).replace(**changes)
    with pytest.raises(ValueError, match=re.escape(f"invalid parameter `{field}`")) as info:
        omrctl.Controller(p, dtype=dtype)
    assert isinstance(info.value, omrctl.ParamError)
    with pytest.raises(omrctl.ParamError, match=re.escape(f"`{field}`")):
        p.validate()


def test_ablation_switches_reach_the_core() -> None:
    p = omrctl.Params.paper(1)
    assert run(omrctl.Controller(p), 3)[-1].switch < 1.0
    assert run(omrctl.Controller(p.replace(smooth_switch=False)), 3)[-1].switch == 1.0
    plain = run(omrctl.Controller(p.replace(prescribed_performance=False)), 3)[-1]
    np.testing.assert_array_equal(plain.eps, plain.e)  # no error transformation
    shipped = run(omrctl.Controller(p), 3)[-1]
    assert not np.array_equal(shipped.eps, shipped.e)


def test_infinite_gains_are_valid_where_documented() -> None:
    p = omrctl.Params.paper(1).replace(b_max=math.inf, u_max=math.inf)
    p.validate()
    omrctl.Controller(p)


# --- One controller -----------------------------------------------------------------


def test_step_output_fields_shapes_and_types() -> None:
    ctrl = omrctl.Controller(omrctl.Params.paper(1))
    assert ctrl.dtype == "float64"
    out = run(ctrl, 3)[-1]
    for f in VECTOR_OUTPUTS:
        v = getattr(out, f)
        assert isinstance(v, np.ndarray) and v.shape == (3,) and v.dtype == np.float64, f
        assert np.all(np.isfinite(v)), f
    for f in SCALAR_OUTPUTS:
        assert isinstance(getattr(out, f), float), f
    for f in FLAG_OUTPUTS:
        assert isinstance(getattr(out, f), bool), f
    assert out.dt == pytest.approx(1e-3)
    assert np.all(np.abs(out.u) <= 12.0)
    d = out.to_dict()
    assert list(d) == [n for n, _, _ in omrctl.Output.schema()]
    assert {"u", "switch", "rho", "eta_hat", "gain_capped"} <= set(d)
    np.testing.assert_array_equal(d["u"], out.u)
    r = repr(out)
    assert r.startswith("Output(u=[") and "switch=" in r and "funnel_violated=" in r
    # e and rho are what the paper defines: e = xi - xi_d, rho(0) = rho_0.
    _, xi, _, xi_d, _, _ = inputs(0.0)
    first = omrctl.Controller(omrctl.Params.paper(1)).step(*inputs(0.0))
    np.testing.assert_allclose(first.e, np.subtract(xi, xi_d), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(first.rho, [0.5] * 3)
    assert first.dt == 0.0


def test_inputs_of_any_sequence_type_and_float_dtype_give_the_same_step() -> None:
    vals = [[0.25, -0.5, 0.125], [0.0, 0.5, -0.25], [0.5, 0.0, 0.0], [0.0, 0.25, 0.0], [-0.125, 0.0, 0.0]]
    kinds = [
        lambda v: v,
        tuple,
        np.array,
        lambda v: np.array(v, dtype=np.float32),
        lambda v: np.array(v, dtype=np.float16),
        lambda v: np.array(v)[::-1][::-1],  # non-contiguous view chain
        lambda v: np.array([v[0], 0, v[1], 0, v[2]])[::2],  # strided
        lambda v: [np.float32(x) for x in v],
    ]
    outs = []
    for make in kinds:
        ctrl = omrctl.Controller(omrctl.Params.paper(1))
        outs.append(ctrl.step(0.0, *[make(v) for v in vals]))
    for o in outs[1:]:
        assert_outputs_identical(outs[0], o)
    # Integers are accepted as reals too.
    ctrl = omrctl.Controller(omrctl.Params.paper(1))
    ctrl.step(0, [0, 0, 0], (0, 0, 0), np.array([1, 0, 0]), [0, 0, 0], [0, 0, 0])


@pytest.mark.parametrize("which", range(5))
@pytest.mark.parametrize("component", range(3))
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_input_is_rejected_by_name(which: int, component: int, bad: float) -> None:
    ctrl = omrctl.Controller(omrctl.Params.paper(1))
    run(ctrl, 2)
    args = list(inputs(0.002))
    vec = list(args[1 + which])
    vec[component] = bad
    args[1 + which] = vec
    name = f"{INPUTS[which]}[{component}]"
    with pytest.raises(omrctl.StepError, match=rf"input `{re.escape(name)}` is not finite"):
        ctrl.step(*args)


def test_step_error_is_a_value_error_and_names_t_and_lengths() -> None:
    assert issubclass(omrctl.StepError, ValueError)
    ctrl = omrctl.Controller(omrctl.Params.paper(1))
    run(ctrl, 2)
    t, *vecs = inputs(0.002)
    with pytest.raises(omrctl.StepError, match="input `t` is not finite"):
        ctrl.step(math.nan, *vecs)
    with pytest.raises(omrctl.StepError, match="input `t` must increase"):
        ctrl.step(0.001, *vecs)
    with pytest.raises(omrctl.StepError, match="input `t` must increase"):
        ctrl.step(0.0005, *vecs)
    for i, name in enumerate(INPUTS):
        for short in ([0.0, 0.0], (0.0, 0.0, 0.0, 0.0), np.zeros(2), np.zeros(4, np.float32)):
            bad = list(vecs)
            bad[i] = short
            with pytest.raises(omrctl.StepError, match=f"input `{name}` must have length 3"):
                ctrl.step(t, *bad)
        bad = list(vecs)
        bad[i] = np.zeros((3, 1))
        with pytest.raises(omrctl.StepError, match=rf"input `{name}` must have shape \(3,\)"):
            ctrl.step(t, *bad)
        bad[i] = [0.0, "x", 0.0]
        with pytest.raises(TypeError, match=re.escape(f"input `{name}[1]`")):
            ctrl.step(t, *bad)
        bad[i] = 3.0
        with pytest.raises(TypeError, match=f"input `{name}`"):
            ctrl.step(t, *bad)


def bad_calls() -> list[tuple[str, tuple[Any, ...]]]:
    t, xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot = inputs(0.005)
    return [
        ("nan xi_dot", (t, xi, [0.0, 0.0, math.nan], xi_d, xi_d_dot, xi_d_ddot)),
        ("inf xi_d_ddot", (t, xi, xi_dot, xi_d, xi_d_dot, [math.inf, 0.0, 0.0])),
        ("t not increasing", (0.001, xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot)),
        ("nan t", (math.nan, xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot)),
        ("short xi", (t, xi[:2], xi_dot, xi_d, xi_d_dot, xi_d_ddot)),
        ("not a number", (t, xi, xi_dot, xi_d, ["a", 0.0, 0.0], xi_d_ddot)),
        # Finite but so large that the core's computed quantities overflow.
        ("overflow", (t, [1e300, -1e300, 1e300], [1e300, 1e300, -1e300], xi_d, xi_d_dot, [1e308, 1e308, 1e308])),
    ]


@pytest.mark.parametrize("dtype", ["float64", "float32"])
@pytest.mark.parametrize("case", range(len(bad_calls())), ids=[c[0] for c in bad_calls()])
def test_rejected_step_leaves_the_state_unchanged(case: int, dtype: str) -> None:
    _, args = bad_calls()[case]
    p = omrctl.Params.paper(1)
    ctrl = omrctl.Controller(p, dtype=dtype)
    twin = omrctl.Controller(p, dtype=dtype)  # never sees the bad input
    run(ctrl, 4)
    run(twin, 4)
    before = ctrl.snapshot()
    with pytest.raises((ValueError, TypeError)):
        ctrl.step(*args)
    after = ctrl.snapshot()
    assert after == before
    assert after.to_dict()["steps"] == 4
    # The next good step is bit for bit that of the controller that never saw it.
    for a, b in zip(run(ctrl, 3, t0=0.004), run(twin, 3, t0=0.004), strict=True):
        assert_outputs_identical(a, b)
    assert ctrl.snapshot() == twin.snapshot()


_real = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.floats(min_value=-2.0, max_value=2.0),
)
_vec = st.lists(_real, min_size=3, max_size=3)


@settings(max_examples=300, deadline=None)
@given(
    dtype=st.sampled_from(["float64", "float32"]),
    t=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(0.0, 1.0)),
    vecs=st.lists(_vec, min_size=5, max_size=5),
)
def test_any_input_gives_an_output_or_a_step_error_and_no_change(dtype: str, t: float, vecs: list[list[float]]) -> None:
    ctrl = omrctl.Controller(omrctl.Params.paper(1), dtype=dtype)
    run(ctrl, 3)
    before = ctrl.snapshot()
    try:
        out = ctrl.step(t, *vecs)
    except omrctl.StepError as e:
        assert ctrl.snapshot() == before
        assert str(e).startswith(("input `", "inputs are finite but too large"))
    else:
        assert ctrl.snapshot().steps == 4
        assert np.all(np.isfinite(out.u)) and np.all(np.abs(out.u) <= 12.0)


def test_reset_returns_to_the_initial_state() -> None:
    p = omrctl.Params.paper(2)
    ctrl = omrctl.Controller(p)
    fresh = omrctl.Controller(p)
    initial = ctrl.snapshot()
    run(ctrl, 10)
    assert ctrl.snapshot() != initial
    ctrl.reset()
    assert ctrl.snapshot() == initial
    assert_outputs_identical(run(ctrl, 5)[-1], run(fresh, 5)[-1])
    # Time may start anew after a reset.
    ctrl.reset()
    ctrl.step(*inputs(0.0))


def test_params_and_dtype_properties() -> None:
    p = omrctl.Params.paper(1, seed=3).replace(k_s=1.25)
    assert omrctl.Controller(p).params == p
    assert omrctl.Controller(p, dtype="float32").params == p
    for spelling in ("float32", "f4", np.float32, np.dtype("float32")):
        assert omrctl.Controller(p, dtype=spelling).dtype == "float32"
    for spelling in ("float64", "f8", np.float64, float):
        assert omrctl.Controller(p, dtype=spelling).dtype == "float64"
    for bad in ("float16", "int32", "nonsense"):
        with pytest.raises(ValueError, match="dtype"):
            omrctl.Controller(p, dtype=bad)
    assert repr(omrctl.Controller(p)) == "Controller(dtype='float64', steps=0)"


# --- Snapshots ----------------------------------------------------------------------


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_snapshot_pickle_round_trip_continues_bit_for_bit(dtype: str) -> None:
    p = omrctl.Params.paper(1)
    ctrl = omrctl.Controller(p, dtype=dtype)
    run(ctrl, 50)
    snap = pickle.loads(pickle.dumps(ctrl.snapshot()))
    assert snap == ctrl.snapshot() and snap.dtype == dtype and snap.steps == 50
    other = omrctl.Controller(p, dtype=dtype)
    other.restore(snap)
    for a, b in zip(run(ctrl, 20, t0=0.05), run(other, 20, t0=0.05), strict=True):
        assert_outputs_identical(a, b)
    # A whole controller pickles too (params, dtype and state).
    clone = pickle.loads(pickle.dumps(ctrl))
    assert clone.dtype == dtype and clone.params == p and clone.snapshot() == ctrl.snapshot()
    assert_outputs_identical(clone.step(*inputs(0.07)), ctrl.step(*inputs(0.07)))


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_snapshot_dict_round_trip(dtype: str) -> None:
    ctrl = omrctl.Controller(omrctl.Params.paper(2), dtype=dtype)
    run(ctrl, 7)
    snap = ctrl.snapshot()
    d = snap.to_dict()
    shapes = {
        "theta_a_hat": (6, 3),
        "theta_b_hat": (45, 3),
        "s_hat": (3,),
        "u_prev": (3,),
        "q_u_a_prev": (3,),
        "elapsed": (),
    }
    assert list(d) == list(shapes) + ["t_prev", "steps", "checksum"]
    for k, shape in shapes.items():
        assert np.shape(d[k]) == shape and np.asarray(d[k]).dtype == np.dtype(dtype), k
    assert d["steps"] == 7 and isinstance(d["steps"], int)
    # The Python clock is float64 whatever the controller's dtype; the funnel clock is the
    # sum of the intervals, in the controller's dtype.
    assert isinstance(d["t_prev"], float) and d["t_prev"] == pytest.approx(0.006)
    assert float(d["elapsed"]) == pytest.approx(0.006, rel=1e-6)
    # Before any adaptation step the estimates are the initial ones, in the same layout.
    fresh = omrctl.Controller(omrctl.Params.paper(2), dtype=dtype).snapshot().to_dict()
    np.testing.assert_array_equal(fresh["theta_b_hat"], omrctl.Params.paper(2).theta_b_hat_0.astype(dtype))
    assert omrctl.Snapshot.from_dict(d) == snap  # dtype inferred from the arrays
    assert d["checksum"] == snap.checksum == snap.astype("float64").checksum or dtype == "float64"
    # A bit flipped in storage is caught by the checksum, even where the value stays finite.
    bad = dict(d)
    arr = np.array(bad["theta_b_hat"])
    bits = np.uint64 if dtype == "float64" else np.uint32
    arr.view(bits)[7, 1] ^= bits(1 << 3)  # numpy 1.x does not cast a Python int here
    bad["theta_b_hat"] = arr
    assert np.isfinite(arr).all()
    with pytest.raises(ValueError, match="checksum"):
        omrctl.Snapshot.from_dict(bad)
    unchecked = {k: v for k, v in bad.items() if k != "checksum"}
    assert omrctl.Snapshot.from_dict(unchecked) != snap  # without it, nothing can tell
    lists = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in d.items()}
    assert omrctl.Snapshot.from_dict(lists, dtype=dtype) == snap


def test_restore_rejects_bad_snapshots_and_keeps_the_state() -> None:
    ctrl = omrctl.Controller(omrctl.Params.paper(1))
    run(ctrl, 5)
    before = ctrl.snapshot()
    d = before.to_dict()
    del d["checksum"]  # validation's own checks; the checksum has its own test

    bad = dict(d, theta_b_hat=d["theta_b_hat"].copy())
    bad["theta_b_hat"][3, 1] = math.nan
    with pytest.raises(ValueError, match=re.escape("snapshot `theta_b_hat[3, 1]` is not finite")):
        ctrl.restore(omrctl.Snapshot.from_dict(bad))
    with pytest.raises(ValueError, match="t_prev"):
        ctrl.restore(omrctl.Snapshot.from_dict(dict(d, t_prev=math.inf)))
    with pytest.raises(ValueError, match=re.escape("`theta_a_hat` must have shape (6, 3), got (3, 6)")):
        omrctl.Snapshot.from_dict(dict(d, theta_a_hat=d["theta_a_hat"].T))
    with pytest.raises(ValueError, match="s_hat"):
        omrctl.Snapshot.from_dict(dict(d, s_hat=np.zeros(4)))
    with pytest.raises(ValueError, match="missing `u_prev`"):
        omrctl.Snapshot.from_dict({k: v for k, v in d.items() if k != "u_prev"})
    with pytest.raises(ValueError, match="unknown key `extra`"):
        omrctl.Snapshot.from_dict(dict(d, extra=1))
    with pytest.raises(ValueError, match="steps"):
        omrctl.Snapshot.from_dict(dict(d, steps=-1))

    # The other dtype is rejected, not silently converted; astype converts explicitly.
    as32 = before.astype("float32")
    with pytest.raises(ValueError, match=r"float32.*float64"):
        ctrl.restore(as32)
    assert ctrl.snapshot() == before
    assert as32.astype("float64").dtype == "float64"
    ctrl32 = omrctl.Controller(omrctl.Params.paper(1), dtype="float32")
    ctrl32.restore(as32)
    assert ctrl32.snapshot() == as32
    # float32 -> float64 is exact.
    assert ctrl32.snapshot().astype("float64").astype("float32") == as32


def test_float32_and_float64_agree_on_a_short_run() -> None:
    p = omrctl.Params.paper(1)
    c64 = omrctl.Controller(p, dtype="float64")
    c32 = omrctl.Controller(p, dtype="float32")
    o64, o32 = run(c64, 300), run(c32, 300)
    assert o32[-1].u.dtype == np.float64 and isinstance(o32[-1].det, float)  # widened
    u64 = np.array([o.u for o in o64])
    u32 = np.array([o.u for o in o32])
    assert not np.array_equal(u64, u32)  # really two different scalar types
    scale = np.max(np.abs(u64))
    assert np.max(np.abs(u64 - u32)) <= 1e-3 * scale
    np.testing.assert_allclose([o.rho for o in o32], [o.rho for o in o64], rtol=1e-6)
    np.testing.assert_allclose([o.e for o in o32], [o.e for o in o64], atol=1e-6)


# --- Bank ---------------------------------------------------------------------------


def bank_inputs(n: int, k: int, dt: float = 1e-3) -> tuple[np.ndarray, ...]:
    """Row i is the single-controller input sequence shifted by 0.1 * i seconds."""
    rows = [inputs(0.1 * i + k * dt) for i in range(n)]
    t = np.array([k * dt] * n)
    return (t, *(np.array([r[j] for r in rows]) for j in range(1, 6)))


def row_inputs(arrays: tuple[np.ndarray, ...], i: int) -> tuple[Any, ...]:
    t, *vecs = arrays
    return (float(t[i]), *(v[i] for v in vecs))


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_bank_rows_equal_individual_controllers_bit_for_bit(dtype: str) -> None:
    params = [omrctl.Params.paper(1 + i % 2, seed=i).replace(k_s=1.0 + 0.25 * i) for i in range(5)]
    bank = omrctl.ControllerBank(params, dtype=dtype)
    singles = [omrctl.Controller(p, dtype=dtype) for p in params]
    assert len(bank) == 5 and bank.dtype == dtype and bank.params == params
    for k in range(30):
        arrays = bank_inputs(5, k)
        out = bank.step(*arrays)
        assert out.ok.tolist() == [True] * 5 and out.error == [None] * 5 and len(out) == 5
        for i, c in enumerate(singles):
            o = c.step(*row_inputs(arrays, i))
            for f in VECTOR_OUTPUTS:
                arr = getattr(out, f)
                assert arr.shape == (5, 3) and arr.dtype == np.float64
                assert bits(arr[i]) == bits(getattr(o, f)), (k, i, f)
            for f in SCALAR_OUTPUTS:
                assert getattr(out, f).shape == (5,)
                assert bits(getattr(out, f)[i]) == bits(getattr(o, f)), (k, i, f)
            for f in FLAG_OUTPUTS:
                assert getattr(out, f).dtype == np.bool_
                assert bool(getattr(out, f)[i]) is getattr(o, f), (k, i, f)
    for i, c in enumerate(singles):
        assert bank.snapshot(i) == c.snapshot()
    assert set(out.to_dict()) == set(VECTOR_OUTPUTS + SCALAR_OUTPUTS + FLAG_OUTPUTS) | {"ok", "error"}


def test_bank_bad_row_is_isolated() -> None:
    p = omrctl.Params.paper(1)
    n = 4
    bank = omrctl.ControllerBank(p, n=n)
    singles = [omrctl.Controller(p) for _ in range(n)]
    for k in range(5):
        arrays = bank_inputs(n, k)
        bank.step(*arrays)
        for i, c in enumerate(singles):
            c.step(*row_inputs(arrays, i))
    before = bank.snapshot(2)

    arrays = bank_inputs(n, 5)
    arrays[2][2, 1] = math.nan  # xi_dot of row 2
    out = bank.step(*arrays)
    assert out.ok.tolist() == [True, True, False, True]
    assert out.error[2] == "input `xi_dot[1]` is not finite"
    assert [e is None for e in out.error] == [True, True, False, True]
    assert np.all(np.isnan(out.u[2])) and np.isnan(out.switch[2]) and not out.saturated[2]
    assert bank.snapshot(2) == before
    for i in (0, 1, 3):
        o = singles[i].step(*row_inputs(arrays, i))
        assert bits(out.u[i]) == bits(o.u)
    assert "failed=1" in repr(out)

    # Row 2 continues as if the bad sample had never come.
    for k in range(6, 9):
        arrays = bank_inputs(n, k)
        out = bank.step(*arrays)
        assert out.ok.all()
        for i, c in enumerate(singles):
            o = c.step(*row_inputs(arrays, i))
            assert bits(out.u[i]) == bits(o.u), (k, i)


def test_bank_per_row_times_and_time_errors() -> None:
    p = omrctl.Params.paper(1)
    bank = omrctl.ControllerBank([p, p, p])
    _, *vecs = bank_inputs(3, 0)
    assert bank.step(0.0, *vecs).ok.all()  # scalar t
    out = bank.step(np.array([0.001, 0.0, 0.002]), *vecs)  # row 1 does not advance
    assert out.ok.tolist() == [True, False, True]
    assert "must increase" in out.error[1]
    assert bank.step([0.002, 0.001, 0.003], *vecs).ok.all()  # a list works too
    d = [bank.snapshot(i).to_dict() for i in range(3)]
    assert [float(x["t_prev"]) for x in d] == [0.002, 0.001, 0.003]


def test_bank_mis_shaped_input_raises_and_steps_nothing() -> None:
    bank = omrctl.ControllerBank(omrctl.Params.paper(1), n=3)
    t, *vecs = bank_inputs(3, 0)
    bank.step(t, *vecs)
    snaps = [bank.snapshot(i) for i in range(3)]
    _, *vecs = bank_inputs(3, 1)
    for which, name in enumerate(INPUTS):
        for bad in (np.zeros((2, 3)), np.zeros((3, 2)), np.zeros(3), np.zeros((3, 3, 1))):
            args = list(vecs)
            args[which] = bad
            with pytest.raises(omrctl.StepError, match=f"input `{name}` must have shape \\(3, 3\\)"):
                bank.step(0.001, *args)
    with pytest.raises(omrctl.StepError, match="input `t`"):
        bank.step(np.array([0.001, 0.002]), *vecs)
    assert [bank.snapshot(i) for i in range(3)] == snaps
    # Lists of lists and other float dtypes are converted.
    out = bank.step(0.001, *[v.astype(np.float32).tolist() for v in vecs])
    assert out.ok.all()


def test_bank_construction_snapshot_restore_reset() -> None:
    p = omrctl.Params.paper(1)
    with pytest.raises(ValueError, match="n is required"):
        omrctl.ControllerBank(p)
    with pytest.raises(ValueError, match="n = 2"):
        omrctl.ControllerBank([p, p, p], n=2)
    with pytest.raises(ValueError, match="at least one"):
        omrctl.ControllerBank([])
    with pytest.raises(ValueError, match=r"params\[1\]: invalid parameter `beta`"):
        omrctl.ControllerBank([p, p.replace(beta=0.4)])
    with pytest.raises(TypeError, match=r"params\[1\]"):
        omrctl.ControllerBank([p, 3])

    with pytest.raises(ValueError, match="invalid parameter `beta`"):
        omrctl.ControllerBank(p.replace(beta=0.4), n=3)
    with pytest.raises(ValueError, match="at least one"):
        omrctl.ControllerBank(p, n=0)

    bank = omrctl.ControllerBank(p, n=3, dtype="float32")
    assert bank.params == [p, p, p]
    assert repr(bank) == "ControllerBank(n=3, dtype='float32')"
    initial = bank.snapshot(0)
    for k in range(4):
        bank.step(*bank_inputs(3, k))
    s1 = bank.snapshot(-2)
    assert s1 == bank.snapshot(1) and s1 != initial and s1.dtype == "float32"
    with pytest.raises(IndexError):
        bank.snapshot(3)
    bank.restore(0, initial)
    assert bank.snapshot(0) == initial
    with pytest.raises(ValueError, match="float64"):
        bank.restore(0, omrctl.Controller(p).snapshot())
    bank.reset(1)
    assert bank.snapshot(1) == initial and bank.snapshot(2) != initial
    bank.reset()
    assert all(bank.snapshot(i) == initial for i in range(3))


def test_bank_releases_the_gil_while_stepping() -> None:
    """While a big bank steps in one thread, Python code keeps running in another.

    No clock is read: the main thread counts its own loop turns until the worker's steps
    are done. Holding the GIL through a step would leave it only the short Python-level
    gaps between the steps (a switch interval of 10 µs each, a few hundred turns); with the
    GIL released it runs through all five steps of 50 000 controllers.
    """
    n = 50_000
    bank = omrctl.ControllerBank(omrctl.Params.paper(1), n=n)
    arrays = bank_inputs(1, 0)
    big = tuple(np.repeat(a[:1], n, axis=0) for a in arrays)
    bank.step(*big)  # warm up
    big = (big[0] + 1e-3, *big[1:])
    started = threading.Event()
    done = threading.Event()

    def work() -> None:
        started.set()
        for k in range(5):
            bank.step(big[0] + k * 1e-3, *big[1:])
        done.set()

    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-5)
    try:
        th = threading.Thread(target=work)
        th.start()
        started.wait()
        turns = 0
        while not done.is_set():
            turns += 1
        th.join()
    finally:
        sys.setswitchinterval(old)
    assert turns > 20_000, turns


# --- Package surface ----------------------------------------------------------------


def test_version_matches_the_workspace() -> None:
    root = Path(__file__).resolve().parents[1]
    text = (root / "Cargo.toml").read_text()
    section = text.split("[workspace.package]", 1)[1]
    version = next(line.split('"')[1] for line in section.splitlines() if line.startswith("version"))
    assert omrctl.__version__ == version


def test_public_names() -> None:
    for name in (
        "Params",
        "Controller",
        "Output",
        "Snapshot",
        "ControllerBank",
        "BankOutput",
        "StepError",
        "ParamError",
        "PAPER_SEED",
        "NB",
        "__version__",
    ):
        assert name in omrctl.__all__ and hasattr(omrctl, name)
    assert omrctl.Controller.__module__ == "omrctl"
    assert omrctl.StepError.__module__ == "omrctl"


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_step_into_is_step_bit_for_bit_and_rejects_like_it(dtype: str) -> None:
    layout = omrctl.Output.layout()
    assert [name for name, _, _ in layout] == [n for n, _, _ in omrctl.Output.schema()]
    assert layout[-1][1] + layout[-1][2] == omrctl.Output.SIZE
    p = omrctl.Params.recommended(2)
    a, b = omrctl.Controller(p, dtype=dtype), omrctl.Controller(p, dtype=dtype)
    buf_in = np.empty((5, 3))
    out = np.empty(omrctl.Output.SIZE)
    for k in range(30):
        t, *vecs = inputs(k * 1e-3)
        ref = a.step(t, *vecs)
        buf_in[:] = vecs
        b.step_into(t, buf_in, out)
        for name, at, n in layout:
            want = np.atleast_1d(np.asarray(getattr(ref, name), dtype=np.float64))
            np.testing.assert_array_equal(out[at : at + n], want, err_msg=name)
    assert a.snapshot() == b.snapshot()
    # A rejected step raises as step() does and touches neither the state nor `out`.
    before, kept = b.snapshot(), out.copy()
    buf_in[1, 2] = math.nan
    with pytest.raises(omrctl.StepError, match=re.escape("`xi_dot[2]`")):
        b.step_into(1.0, buf_in, out)
    with pytest.raises(omrctl.StepError, match="`t`"):
        b.step_into(0.0, buf_in, out)
    assert b.snapshot() == before
    np.testing.assert_array_equal(out, kept)
    with pytest.raises(ValueError, match="shape"):
        b.step_into(1.0, np.zeros((3, 5)), out)
    with pytest.raises(ValueError, match="shape"):
        b.step_into(1.0, np.zeros((5, 3)), np.zeros(4))


def test_bank_step_into_matches_bank_step() -> None:
    n = 5
    params = [omrctl.Params.paper(1, seed=s) for s in range(n)]
    a, b = omrctl.ControllerBank(params), omrctl.ControllerBank(params)
    buf_in = np.empty((n, 5, 3))
    out = np.empty((n, omrctl.Output.SIZE))
    layout = omrctl.Output.layout()
    for k in range(20):
        t, *vecs = inputs(k * 1e-3)
        rows = [np.tile(np.asarray(v, dtype=np.float64), (n, 1)) for v in vecs]
        if k == 10:
            rows[0][3, 1] = math.nan  # row 3 is rejected at step 10
        ref = a.step(t, *rows)
        buf_in[:] = np.stack(rows, axis=1)
        failed = b.step_into(t, buf_in, out)
        assert [i for i, _ in failed] == [i for i in range(n) if not ref.ok[i]]
        assert [m for _, m in failed] == [ref.error[i] for i in range(n) if not ref.ok[i]]
        for name, at, w in layout:
            want = np.asarray(getattr(ref, name), dtype=np.float64).reshape(n, -1)
            got = out[:, at : at + w]
            ok = np.asarray(ref.ok)
            np.testing.assert_array_equal(got[ok], want[ok], err_msg=name)
            assert np.isnan(got[~ok]).all()
    assert all(a.snapshot(i) == b.snapshot(i) for i in range(n))


def test_one_stall_costs_one_sample() -> None:
    """A step more than dt_max after the previous one is rejected with the state (and the
    snapshot) untouched; the next interval is measured from the rejected step's t, so the
    next sample steps again."""
    ctrl = omrctl.Controller(omrctl.Params.paper(1))
    run(ctrl, 5)
    before = ctrl.snapshot()
    t_stall = float(before.to_dict()["t_prev"]) + 2.5  # dt_max is 1 s
    with pytest.raises(omrctl.StepError, match=r"`t` is more than `dt_max`"):
        ctrl.step(*inputs(t_stall))
    assert ctrl.snapshot() == before
    out = ctrl.step(*inputs(t_stall + 1e-3))
    assert out.dt == pytest.approx(1e-3)
    # Restoring a snapshot forgets a pending stall: the interval is from its t_prev again.
    ctrl.restore(before)
    with pytest.raises(omrctl.StepError, match=r"`t` is more than `dt_max`"):
        ctrl.step(*inputs(t_stall + 2e-3))
