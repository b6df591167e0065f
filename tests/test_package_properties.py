"""Property tests (hypothesis) over the public Python API of omrctl.

What is claimed, for every call hypothesis can make up:

* ``Controller.step``: with any t and any five 3-vectors (NaN, ±inf, huge, subnormal,
  -0.0, ordinary), of any sequence type, wrong lengths or shapes, or wrong types, the
  call either returns an ``Output`` whose every field is finite with ``|u| <= u_max``,
  or raises. A wrong *value* (non-finite, mis-shaped, time not increasing, overflow)
  raises ``StepError``, a ``ValueError``; a wrong *type* (a string, None, a nested
  list, a complex number) raises ``TypeError``. Both messages name the input.
* A rejected call leaves no trace: the snapshot is bit for bit what it was, and the
  controller goes on exactly as a twin that was only given the accepted calls.
* ``ControllerBank.step`` is, row by row, N independent controllers: a bad row fails
  alone (``ok`` False, NaN outputs, the core's message) and the good rows are
  bit for bit those of single controllers.
* ``Controller.restore`` accepts exactly the finite snapshots, names the first
  non-finite value otherwise, and a restored controller continues bit for bit.
* ``Params``: an invalid value of any field raises ``ParamError`` (a ``ValueError``)
  naming that field; a wrong type or shape names it too; parameters drawn over wide
  but finite ranges give finite, limited outputs on the nominal closed loop.

The tests at the end pin the edge cases these properties once found in the bindings or
the core; each asserts the behaviour now.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import omrctl
from omrctl.world.plant import Plant
from omrctl.world.references import Circle

INPUTS = ("xi", "xi_dot", "xi_d", "xi_d_dot", "xi_d_ddot")
VECTOR_OUTPUTS = tuple(n for n, kind, _ in omrctl.Output.schema() if kind == "vec3")
SCALAR_OUTPUTS = tuple(n for n, kind, _ in omrctl.Output.schema() if kind == "scalar")
TINY = 5e-324  # the smallest subnormal
SPECIAL = [
    math.nan,
    math.inf,
    -math.inf,
    0.0,
    -0.0,
    TINY,
    -TINY,
    2.2250738585072014e-308,
    1e-310,
    1e300,
    -1e300,
    1.7976931348623157e308,
    -1.7976931348623157e308,
    3.4e38,
    1e39,
]
FAST = settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# Parameter sets the step properties run on: the paper's two cases, the literal
# realisation, no limits at all, and the two ablations (the one without the smooth switch
# divides by det and overflows at the singularity: it must still only raise StepError).
PRESETS = {
    "case1": omrctl.Params.paper(1),
    "case2": omrctl.Params.paper(2),
    "forward_euler": omrctl.Params.paper(1).replace(realisation="forward_euler"),
    "no_limits": omrctl.Params.paper(1).replace(u_max=math.inf, b_max=math.inf),
    "no_switch": omrctl.Params.paper(1).replace(smooth_switch=False),
    "no_funnel": omrctl.Params.paper(2).replace(prescribed_performance=False),
}


# --------------------------------------------------------------------------- helpers


def good_inputs(t: float) -> tuple[float, list[float], list[float], list[float], list[float], list[float]]:
    """A plausible measurement near the circle reference at time t."""
    w = 0.4
    c, s = math.cos(w * t), math.sin(w * t)
    k = math.exp(-min(abs(t), 700.0))  # t may be anything a drawn call made the controller accept
    xi_d = [0.5 * c, 0.5 * s, 0.0]
    xi_d_dot = [-0.2 * s, 0.2 * c, 0.0]
    xi_d_ddot = [-0.08 * c, -0.08 * s, 0.0]
    xi = [xi_d[0] - 0.3 * k, xi_d[1] + 0.1 * k, 0.1 * k]
    xi_dot = [xi_d_dot[0] + 0.3 * k, xi_d_dot[1] - 0.1 * k, -0.1 * k]
    return t, xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot


def next_t(ctrl: Any) -> float:
    snap = ctrl.snapshot()
    return 0.0 if snap.steps == 0 else float(snap.to_dict()["t_prev"]) + 1e-3


def bits(x: Any) -> bytes:
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64)).tobytes()


def assert_same_output(a: Any, b: Any) -> None:
    for f in VECTOR_OUTPUTS + SCALAR_OUTPUTS:
        assert bits(getattr(a, f)) == bits(getattr(b, f)), f
    assert a.saturated is b.saturated and a.funnel_violated is b.funnel_violated


def assert_valid_output(out: Any, u_max: float) -> None:
    for f in VECTOR_OUTPUTS:
        v = getattr(out, f)
        assert v.shape == (3,) and v.dtype == np.float64, f
        assert np.isfinite(v).all(), (f, v)
    for f in SCALAR_OUTPUTS:
        assert math.isfinite(getattr(out, f)), f
    assert float(np.abs(out.u).max()) <= u_max
    assert 0.0 <= out.switch <= 1.0
    assert (out.rho > 0.0).all() and out.dt >= 0.0


# --------------------------------------------------------------------------- strategies

real = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True, width=64),
    st.sampled_from(SPECIAL),
    st.floats(min_value=-2.0, max_value=2.0, allow_subnormal=True),
)


@st.composite
def vec3(draw: Any) -> tuple[Any, bool]:
    """A 3-vector of any real values in any container -> (value, is_wrong_type)."""
    xs = draw(st.lists(real, min_size=3, max_size=3))
    kind = draw(st.sampled_from(["list", "tuple", "f64", "f32", "f64_strided"]))
    if kind == "list":
        return xs, False
    if kind == "tuple":
        return tuple(xs), False
    if kind == "f32":
        with np.errstate(over="ignore"):
            return np.array(xs, dtype=np.float32), False
    if kind == "f64_strided":
        return np.repeat(np.array(xs), 2)[::2], False
    return np.array(xs), False


@st.composite
def bad_shape(draw: Any) -> tuple[Any, bool]:
    n = draw(st.sampled_from([0, 1, 2, 4, 7]))
    xs = draw(st.lists(real, min_size=n, max_size=n))
    kind = draw(st.sampled_from(["list", "tuple", "array", "2d", "0d"]))
    if kind == "list":
        return xs, False
    if kind == "tuple":
        return tuple(xs), False
    if kind == "2d":
        return np.zeros(draw(st.sampled_from([(3, 1), (1, 3), (3, 3)]))), False
    if kind == "0d":
        return np.array(1.0), False
    return np.array(xs, dtype=np.float64), False


bad_type = st.sampled_from(
    [
        None,
        "abc",
        3.0,
        [0.0, "x", 0.0],
        [None, 0.0, 0.0],
        [[0.0], [1.0], [2.0]],
        [1j, 0.0, 0.0],
        (0.0, 0.0, object()),
        np.array(["1", "2", "3"]),
    ]
).map(lambda v: (v, True))

vector = st.one_of(vec3(), vec3(), vec3(), bad_shape(), bad_type)

time_value = st.one_of(
    st.just("next"),  # the next good time: then only the vectors can be wrong
    st.just("next"),
    real,
    st.sampled_from([None, "1.0", 1j]),
)


@st.composite
def call(draw: Any) -> dict[str, Any]:
    """One call: a good step, or one with every argument drawn, or a good step with one
    argument replaced."""
    kind = draw(st.sampled_from(["good", "one_bad", "one_bad", "arbitrary"]))
    if kind == "good":
        return {"kind": "good"}
    if kind == "one_bad":
        which = draw(st.integers(0, 5))
        value = draw(time_value if which == 0 else vector)
        return {"kind": "one_bad", "which": which, "value": value}
    return {"kind": "arbitrary", "t": draw(time_value), "vecs": [draw(vector) for _ in range(5)]}


def materialise(c: dict[str, Any], ctrl: Any) -> tuple[tuple[Any, ...], bool]:
    """The arguments of call ``c`` for ``ctrl``'s state, and whether a type is wrong."""
    t0 = next_t(ctrl)
    args = list(good_inputs(t0))
    wrong_type = False
    if c["kind"] == "one_bad":
        i, v = c["which"], c["value"]
        if i == 0:
            args[0] = t0 if v == "next" else v
            wrong_type = not isinstance(args[0], float)
        else:
            args[i], wrong_type = v
    elif c["kind"] == "arbitrary":
        args[0] = t0 if c["t"] == "next" else c["t"]
        wrong_type = not isinstance(args[0], float)
        for i, (v, wt) in enumerate(c["vecs"]):
            args[1 + i] = v
            wrong_type |= wt
    return tuple(args), wrong_type


# --------------------------------------------------------------------------- Controller.step


@FAST
@given(
    preset=st.sampled_from(sorted(PRESETS)),
    dtype=st.sampled_from(["float64", "float32"]),
    warmup=st.integers(0, 5),
    calls=st.lists(call(), min_size=1, max_size=12),
)
def test_any_call_is_finite_or_raises_and_a_rejection_leaves_no_trace(
    preset: str, dtype: str, warmup: int, calls: list[dict[str, Any]]
) -> None:
    p = PRESETS[preset]
    ctrl = omrctl.Controller(p, dtype=dtype)
    twin = omrctl.Controller(p, dtype=dtype)  # is given only the calls ctrl accepted
    for k in range(warmup):
        assert_same_output(ctrl.step(*good_inputs(k * 1e-3)), twin.step(*good_inputs(k * 1e-3)))
    for c in calls + [{"kind": "good"}]:
        args, wrong_type = materialise(c, ctrl)
        before = ctrl.snapshot()
        try:
            out = ctrl.step(*args)
        except omrctl.StepError as e:
            assert isinstance(e, ValueError)
            assert re.match(r"input `|inputs are finite but too large", str(e)), str(e)
            assert ctrl.snapshot() == before
            if "more than `dt_max`" in str(e):
                # A stall: the one rejection with an effect, on the clock only (the next
                # interval is measured from this t); the twin is given it too.
                with pytest.raises(omrctl.StepError, match=re.escape(str(e))):
                    twin.step(*args)
        except TypeError as e:
            assert wrong_type, f"TypeError for a call of the right types: {e}"
            assert ctrl.snapshot() == before
        else:
            assert_valid_output(out, p.u_max)
            assert_same_output(out, twin.step(*args))
        assert ctrl.snapshot() == twin.snapshot()
    # And the controllers go on identically on good input.
    for _ in range(3):
        args = good_inputs(next_t(ctrl))
        try:
            a = ctrl.step(*args)
        except omrctl.StepError:  # an accepted call may have moved t far ahead, or
            with pytest.raises(omrctl.StepError):  # the ablation may sit at det = 0
                twin.step(*args)
        else:
            assert_same_output(a, twin.step(*args))


@FAST
@given(
    dtype=st.sampled_from(["float64", "float32"]),
    which=st.integers(0, 4),
    component=st.integers(0, 2),
    bad=st.sampled_from([math.nan, math.inf, -math.inf]),
)
def test_a_non_finite_input_is_named_down_to_the_component(dtype: str, which: int, component: int, bad: float) -> None:
    ctrl = omrctl.Controller(omrctl.Params.paper(1), dtype=dtype)
    ctrl.step(*good_inputs(0.0))
    args = list(good_inputs(1e-3))
    v = list(args[1 + which])
    v[component] = bad
    args[1 + which] = v
    with pytest.raises(omrctl.StepError, match=re.escape(f"input `{INPUTS[which]}[{component}]` is not finite")):
        ctrl.step(*args)


@FAST
@given(dtype=st.sampled_from(["float64", "float32"]), x=st.sampled_from([1e39, -1e39, 1e300]))
def test_a_float32_controller_names_an_input_that_overflows_float32(dtype: str, x: float) -> None:
    """Finite in float64, infinite once rounded to float32: the float32 controller
    rejects it by name; the float64 one runs it (or reports an overflow)."""
    ctrl = omrctl.Controller(omrctl.Params.paper(1), dtype=dtype)
    ctrl.step(*good_inputs(0.0))
    t, xi, *rest = good_inputs(1e-3)
    if dtype == "float32":
        with pytest.raises(omrctl.StepError, match=re.escape("input `xi[1]` is not finite")):
            ctrl.step(t, [xi[0], x, xi[2]], *rest)
    else:
        try:
            out = ctrl.step(t, [xi[0], x, xi[2]], *rest)
        except omrctl.StepError as e:
            assert "too large" in str(e)
        else:
            assert_valid_output(out, 12.0)


# --------------------------------------------------------------------------- ControllerBank


row_real = st.one_of(st.floats(-1.0, 1.0), st.sampled_from(SPECIAL))


@FAST
@given(
    dtype=st.sampled_from(["float64", "float32"]),
    data=st.data(),
)
def test_bank_rows_fail_alone_and_equal_single_controllers(dtype: str, data: Any) -> None:
    n = 4
    p = omrctl.Params.paper(1)
    bank = omrctl.ControllerBank(p, n=n, dtype=dtype)
    singles = [omrctl.Controller(p, dtype=dtype) for _ in range(n)]
    for k in range(data.draw(st.integers(1, 4), label="good steps")):
        t, *vecs = good_inputs(k * 1e-3)
        bank.step(t, *(np.tile(v, (n, 1)) for v in vecs))
        for c in singles:
            c.step(t, *vecs)
    for _ in range(data.draw(st.integers(1, 4), label="rounds")):
        t0 = next_t(singles[0])
        t, *good = good_inputs(t0)
        arrays = [np.tile(v, (n, 1)).astype(np.float64) for v in good]
        times = np.full(n, t)
        # Spoil a random subset of cells of the (5, N, 3) input and of the times.
        for _ in range(data.draw(st.integers(0, 6), label="spoiled cells")):
            a = data.draw(st.integers(0, 5), label="array")
            i = data.draw(st.integers(0, n - 1), label="row")
            if a == 5:
                times[i] = data.draw(st.sampled_from([math.nan, math.inf, 0.0, -1.0, t0 + 5.0]))
            else:
                arrays[a][i, data.draw(st.integers(0, 2))] = data.draw(row_real)
        before = [bank.snapshot(i) for i in range(n)]
        out = bank.step(times, *arrays)
        assert len(out) == n and out.u.shape == (n, 3)
        for i, c in enumerate(singles):
            try:
                o = c.step(float(times[i]), *(a[i] for a in arrays))
            except omrctl.StepError as e:
                assert not out.ok[i] and out.error[i] == str(e)
                assert np.isnan(out.u[i]).all() and np.isnan(out.det[i])
                assert bank.snapshot(i) == before[i]
            else:
                assert out.ok[i] and out.error[i] is None
                for f in VECTOR_OUTPUTS + SCALAR_OUTPUTS:
                    assert bits(getattr(out, f)[i]) == bits(getattr(o, f)), f
                assert bool(out.saturated[i]) is o.saturated
                assert float(np.abs(out.u[i]).max()) <= p.u_max
            assert bank.snapshot(i) == c.snapshot()


@FAST
@given(
    which=st.integers(0, 5),
    shape=st.sampled_from([(3, 3), (5, 3), (4,), (4, 2), (4, 3, 1), ()]),
)
def test_bank_mis_shaped_input_raises_step_error_and_steps_nothing(which: int, shape: tuple[int, ...]) -> None:
    n = 4
    bank = omrctl.ControllerBank(omrctl.Params.paper(1), n=n)
    t, *vecs = good_inputs(0.0)
    bank.step(t, *(np.tile(v, (n, 1)) for v in vecs))
    before = [bank.snapshot(i) for i in range(n)]
    t, *vecs = good_inputs(1e-3)
    args: list[Any] = [t] + [np.tile(v, (n, 1)) for v in vecs]
    if which == 0:
        if shape in ((), (4,)):  # a scalar t (every row's) or one t per row is valid
            return
        args[0] = np.full(shape, t)
    else:
        args[which] = np.zeros(shape)
    name = "t" if which == 0 else INPUTS[which - 1]
    with pytest.raises(omrctl.StepError, match=f"input `{name}`"):
        bank.step(*args)
    assert [bank.snapshot(i) for i in range(n)] == before


# --------------------------------------------------------------------------- snapshots


SNAPSHOT_SHAPES = {"theta_a_hat": (6, 3), "theta_b_hat": (45, 3), "s_hat": (3,), "u_prev": (3,), "q_u_a_prev": (3,)}


@FAST
@given(
    dtype=st.sampled_from(["float64", "float32"]),
    key=st.sampled_from(sorted(SNAPSHOT_SHAPES) + ["t_prev", "elapsed"]),
    value=st.sampled_from([math.nan, math.inf, -math.inf, 1e300, TINY, -0.0, 0.25]),
    seed=st.integers(0, 2**32 - 1),
)
def test_restore_takes_exactly_the_finite_snapshots_within_the_limits(
    dtype: str, key: str, value: float, seed: int
) -> None:
    p = omrctl.Params.paper(1)
    src = omrctl.Controller(p, dtype=dtype)
    for k in range(5):
        src.step(*good_inputs(k * 1e-3))
    d = src.snapshot().to_dict()
    del d["checksum"]  # what validation alone accepts; the checksum is tested in test_bindings
    rng = np.random.default_rng(seed)
    if key in SNAPSHOT_SHAPES:
        arr = np.array(d[key], dtype=np.float64)
        idx = tuple(int(rng.integers(0, s)) for s in arr.shape)
        arr[idx] = value
        d[key] = arr.astype(dtype)
        name = f"{key}[{', '.join(map(str, idx))}]"
    else:
        d[key] = value
        name = key
    snap = omrctl.Snapshot.from_dict(d, dtype=dtype)
    target = omrctl.Controller(p, dtype=dtype)
    target.step(*good_inputs(0.0))
    before = target.snapshot()
    finite = all(
        np.isfinite(np.asarray(snap.to_dict()[k], dtype=np.float64)).all()
        for k in list(SNAPSHOT_SHAPES) + ["t_prev", "elapsed"]
    )
    if not finite:
        with pytest.raises(ValueError, match=re.escape(f"snapshot `{name}` is not finite")):
            target.restore(snap)
        assert target.snapshot() == before
        return
    # Finite but beyond a limit of the parameters: a held voltage beyond u_max, a clock no
    # later step can follow (tests/test_package_strict_snapshot.py has the rest).
    if (key == "u_prev" and abs(value) > p.u_max) or (key == "t_prev" and abs(value) > 2.0**52 * p.dt_max):
        with pytest.raises(ValueError, match=re.escape(f"snapshot `{key}`")):
            target.restore(snap)
        assert target.snapshot() == before
        return
    target.restore(snap)
    assert target.snapshot() == snap
    twin = omrctl.Controller(p, dtype=dtype)
    twin.restore(snap)
    t = float(snap.to_dict()["t_prev"])
    for k in range(1, 4):
        args = good_inputs(t + k * 1e-3) if math.isfinite(t + k * 1e-3) else good_inputs(t)
        try:
            a = target.step(*args)
        except omrctl.StepError as e:
            with pytest.raises(omrctl.StepError, match=re.escape(str(e))):
                twin.step(*args)
        else:
            assert_valid_output(a, p.u_max)
            assert_same_output(a, twin.step(*args))


# --------------------------------------------------------------------------- Params

# For each field: the name the error gives and invalid values (documented domains).
_NONPOS = [0.0, -0.0, -1.0, -TINY, -math.inf, math.nan, math.inf]
_NEG = [-1.0, -TINY, -math.inf, math.nan, math.inf]
INVALID_SCALARS: dict[str, list[float]] = {
    "lambda_s": _NONPOS,
    "k_s": _NONPOS,
    "gamma_1": _NONPOS,
    "gamma_2": _NEG,
    "sigma_1": _NEG,
    "g_o": _NONPOS,
    "w": _NONPOS,
    "l": _NONPOS,
    "boundary_layer": _NEG,
    "b_max": [0.0, -1.0, -math.inf, math.nan],  # +inf is valid (the paper's gain)
    "u_max": [0.0, -1.0, -math.inf, math.nan],  # +inf is valid (no limit)
    "beta": [0.5, 0.4999999999999999, 0.0, -1.0, math.nan, math.inf, -math.inf],
    "x_max": [0.0, 1.0, 1.0000000000000002, -0.5, 2.0, math.nan, math.inf],
}
AXIS_FIELDS = ("rho_0", "rho_inf", "alpha_0")
FLS_FIELDS = {
    "fls_position_centres": ("fls_position_centres", 5, [math.nan, math.inf, -math.inf]),
    "fls_position_widths": ("fls_position_widths", 5, _NONPOS),
    "fls_velocity_centres": ("fls_velocity_centres", 3, [math.nan, math.inf, -math.inf]),
    "fls_velocity_widths": ("fls_velocity_widths", 3, _NONPOS),
}


@st.composite
def invalid_params(draw: Any) -> tuple[dict[str, Any], str]:
    """One invalid field of the paper's parameters -> (changes, field the error names)."""
    base = omrctl.Params.paper(draw(st.sampled_from([1, 2])))
    kind = draw(st.sampled_from(["scalar", "axis", "order", "fls", "theta"]))
    if kind == "scalar":
        f = draw(st.sampled_from(sorted(INVALID_SCALARS)))
        return {f: draw(st.sampled_from(INVALID_SCALARS[f]))}, f
    if kind in ("axis", "order"):
        i = draw(st.integers(0, 2))
        if kind == "order":  # rho_inf >= rho_0 on axis i
            v = np.array(base.rho_inf)
            v[i] = draw(st.sampled_from([0.5, 0.5000001, 3.0]))
            return {"rho_inf": v}, f"rho_inf[{i}]"
        f = draw(st.sampled_from(AXIS_FIELDS))
        v = np.array(getattr(base, f))
        v[i] = draw(st.sampled_from(_NONPOS))
        if f == "rho_0" and v[i] == math.inf:  # inf is caught as not finite, fine; same name
            pass
        return {f: v}, f"{f}[{i}]"
    if kind == "fls":
        f = draw(st.sampled_from(sorted(FLS_FIELDS)))
        name, n, bad = FLS_FIELDS[f]
        v = np.array(getattr(base, f))
        v[draw(st.integers(0, n - 1))] = draw(st.sampled_from(bad))
        return {f: v}, name
    f = draw(st.sampled_from(["theta_a_hat_0", "theta_b_hat_0"]))
    m = np.array(getattr(base, f))
    m[draw(st.integers(0, m.shape[0] - 1)), draw(st.integers(0, 2))] = draw(
        st.sampled_from([math.nan, math.inf, -math.inf])
    )
    return {f: m}, f


@FAST
@given(case=invalid_params(), dtype=st.sampled_from(["float64", "float32"]))
def test_an_invalid_field_raises_param_error_naming_it(case: tuple[dict[str, Any], str], dtype: str) -> None:
    changes, field = case
    p = omrctl.Params.paper(1).replace(**changes)
    if dtype == "float32" and field in ("gamma_2", "sigma_1", "boundary_layer") and changes[field] == -TINY:
        omrctl.Controller(p, dtype=dtype)  # rounds to -0.0 in float32, which is >= 0: valid
        return
    with pytest.raises(omrctl.ParamError, match=re.escape(f"invalid parameter `{field}`")) as info:
        omrctl.Controller(p, dtype=dtype)
    assert isinstance(info.value, ValueError)
    with pytest.raises(omrctl.ParamError, match=re.escape(f"`{field}`")):
        p.validate()
    with pytest.raises(omrctl.ParamError, match=re.escape(f"`{field}`")):
        omrctl.ControllerBank([omrctl.Params.paper(1), p], dtype=dtype)


@FAST
@given(
    field=st.sampled_from(
        sorted(INVALID_SCALARS)
        + list(AXIS_FIELDS)
        + sorted(FLS_FIELDS)
        + ["theta_a_hat_0", "theta_b_hat_0", "realisation", "prescribed_performance", "smooth_switch"]
    ),
    value=st.sampled_from(["abc", None, [1.0, 2.0], np.zeros((2, 2)), 1j, {"a": 1}, object(), np.zeros(7)]),
)
def test_a_wrong_type_or_shape_names_the_field(field: str, value: Any) -> None:
    """``replace`` raises TypeError/ValueError naming the field, or (None in a vector
    field, which numpy reads as NaN) the controller's validation names it."""
    p = omrctl.Params.paper(1)
    try:
        q = p.replace(**{field: value})
    except (TypeError, ValueError) as e:
        assert f"`{field}`" in str(e), str(e)
        return
    assert value is None, f"{field}={value!r} was accepted"
    name = {f: n for f, (n, _, _) in FLS_FIELDS.items()}.get(field, field)
    with pytest.raises(omrctl.ParamError, match=re.escape(f"`{name}")):
        omrctl.Controller(q)


def _log_uniform(lo: float, hi: float) -> Any:
    return st.floats(math.log(lo), math.log(hi)).map(math.exp)


@st.composite
def wide_valid_params(draw: Any) -> omrctl.Params:
    """Valid parameters over wide finite ranges (six orders of magnitude per gain)."""
    r0 = draw(_log_uniform(1e-2, 10.0))
    return omrctl.Params.paper(1, seed=draw(st.integers(0, 2**32 - 1))).replace(
        lambda_s=draw(_log_uniform(1e-3, 1e3)),
        k_s=draw(_log_uniform(1e-3, 1e3)),
        gamma_1=draw(_log_uniform(1e-3, 1e3)),
        gamma_2=draw(st.one_of(st.just(0.0), _log_uniform(1e-3, 1e3))),
        sigma_1=draw(st.one_of(st.just(0.0), _log_uniform(1e-3, 1e3))),
        g_o=draw(_log_uniform(1e-3, 1e3)),
        b_max=draw(_log_uniform(1e-3, 1e3)),  # +inf, the paper's gain, diverges: derivation.md §6
        w=draw(_log_uniform(1e-3, 1e3)),
        beta=0.5 + draw(_log_uniform(1e-3, 1e3)),
        rho_0=r0,
        rho_inf=r0 * draw(st.floats(1e-3, 0.999)),
        alpha_0=draw(_log_uniform(1e-2, 1e2)),
        l=draw(_log_uniform(1e-2, 10.0)),
        boundary_layer=draw(st.one_of(st.just(0.0), _log_uniform(1e-4, 10.0))),
        u_max=draw(st.one_of(st.just(math.inf), _log_uniform(1e-2, 1e3))),
        x_max=draw(st.floats(0.01, 0.99999)),
    )


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(p=wide_valid_params())
def test_valid_parameters_over_wide_ranges_run_the_closed_loop(p: omrctl.Params) -> None:
    """No validated parameter set in these ranges makes a step of the default (implicit)
    realisation fail on the nominal loop.

    Two exclusions, both found by this test: b_max = inf (the paper's sliding-mode gain)
    and forward Euler. Forward Euler is only conditionally stable: its σ-leak multiplies
    ϑ̂ by 1 − hγ₁σ₁ per step, which is below −1 once hγ₁σ₁ > 2 (γ₁ = 7.4, σ₁ = 403 at
    h = 2 ms overflows within 50 steps), and with b_max = inf it overflows within 0.1 s
    from this start (docs/derivation.md §6). The step properties above still cover both:
    finite outputs or a StepError, never anything else."""
    ctrl = omrctl.Controller(p)
    plant = Plant()
    plant.reset((0.1, 0.1, 0.1), (0.0, 0.0, 0.0))
    ref = Circle()
    for k in range(150):
        t = k * 2e-3
        out = ctrl.step(t, plant.xi, plant.xi_dot, *ref(t))
        assert_valid_output(out, p.u_max)
        if math.isinf(p.u_max):
            u = np.clip(out.u, -1e3, 1e3)  # an unlimited law may ask for anything
        else:
            u = out.u
        plant.advance(u.tolist(), 2e-3)


# --------------------------------------------------------------------------- edges found
#
# Cases where the bindings or the core once fell short of the properties above, found by
# them; each now asserts the behaviour the properties call for.


def test_t_as_a_huge_int_raises_value_error_naming_t() -> None:
    ctrl = omrctl.Controller(omrctl.Params.paper(1))
    with pytest.raises(ValueError, match="`t`"):
        ctrl.step(10**400, *good_inputs(0.0)[1:])
    assert ctrl.snapshot().steps == 0


def test_t_of_a_wrong_type_is_a_type_error_naming_t() -> None:
    ctrl = omrctl.Controller(omrctl.Params.paper(1))
    with pytest.raises(TypeError, match="`t`"):
        ctrl.step("0.0", *good_inputs(0.0)[1:])
    assert ctrl.snapshot().steps == 0


def test_a_complex_array_input_is_rejected() -> None:
    ctrl = omrctl.Controller(omrctl.Params.paper(1))
    t, xi, *rest = good_inputs(0.0)
    with pytest.raises((TypeError, ValueError), match="`xi"):
        ctrl.step(t, np.array(xi) + 1j, *rest)
    assert ctrl.snapshot().steps == 0


def test_an_int_too_large_for_a_float_is_a_step_error_naming_the_component() -> None:
    ctrl = omrctl.Controller(omrctl.Params.paper(1))
    t, xi, *rest = good_inputs(0.0)
    with pytest.raises(omrctl.StepError, match=re.escape("`xi[0]`")):
        ctrl.step(t, [10**400, xi[1], xi[2]], *rest)


# Parameter sets that Params.validate once accepted, and on which every step (from the
# second on) then failed with an overflow that named no parameter. Found by widening the
# ranges of wide_valid_params to the whole float range.
UNUSABLE = [
    pytest.param({"alpha_0": 1e300}, "alpha_0[0]", id="alpha_0=1e300"),  # ρ̈ = α²(ρ_0−ρ_∞)
    pytest.param({"lambda_s": 1e300}, "lambda_s", id="lambda_s=1e300"),  # s and ψ
    pytest.param({"gamma_2": 1e300}, "gamma_2", id="gamma_2=1e300"),  # the adaptation
    pytest.param({"l": 1e300}, "l", id="l=1e300"),  # Y_a and H
    pytest.param(
        {"fls_position_widths": 1e-300}, "fls_position_widths", id="fls_position_widths=1e-300"
    ),  # every exponent -inf: the basis is 0/0
    pytest.param({"theta_b_hat_0": np.full((45, 3), 1e300)}, "theta_b_hat_0", id="theta_b_hat_0=1e300"),  # η̂
]


@pytest.mark.parametrize("changes, field", UNUSABLE)
@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_parameters_that_make_every_step_fail_are_rejected_by_name(
    changes: dict[str, Any], field: str, dtype: str
) -> None:
    p = omrctl.Params.paper(1).replace(**changes)
    with pytest.raises(omrctl.ParamError, match=re.escape(f"`{field}`")):
        omrctl.Controller(p, dtype=dtype)


# Combinations with every field inside the core's per-field bounds (|x| <= 1e6, positive
# ones >= 1e-6) that once overflowed a float32 controller within two steps from the
# paper's start (hypothesis, minimised); each field alone ran. Both controllers must run
# them: finite outputs within the limit, or a rejection of the set by name.
FLOAT32_COMBINATIONS = [
    pytest.param(
        dict(
            alpha_0=4.4e5,
            l=6.0e4,
            w=20.0,
            gamma_2=0.0,
            sigma_1=0.0,
            g_o=1.0,
            rho_0=1.0,
            rho_inf=0.5,
            b_max=math.inf,
            u_max=math.inf,
            boundary_layer=0.0,
            x_max=0.5,
        ),
        id="alpha_0=4.4e5,l=6e4,no limits",
    ),
    pytest.param(
        dict(
            rho_0=0.0498,
            rho_inf=0.0249,
            x_max=0.999999,
            b_max=1e6,
            u_max=1e6,
            gamma_2=0.0,
            sigma_1=0.0,
            g_o=1.0,
            boundary_layer=0.0,
        ),
        id="x_max=1-1e-6,start outside the funnel",
    ),
]


@pytest.mark.parametrize("changes", FLOAT32_COMBINATIONS)
@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_combinations_that_once_overflowed_float32_run_the_closed_loop(changes: dict[str, Any], dtype: str) -> None:
    p = omrctl.Params.paper(1).replace(**changes)
    ctrl = omrctl.Controller(p, dtype=dtype)
    plant = Plant()
    plant.reset((0.1, 0.1, 0.1), (0.0, 0.0, 0.0))
    ref = Circle()
    for k in range(200):
        out = ctrl.step(k * 1e-3, plant.xi, plant.xi_dot, *ref(k * 1e-3))
        assert_valid_output(out, p.u_max)
        plant.advance(np.clip(out.u, -1e3, 1e3).tolist(), 1e-3)
