"""The type policy at every boundary of the bindings: real numbers only.

Python float and int and numpy real floating and integer types are numbers; bool, str,
bytes, dict, complex and other objects are refused with a `TypeError` naming the field,
and the refused call changes nothing. `step_into`'s errors name the argument, the
expected shape and the dtype.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

import omrctl

ZERO3 = [0.0, 0.0, 0.0]
INPUTS = ("xi", "xi_dot", "xi_d", "xi_d_dot", "xi_d_ddot")


@pytest.fixture(autouse=True)
def _warnings_are_errors() -> Iterator[None]:
    # numpy's ComplexWarning (an imaginary part dropped) must never happen: refuse instead.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def stepped() -> omrctl.Controller:
    c = omrctl.Controller(omrctl.Params.paper(1))
    c.step(0.0, [0.1, 0.0, 0.0], ZERO3, ZERO3, ZERO3, ZERO3)
    return c


def step_with(c: omrctl.Controller, t: Any = 1e-3, **vectors: Any) -> Any:
    args = [vectors.get(n, ZERO3) for n in INPUTS]
    return c.step(t, *args)


# --------------------------------------------------------------------------- Controller.step

BAD_VECTORS = {
    "bool list": [True, False, True],
    "bool array": np.array([True, False, True]),
    "bytes": b"abc",
    "dict": {0: 0.1, 1: 0.0, 2: 0.0},
    "str": "abc",
    "numeric strings": ["0.1", "0", "0"],
    "complex element": [np.complex128(0.1 + 1j), 0.0, 0.0],
    "complex array": np.array([0.1 + 1j, 0, 0]),
    "object array": np.array([0.1, 0.0, None], dtype=object),
    "numpy bool element": [np.bool_(True), 0.0, 0.0],
    "None element": [None, 0.0, 0.0],
}


@pytest.mark.parametrize("name", INPUTS)
@pytest.mark.parametrize("kind", sorted(BAD_VECTORS))
def test_step_refuses_a_non_real_vector_naming_it(name: str, kind: str) -> None:
    c = stepped()
    before = c.snapshot()
    with pytest.raises(TypeError, match=rf"`{name}(\[\d\])?`"):
        step_with(c, **{name: BAD_VECTORS[kind]})
    assert c.snapshot() == before


BAD_SCALARS = {
    "bool": True,
    "numpy bool": np.bool_(True),
    "str": "0.001",
    "bytes": b"1",
    "complex": 1e-3 + 0j,
    "numpy complex": np.complex128(1e-3 + 1j),
    "dict": {0: 1e-3},
    "None": None,
    "list": [1e-3],
}


@pytest.mark.parametrize("kind", sorted(BAD_SCALARS))
def test_step_refuses_a_non_real_time_naming_it(kind: str) -> None:
    c = stepped()
    before = c.snapshot()
    with pytest.raises(TypeError, match=r"`t`"):
        step_with(c, t=BAD_SCALARS[kind])
    assert c.snapshot() == before


GOOD_SCALARS = [1e-3, np.float64(1e-3), np.float32(1e-3), np.float16(1e-3)]
GOOD_VECTORS = [
    [0.1, 0, 0],
    (0.1, 0.0, 0.0),
    np.array([0.1, 0.0, 0.0]),
    np.array([0.1, 0.0, 0.0], dtype=np.float32),
    np.array([1, 0, 0], dtype=np.int32),
    np.array([1, 0, 0], dtype=np.uint8),
    [np.float32(0.1), np.int64(0), np.uint16(0)],
    np.array([[0.1, 0.0, 0.0]])[0],
    np.array([0.1, 0.0, 0.0, 0.0])[::1][:3],
]


@pytest.mark.parametrize("t", GOOD_SCALARS, ids=lambda t: type(t).__name__)
def test_step_takes_every_real_time(t: Any) -> None:
    assert math.isfinite(step_with(stepped(), t=t).u[0])


@pytest.mark.parametrize("v", GOOD_VECTORS, ids=lambda v: type(v).__name__ + str(getattr(v, "dtype", "")))
def test_step_takes_every_real_vector(v: Any) -> None:
    out = step_with(stepped(), xi=v)
    ref = step_with(stepped(), xi=[float(x) for x in np.asarray(v, dtype=np.float64)])
    assert out.u.tolist() == ref.u.tolist()


def test_step_takes_a_python_int_time() -> None:
    c = omrctl.Controller(omrctl.Params.paper(1))
    step_with(c, t=0)
    step_with(c, t=1)
    assert c.snapshot().steps == 2


# --------------------------------------------------------------------------- step_into


def test_step_into_names_inputs_shape_and_dtype() -> None:
    c = stepped()
    out = np.zeros(omrctl.Output.SIZE)
    with pytest.raises(TypeError) as exc:
        c.step_into(1e-3, np.zeros((5, 3), dtype=np.float32), out)
    msg = str(exc.value)
    assert "`inputs`" in msg and "(5, 3)" in msg and "float64" in msg and "float32" in msg
    with pytest.raises(ValueError) as exc2:
        c.step_into(1e-3, np.zeros((3, 5)), out)
    msg = str(exc2.value)
    assert "`inputs`" in msg and "(5, 3)" in msg and "(3, 5)" in msg
    with pytest.raises(TypeError, match=r"`inputs`.*float64"):
        c.step_into(1e-3, [[0.0] * 3] * 5, out)


def test_step_into_names_out_shape_dtype_and_writeability() -> None:
    c = stepped()
    size = omrctl.Output.SIZE
    inputs = np.zeros((5, 3))
    with pytest.raises(TypeError) as exc:
        c.step_into(1e-3, inputs, np.zeros(size, dtype=np.float32))
    assert "`out`" in str(exc.value) and f"({size},)" in str(exc.value) and "float64" in str(exc.value)
    ro = np.zeros(size)
    ro.flags.writeable = False
    with pytest.raises(ValueError, match=r"`out`.*writeable"):
        c.step_into(1e-3, inputs, ro)
    with pytest.raises(ValueError, match=rf"`out`.*\({size},\)"):
        c.step_into(1e-3, inputs, np.zeros((1, size)))
    with pytest.raises(TypeError, match="`t`"):
        c.step_into(True, inputs, np.zeros(size))


def test_bank_step_into_names_inputs_and_out() -> None:
    b = omrctl.ControllerBank(omrctl.Params.paper(1), n=2)
    size = omrctl.Output.SIZE
    with pytest.raises(TypeError) as exc:
        b.step_into(0.0, np.zeros((2, 5, 3), dtype=np.float32), np.zeros((2, size)))
    assert "`inputs`" in str(exc.value) and "(2, 5, 3)" in str(exc.value) and "float64" in str(exc.value)
    with pytest.raises(TypeError) as exc:
        b.step_into(0.0, np.zeros((2, 5, 3)), np.zeros((2, size), dtype=np.int64))
    assert "`out`" in str(exc.value) and f"(2, {size})" in str(exc.value)
    ro = np.zeros((2, size))
    ro.flags.writeable = False
    with pytest.raises(ValueError, match=r"`out`.*writeable"):
        b.step_into(0.0, np.zeros((2, 5, 3)), ro)


# --------------------------------------------------------------------------- ControllerBank.step

BAD_BANK_ARRAYS = {
    "numeric strings": np.array([["0.1", "0", "0"], ["0", "0", "0"]]),
    "complex": np.zeros((2, 3), dtype=np.complex128),
    "bool": np.zeros((2, 3), dtype=bool),
    "object": np.zeros((2, 3), dtype=object),
    "bool in a list": [[True, 0.0, 0.0], [0.0, 0.0, 0.0]],
    "string in a list": [["0.1", 0.0, 0.0], [0.0, 0.0, 0.0]],
    "bytes rows": [b"abc", b"def"],
}


@pytest.mark.parametrize("name", INPUTS)
@pytest.mark.parametrize("kind", sorted(BAD_BANK_ARRAYS))
def test_bank_step_refuses_what_controller_step_refuses(name: str, kind: str) -> None:
    b = omrctl.ControllerBank(omrctl.Params.paper(1), n=2)
    before = b.snapshot(0)
    args = [BAD_BANK_ARRAYS[kind] if n == name else np.zeros((2, 3)) for n in INPUTS]
    with pytest.raises(TypeError, match=rf"`{name}"):
        b.step(0.0, *args)
    assert b.snapshot(0) == before


@pytest.mark.parametrize("t", [True, np.array([True, False]), np.array(["0", "1"]), np.zeros(2, complex), "0"])
def test_bank_step_refuses_a_non_real_time(t: Any) -> None:
    b = omrctl.ControllerBank(omrctl.Params.paper(1), n=2)
    with pytest.raises(TypeError, match="`t`"):
        b.step(t, *[np.zeros((2, 3))] * 5)


def test_bank_step_takes_real_arrays_of_any_real_dtype() -> None:
    ref = omrctl.ControllerBank(omrctl.Params.paper(1), n=2)
    b = omrctl.ControllerBank(omrctl.Params.paper(1), n=2)
    x = np.array([[0.1, 0.0, 0.0], [0.0, 0.1, 0.0]])
    u_ref = ref.step(0.0, x, *[np.zeros((2, 3))] * 4).u
    u = b.step(np.int64(0), x.tolist(), *[np.zeros((2, 3), np.int16)] * 4).u
    assert np.array_equal(u, u_ref)


@pytest.mark.parametrize("n", [True, 2.0, "2", np.float64(2.0)])
def test_bank_size_must_be_an_integer(n: Any) -> None:
    with pytest.raises(TypeError, match="`n`"):
        omrctl.ControllerBank(omrctl.Params.paper(1), n=n)


def test_bank_size_takes_a_numpy_integer() -> None:
    assert len(omrctl.ControllerBank(omrctl.Params.paper(1), n=np.int64(3))) == 3


# --------------------------------------------------------------------------- Params, RobotModel

BAD_PARAM_VALUES: dict[str, dict[str, Any]] = {
    "k_s": {"bool True": True, "numpy complex": np.complex128(5 + 1j), "str": "5", "bytes": b"5"},
    "u_max": {"bool False": False, "None": None},
    "rho_0": {"strings": ["0.5"] * 3, "bools": [True, True, True], "bool scalar": True, "dict": {0: 1}},
    "theta_a_min": {"bool matrix": np.zeros((6, 3), dtype=bool), "complex": np.zeros((6, 3), complex)},
}


@pytest.mark.parametrize(("field", "kind"), [(f, k) for f, kinds in BAD_PARAM_VALUES.items() for k in sorted(kinds)])
def test_params_replace_refuses_non_reals_naming_the_field(field: str, kind: str) -> None:
    with pytest.raises(TypeError, match=rf"`{field}`"):
        omrctl.Params.paper(1).replace(**{field: BAD_PARAM_VALUES[field][kind]})


def test_params_from_dict_refuses_a_bool() -> None:
    d = omrctl.Params.paper(1).to_dict()
    d["k_s"] = True
    with pytest.raises(TypeError, match="`k_s`"):
        omrctl.Params.from_dict(d)


def test_params_replace_takes_numpy_reals() -> None:
    p = omrctl.Params.paper(1).replace(k_s=np.float32(5.0), w=np.int64(2), rho_0=np.array([1, 1, 1]))
    assert p.k_s == 5.0 and p.w == 2.0 and p.rho_0.tolist() == [1.0, 1.0, 1.0]


@pytest.mark.parametrize(("arg", "value"), [("case", True), ("case", 1.0), ("seed", True), ("seed", "1")])
def test_params_paper_arguments_are_integers(arg: str, value: Any) -> None:
    with pytest.raises(TypeError, match=f"`{arg}`"):
        omrctl.Params.paper(**{arg: value})


@pytest.mark.parametrize(
    ("field", "value"),
    [("a", "0.3"), ("a", [True, 0.3, 0.4]), ("m", True), ("J", np.complex128(1 + 1j)), ("b", b"abc")],
)
def test_robot_model_refuses_non_reals_naming_the_field(field: str, value: Any) -> None:
    with pytest.raises(TypeError, match=f"`{field}`"):
        omrctl.RobotModel.paper().replace(**{field: value})
    d = omrctl.RobotModel.paper().to_dict()
    d[field] = value
    with pytest.raises(TypeError, match=f"`{field}`"):
        omrctl.RobotModel(**d)


# --------------------------------------------------------------------------- snapshots


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("elapsed", True),
        ("t_prev", np.complex128(1 + 1j)),
        ("t_prev", "0.5"),
        ("u_prev", [True, 0.0, 0.0]),
        ("s_hat", ["0", "0", "0"]),
        ("theta_a_hat", np.zeros((6, 3), dtype=bool)),
        ("steps", True),
        ("steps", 1.5),
        ("checksum", True),
    ],
)
def test_snapshot_from_dict_refuses_non_reals_naming_the_key(key: str, value: Any) -> None:
    d = stepped().snapshot().to_dict()
    d[key] = value
    with pytest.raises(TypeError, match=f"`{key}`"):
        omrctl.Snapshot.from_dict(d)


# --------------------------------------------------------------------------- other arguments


@pytest.mark.parametrize("i", [True, 0.0, "0", np.float64(0.0)])
def test_a_bank_row_index_must_be_an_integer(i: Any) -> None:
    b = omrctl.ControllerBank(omrctl.Params.paper(1), n=2)
    for call in (lambda: b.snapshot(i), lambda: b.reset(i), lambda: b.restore(i, b.snapshot(0))):
        with pytest.raises(TypeError, match="`i`"):
            call()
    assert b.snapshot(np.int64(-1)) == b.snapshot(1)


@pytest.mark.parametrize("theta", [True, "0.1", 1j, None])
def test_a_heading_must_be_a_real_number(theta: Any) -> None:
    with pytest.raises(TypeError, match="`theta`"):
        omrctl.RobotModel.paper().input_gain(theta)
    with pytest.raises(TypeError, match="`theta`"):
        omrctl.Controller(omrctl.Params.paper(1)).input_gain_estimate(theta)
    assert omrctl.RobotModel.paper().input_gain(np.float32(0.5)).shape == (3, 3)


@pytest.mark.parametrize("field", [n for n, kind, _ in omrctl.Params.schema() if kind in ("realisation", "leak")])
@pytest.mark.parametrize("value", [b"zero", 0, True, None, ["zero"]])
def test_an_enum_field_takes_only_a_string(field: str, value: Any) -> None:
    with pytest.raises(TypeError, match=f"`{field}`"):
        omrctl.Params.paper(1).replace(**{field: value})
    with pytest.raises(ValueError, match=f"`{field}`"):
        omrctl.Params.paper(1).replace(**{field: "no such"})
