"""Parameter files (omrctl.core.params_io): TOML and JSON round trips bit for bit, the TOML
writer against tomllib, and every error path naming the file and the field."""

from __future__ import annotations

import json
import math
import re
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import omrctl
from omrctl.core.params_io import (
    ParamsFile,
    ParamsFileError,
    dump_params,
    load_params,
    preset_file,
    to_json,
    to_toml,
    write_params,
)

try:
    from hypothesis import given, settings
    from hypothesis import strategies as st
except ImportError:  # pragma: no cover
    given = None  # type: ignore[assignment]


def bits(v: Any) -> tuple[Any, ...]:
    """A value's exact identity: type, shape and the bytes of its float64 form."""
    if isinstance(v, (str, bool)):
        return (type(v), v)
    a = np.asarray(v, dtype=np.float64)
    return (a.shape, a.tobytes())


def assert_params_identical(a: omrctl.Params, b: omrctl.Params) -> None:
    da, db = a.to_dict(), b.to_dict()
    assert list(da) == list(db)
    for k in da:
        assert bits(da[k]) == bits(db[k]), k


def _unbounded(pf: ParamsFile) -> ParamsFile:
    """pf with inf in every place a field allows it: no voltage limit, no gain cap, an
    infinite projection box."""
    p = pf.params.replace(
        u_max=math.inf,
        b_max=math.inf,
        theta_a_min=np.full((6, 3), -math.inf),
        theta_a_max=np.full((6, 3), math.inf),
    )
    p.validate()
    return ParamsFile(pf.preset, pf.case, pf.model, p, seed=pf.seed)


@pytest.mark.parametrize("fmt", ["toml", "json"])
@pytest.mark.parametrize("case", [1, 2])
@pytest.mark.parametrize("preset", ["paper", "recommended"])
def test_dump_then_load_gives_the_same_parameters_bit_for_bit(preset: str, case: int, fmt: str, tmp_path: Path) -> None:
    model = omrctl.RobotModel.paper().replace(m=12.5, J=0.55, a=[0.21, 0.3, 0.41], b=0.0125)
    for k, pf in enumerate((preset_file(preset, case), _unbounded(preset_file(preset, case, model)))):  # type: ignore[arg-type]
        path = tmp_path / f"p{k}.{fmt}"
        path.write_text(dump_params(pf, fmt))  # type: ignore[arg-type]
        back = load_params(path)
        assert (back.preset, back.case, back.path) == (preset, case, path)
        assert back.model == pf.model
        assert_params_identical(back.params, pf.params)
        assert len(back.overrides) == len(omrctl.Params.FIELDS)
    # the second file's model drove the recommended prior: its theta_a_prior is the model's
    if preset == "recommended":
        np.testing.assert_array_equal(back.params.theta_a_prior, model.theta_a)
    # every non-finite value was written as the format's own spelling, not as a string
    text = path.read_text()
    assert ('"inf"' in text) == (fmt == "json") and ("-inf" in text)


def test_a_file_changes_only_the_keys_it_gives(tmp_path: Path) -> None:
    path = tmp_path / "mine.toml"
    path.write_text('preset = "recommended"\ncase = 2\n[model]\nm = 12.0\n[params]\nk_s = 25\nu_max = inf\n')
    pf = load_params(path)
    model = omrctl.RobotModel.paper().replace(m=12.0)
    assert pf.model == model
    assert pf.overrides == ("k_s", "u_max") and pf.changed() == ("k_s", "u_max")
    assert_params_identical(pf.params, omrctl.Params.recommended(2, model).replace(k_s=25.0, u_max=math.inf))
    # the model changed what the preset derives from it (a field the file did not give)
    assert pf.params.g_o != omrctl.Params.recommended(2).g_o
    line = pf.summary()
    assert (
        "recommended preset, Case 2" in line
        and "m = 12 kg" in line
        and f"2 of {len(omrctl.Params.FIELDS)}" in line
        and "k_s, u_max" in line
    )
    # a paper file: its seed is that of the random initial estimates
    path.write_text('preset = "paper"\ncase = 1\nseed = 7\n')
    assert_params_identical(load_params(path).params, omrctl.Params.paper(1, seed=7))
    assert "paper preset, Case 1, seed 7;" in load_params(path).summary()
    path.write_text('preset = "paper"\n')  # no seed: the paper's
    assert load_params(path).seed == omrctl.PAPER_SEED
    # nothing given at all: the recommended preset, Case 1, the paper's robot
    path.write_text("")
    empty = load_params(path)
    assert (empty.preset, empty.case, empty.model, empty.changed()) == ("recommended", 1, omrctl.RobotModel.paper(), ())


def test_write_params_follows_the_suffix(tmp_path: Path) -> None:
    pf = preset_file("paper", 2)
    for name in ("a.toml", "sub/b.json"):
        p = write_params(tmp_path / name, pf)
        assert_params_identical(load_params(p).params, pf.params)
    assert json.loads((tmp_path / "sub/b.json").read_text())["params"]["leak"] == "zero"
    with pytest.raises(ParamsFileError, match=re.escape("c.yaml: unknown file type '.yaml'")):
        write_params(tmp_path / "c.yaml", pf)


def test_json_reads_inf_as_a_string_or_as_pythons_literal(tmp_path: Path) -> None:
    path = tmp_path / "p.json"
    for spelling in ('"inf"', '"Inf"', "Infinity"):
        path.write_text('{"preset": "paper", "params": {"u_max": ' + spelling + ', "b_max": 9}}')
        pf = load_params(path)
        assert pf.params.u_max == math.inf and pf.params.b_max == 9.0
    path.write_text(
        '{"params": {"theta_a_min": [["-inf", 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]]}}'
    )
    assert load_params(path).params.theta_a_min[0, 0] == -math.inf


BAD = [
    # (file text, what the message must contain after the file's name)
    ("[params]\nk_ss = 1.0\n", "[params]: unknown key `k_ss` (did you mean `k_s`?)"),
    ("[params]\nk_s = 2.0\nzzz = 1.0\n", "[params]: unknown key `zzz` (known: rho_0,"),
    ("[model]\nmass = 1.0\n", f"[model]: unknown key `mass` (known: {', '.join(omrctl.RobotModel.FIELDS)})"),
    ('presett = "paper"\n', "top level: unknown key `presett` (did you mean `preset`?)"),
    ('[params]\nk_s = "fast"\n', "[params] `k_s` must be a number or a list of numbers, got the string 'fast'"),
    ("[params]\nk_s = true\n", "[params] `k_s` must be a number or a list of numbers, got a bool"),
    ("[params]\nrho_0 = [0.5, true, 0.5]\n", "[params] `rho_0`[1] must be a number or a list of numbers, got a bool"),
    ('[params]\nk_s = "inf"\n', "[params] `k_s` must be a number or a list of numbers, got the string 'inf'"),
    ("[params]\nrecovery = 1\n", "[params]: Params field `recovery` must be a bool, got int"),
    ('[params]\nleak = "sideways"\n', "[params]: Params field `leak` must be"),
    (
        "[params]\ntheta_a_prior = [[1.0, 2.0]]\n",
        "[params]: Params field `theta_a_prior` must have shape (6, 3), got (1, 2)",
    ),
    ("[params]\nk_s = 2.0\nbeta = 0.4\n", "[params]: invalid parameter `beta`"),
    ("[params]\nrho_inf = [0.05, 0.6, 0.05]\n", "[params]: invalid parameter `rho_inf[1]`"),
    ("[params]\ngamma_1 = nan\n", "[params]: invalid parameter `gamma_1`"),
    ("[model]\nm = -1.0\n", "[model]: invalid parameter `model.m`: must be > 0"),
    ("[model]\na = [0.2, 0.3]\n", "[model]: RobotModel field `a` must have shape (3,) or be a scalar, got (2,)"),
    ("model = 3\n", "`model` must be a table ([model]), got int"),
    ("case = 3\n", "`case` must be 1 or 2, got 3"),
    ("case = 1.0\n", "`case` must be 1 or 2, got 1.0"),
    ('preset = "literal"\n', "`preset` must be one of 'paper', 'recommended', got 'literal'"),
    ("seed = 5\n", "`seed` applies to the paper preset only"),
    ('preset = "paper"\nseed = -1\n', "`seed` must be an integer in [0, 2^64), got -1"),
    ("[params\nk_s = 1\n", "not valid TOML"),
]


@pytest.mark.parametrize(("text", "message"), BAD, ids=[m.split(":")[0][:30] + f"-{i}" for i, (_, m) in enumerate(BAD)])
def test_a_bad_file_names_the_file_and_the_field(text: str, message: str, tmp_path: Path) -> None:
    path = tmp_path / "robot.toml"
    path.write_text(text)
    with pytest.raises(ParamsFileError) as info:
        load_params(path)
    assert str(info.value).startswith(f"{path}: "), str(info.value)
    assert message in str(info.value), str(info.value)
    # a ParamsFileError is the bindings' ParamError, so one except clause catches both
    assert isinstance(info.value, omrctl.ParamError)


def test_bad_json_files_name_the_file_and_the_field(tmp_path: Path) -> None:
    path = tmp_path / "robot.json"
    cases = [
        ('{"params": {"k_s": "fast"}}', "got the string 'fast' (JSON writes non-finite numbers as \"inf\""),
        ('{"params": {"k_s": {"a": 1}}}', "[params] `k_s` must be a number or a list of numbers, got a table"),
        ('{"params": {"k_s": -1}}', "[params]: invalid parameter `k_s`: must be > 0"),
        ("[1, 2]", "the file must hold a table (a JSON object), got list"),
        ('{"params": ', "not valid JSON"),
    ]
    for text, message in cases:
        path.write_text(text)
        with pytest.raises(ParamsFileError) as info:
            load_params(path)
        assert str(info.value).startswith(f"{path}: ") and message in str(info.value), str(info.value)
    path.write_bytes(b'{"preset": "\xff"}')
    with pytest.raises(ParamsFileError, match="not valid JSON"):
        load_params(path)


def test_asked_preset_and_case_fill_in_or_must_agree(tmp_path: Path) -> None:
    path = tmp_path / "r.toml"
    path.write_text("[params]\nk_s = 3.0\n")
    pf = load_params(path, preset="paper", case=2)
    assert_params_identical(pf.params, omrctl.Params.paper(2).replace(k_s=3.0))
    path.write_text("case = 2\n")
    with pytest.raises(ParamsFileError, match=re.escape(f"{path}: `case` is 2 in the file but 1 was asked for")):
        load_params(path, case=1)
    assert load_params(path, case=2).case == 2


def test_toml_writer_quotes_what_needs_quoting() -> None:
    data = {
        "s": 'a "quoted" \\ back\tslash\nnew \x00 \x1f \x7f é ∞',
        "odd key": 1,
        "": -2,
        "flags": [True, False],
        "empty": [],
        "t": {"u": {"v": -0.0, "w": [[1.5, -math.inf], [math.nan, 5e-324]]}, "x": 1e300},
        "after": {"only": {"nested": 1}},
    }
    back = tomllib.loads(to_toml(data, header="line one\nline two"))
    assert back["s"] == data["s"] and back["odd key"] == 1 and back[""] == -2
    assert back["flags"] == [True, False] and back["empty"] == []
    assert math.copysign(1.0, back["t"]["u"]["v"]) == -1.0
    w = back["t"]["u"]["w"]
    assert w[0] == [1.5, -math.inf] and math.isnan(w[1][0]) and w[1][1] == 5e-324
    assert back["t"]["x"] == 1e300 and back["after"] == {"only": {"nested": 1}}
    with pytest.raises(TypeError, match="cannot write a complex"):
        to_toml({"z": 1j})


def test_json_writer_is_standard_json() -> None:
    text = to_json({"a": [math.inf, -math.inf, math.nan, 0.1], "m": [[1.0, 2.0]], "e": {}})

    def refuse(name: str) -> None:
        raise AssertionError(f"non-standard literal {name}")

    back = json.loads(text, parse_constant=refuse)
    assert back == {"a": ["inf", "-inf", "nan", 0.1], "m": [[1.0, 2.0]], "e": {}}


if given is not None:
    _floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
    _leaf = st.one_of(_floats, st.integers(-(2**63), 2**63 - 1), st.booleans(), st.text(max_size=8))
    _value = st.one_of(
        _leaf, st.lists(_floats, max_size=4), st.lists(st.lists(_floats, max_size=3), min_size=1, max_size=3)
    )
    _keys = st.text(min_size=1, max_size=6)
    _tables = st.recursive(
        st.dictionaries(_keys, _value, max_size=4),
        lambda inner: st.dictionaries(_keys, inner, max_size=3),
        max_leaves=12,
    )

    @settings(max_examples=200, deadline=None)
    @given(_tables)
    def test_toml_writer_round_trips_through_tomllib(data: dict[str, Any]) -> None:
        back = tomllib.loads(to_toml(data))

        def same(a: Any, b: Any) -> bool:
            if isinstance(a, dict):
                return isinstance(b, dict) and list(a) == list(b) and all(same(a[k], b[k]) for k in a)
            if isinstance(a, list):
                return isinstance(b, list) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
            if isinstance(a, float):
                return isinstance(b, float) and (
                    (math.isnan(a) and math.isnan(b)) or (a == b and math.copysign(1, a) == math.copysign(1, b))
                )
            return type(a) is type(b) and a == b

        assert same(data, back)
