"""Hostile values for every field of every boundary, generated from the tables.

The fields come from `Params.schema()`, `RobotModel.FIELDS`, a snapshot's `to_dict()`,
the step's signature and `Output.SIZE`, never a hand copy. For each, hypothesis draws a
value that is not real numbers (bool, str, bytes, dict, complex, None, object, or an array
or list holding one) and asserts the policy: a `TypeError` naming the field, nothing
changed, no other exception and no crash. The ablation draws real values of the right
shape and asserts they are accepted.
"""

from __future__ import annotations

import inspect
import warnings
from typing import Any

import numpy as np
import pytest

import omrctl

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

FAST = settings(max_examples=60, deadline=None)
INPUTS = [n for n in inspect.signature(omrctl.Controller.step).parameters if n not in ("self", "t")]
PARAM_KINDS = {name: kind for name, kind, _ in omrctl.Params.schema()}
NUMERIC = sorted(n for n, k in PARAM_KINDS.items() if k not in ("flag", "realisation", "leak"))
SNAPSHOT_KEYS = sorted(omrctl.Controller(omrctl.Params.paper(1)).snapshot().to_dict())
MODEL_FIELDS = list(omrctl.RobotModel.FIELDS)

not_real = st.one_of(
    st.booleans(),
    st.just(np.bool_(True)),
    st.text(max_size=4),
    st.binary(max_size=4),
    st.dictionaries(st.integers(0, 3), st.floats(), max_size=3),
    st.complex_numbers(allow_nan=False).filter(lambda z: z.imag != 0),
    st.builds(np.complex128, st.complex_numbers(allow_nan=False)),
    st.none(),
    st.builds(object),
)
BAD_DTYPES = [bool, np.complex128, "U3", object, "S2"]


@st.composite
def hostile(draw: Any, shape: tuple[int, ...]) -> Any:
    """Not real numbers, in the field's `shape`: a bad scalar, an array of a bad dtype, or a
    list of reals with one bad element."""
    how = draw(st.sampled_from(["scalar", "array", "list"] if shape else ["scalar"]))
    if how == "scalar":
        return draw(not_real)
    if how == "array":
        dtype = draw(st.sampled_from(BAD_DTYPES))
        return np.zeros(shape, dtype=dtype)
    a = np.zeros(shape).tolist()
    flat_index = draw(st.integers(0, int(np.prod(shape)) - 1))
    idx = np.unravel_index(flat_index, shape)
    row = a
    for i in idx[:-1]:
        row = row[i]
    row[idx[-1]] = draw(not_real)
    return a


def real_like(draw: Any, shape: tuple[int, ...], lo: float, hi: float) -> Any:
    kind = draw(st.sampled_from(["float64", "float32", "int64", "list"]))
    x = np.full(shape, draw(st.floats(lo, hi)))
    if kind == "list":
        return x.tolist() if shape else float(x)
    return x.astype(kind) if shape else getattr(np, kind)(x)


@pytest.fixture(autouse=True)
def _no_warnings() -> Any:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def shape_of_param(name: str) -> tuple[int, ...]:
    return tuple(np.shape(omrctl.Params.paper(1).to_dict()[name]))


@FAST
@given(data=st.data(), name=st.sampled_from(NUMERIC))
def test_params_replace_refuses_hostile_values_of_every_field(data: Any, name: str) -> None:
    value = data.draw(hostile(shape_of_param(name)))
    with pytest.raises(TypeError, match=f"`{name}`"):
        omrctl.Params.paper(1).replace(**{name: value})
    d = omrctl.Params.paper(1).to_dict()
    d[name] = value
    with pytest.raises(TypeError, match=f"`{name}`"):
        omrctl.Params.from_dict(d)


@FAST
@given(data=st.data(), name=st.sampled_from(NUMERIC))
def test_params_replace_takes_real_values_of_every_field(data: Any, name: str) -> None:
    shape = shape_of_param(name)
    value = real_like(data.draw, shape, 0.5, 2.0)
    p = omrctl.Params.paper(1).replace(**{name: value})
    np.testing.assert_array_equal(np.asarray(p.to_dict()[name], dtype=np.float64), np.asarray(value, np.float64))


@FAST
@given(data=st.data(), name=st.sampled_from(sorted(n for n, k in PARAM_KINDS.items() if k == "flag")))
def test_flags_refuse_everything_but_a_bool(data: Any, name: str) -> None:
    value = data.draw(st.one_of(st.integers(0, 1), st.floats(0, 1), st.text(max_size=3), st.none()))
    with pytest.raises(TypeError, match=f"`{name}`"):
        omrctl.Params.paper(1).replace(**{name: value})


@FAST
@given(data=st.data(), name=st.sampled_from(MODEL_FIELDS))
def test_robot_model_refuses_hostile_values_of_every_field(data: Any, name: str) -> None:
    shape = tuple(np.shape(omrctl.RobotModel.paper().to_dict()[name]))
    value = data.draw(hostile(shape))
    with pytest.raises(TypeError, match=f"`{name}`"):
        omrctl.RobotModel.paper().replace(**{name: value})


@FAST
@given(data=st.data(), key=st.sampled_from(SNAPSHOT_KEYS))
def test_snapshot_from_dict_refuses_hostile_values_of_every_key(data: Any, key: str) -> None:
    c = omrctl.Controller(omrctl.Params.paper(1))
    d = c.snapshot().to_dict()
    d[key] = data.draw(hostile(tuple(np.shape(d[key]))))
    with pytest.raises(TypeError, match=f"`{key}`"):
        omrctl.Snapshot.from_dict(d)


@FAST
@given(data=st.data(), which=st.sampled_from(["t", *INPUTS]), dtype=st.sampled_from(["float64", "float32"]))
def test_step_refuses_hostile_values_of_every_input(data: Any, which: str, dtype: str) -> None:
    c = omrctl.Controller(omrctl.Params.paper(1), dtype=dtype)
    c.step(0.0, [0.1, 0, 0], [0] * 3, [0] * 3, [0] * 3, [0] * 3)
    before = c.snapshot()
    args: dict[str, Any] = {"t": 1e-3, **{n: [0.0] * 3 for n in INPUTS}}
    args[which] = data.draw(hostile(() if which == "t" else (3,)))
    with pytest.raises(TypeError, match=f"`{which}"):
        c.step(**args)
    assert c.snapshot() == before


@FAST
@given(data=st.data(), which=st.sampled_from(["t", *INPUTS]), n=st.integers(1, 4))
def test_bank_step_refuses_hostile_values_of_every_input(data: Any, which: str, n: int) -> None:
    b = omrctl.ControllerBank(omrctl.Params.paper(1), n=n)
    before = [b.snapshot(i) for i in range(n)]
    args: dict[str, Any] = {"t": 0.0, **{k: np.zeros((n, 3)) for k in INPUTS}}
    args[which] = data.draw(hostile((n,) if which == "t" else (n, 3)))
    with pytest.raises(TypeError, match=f"`{which}"):
        b.step(**args)
    assert [b.snapshot(i) for i in range(n)] == before


@FAST
@given(
    arg=st.sampled_from(["inputs", "out"]),
    dtype=st.sampled_from([np.float32, np.int64, bool, np.complex128, object]),
    bank=st.booleans(),
)
def test_step_into_refuses_every_other_dtype_naming_the_argument(arg: str, dtype: Any, bank: bool) -> None:
    size = omrctl.Output.SIZE
    if bank:
        target: Any = omrctl.ControllerBank(omrctl.Params.paper(1), n=2)
        shapes = {"inputs": (2, 5, 3), "out": (2, size)}
    else:
        target = omrctl.Controller(omrctl.Params.paper(1))
        shapes = {"inputs": (5, 3), "out": (size,)}
    arrays = {k: np.zeros(s) for k, s in shapes.items()}
    arrays[arg] = np.zeros(shapes[arg], dtype=dtype)
    with pytest.raises(TypeError) as info:
        target.step_into(0.0, arrays["inputs"], arrays["out"])
    msg = str(info.value)
    assert f"`{arg}`" in msg and "float64" in msg and str(shapes[arg]).replace(",)", ",)") in msg


@FAST
@given(n=st.one_of(not_real.filter(lambda v: v is not None), st.floats(1, 4)))  # None: n not given
def test_bank_size_refuses_every_non_integer(n: Any) -> None:
    with pytest.raises(TypeError, match="`n`"):
        omrctl.ControllerBank(omrctl.Params.paper(1), n=n)
