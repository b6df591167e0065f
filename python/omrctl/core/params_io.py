"""Parameter files: a preset, a case, the robot and the controller's parameters, as TOML or JSON.

A file says which preset to start from and what to change in it::

    preset = "recommended"   # or "paper"
    case = 2                 # Section 4's Case 1 or 2
    # seed = 2023            # paper preset only: the seed of its random estimates

    [model]                  # the robot, RobotModel's fields (11)-(12); missing keys: the paper's
    m = 10.0
    a = [0.2, 0.3, 0.4]

    [params]                 # Params' fields; each key given replaces the preset's value
    k_s = 25.0
    u_max = inf

The controller's parameters are built as ``Params.recommended(case, model)`` (the prior
ϑ_a,prior, the projection box and the gains derived from ``[model]``, docs/derivation.md
§9) or ``Params.paper(case, seed=seed)`` (the literal paper, which takes nothing from
``[model]``), and then every key of ``[params]`` replaces the preset's value.  ``[model]``
is also the robot a simulation drives (:meth:`omrctl.world.plant.PlantParams.of`), so the robot
is described once.

:func:`dump_params` writes every field, so that a user can edit any of them.  A key kept
in ``[params]`` keeps its value when ``[model]`` changes: delete the keys that the preset
should derive from the new model (for the recommended preset ``l``, ``g_o``, ``b_max``,
``w``, ``theta_a_*`` and ``eta_*``).

**Files.**  The format follows the suffix: ``.toml`` (read with :mod:`tomllib`, written by
the small writer here, which covers the value types of these files) or ``.json``.  TOML
writes inf and nan as its own ``inf``, ``-inf`` and ``nan``.  JSON has no such numbers;
these files write them as the strings ``"inf"``, ``"-inf"`` and ``"nan"`` (standard JSON,
which jq, JavaScript and every other JSON reader accept), and reading takes those strings
and also Python's non-standard ``Infinity`` / ``NaN`` literals, in numeric fields only.
Floats are written in their shortest round-trip form, so a dump read back gives the same
parameters bit for bit.

**Errors.**  A bad file raises :class:`ParamsFileError` (a :class:`omrctl.ParamError`)
whose message is one line of at most about 200 characters (besides the path), starts
with the file's name and names the field: a syntax error, an unknown or repeated key
(JSON's duplicate keys are refused, as TOML's are), a value of the wrong type or shape,
or a value the parameters' validation rejects.  Nesting deeper than any field's
(:data:`MAX_DEPTH`) is refused from the text, before a parser recurses into it, and an
array longer than any field's dimension (:data:`MAX_LENGTH`) before a message formats
it; values quoted in messages are cut short.  Nothing is half-applied: the file is read
and checked as a whole before anything is returned.
"""

from __future__ import annotations

import difflib
import json
import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from .._omrctl import PAPER_SEED, ParamError, Params, RobotModel
from .presets import FILE_PRESETS, FilePreset, preset_params

__all__ = [
    "FORMATS",
    "MAX_DEPTH",
    "MAX_LENGTH",
    "PRESETS",
    "ParamsFile",
    "ParamsFileError",
    "build_params",
    "dump_params",
    "format_of",
    "load_params",
    "parse_params",
    "preset_file",
    "to_json",
    "to_toml",
    "write_params",
]

Preset = FilePreset
Format = Literal["toml", "json"]

PRESETS: tuple[Preset, ...] = FILE_PRESETS
"""The presets a file can start from (:data:`omrctl.core.presets.FILE_PRESETS`)."""

FORMATS: tuple[Format, ...] = ("toml", "json")

_TOP_KEYS = ("preset", "case", "seed", "model", "params")
_NON_NUMERIC_KINDS = ("flag", "realisation", "leak")
_NUMERIC_PARAMS = frozenset(name for name, kind, _ in Params.schema() if kind not in _NON_NUMERIC_KINDS)
_NON_FINITE = {"inf": math.inf, "+inf": math.inf, "-inf": -math.inf, "nan": math.nan}

_FIELD_SHAPES = [np.shape(v) for d in (Params.paper().to_dict(), RobotModel.paper().to_dict()) for v in d.values()]
MAX_LENGTH: int = max(max(s, default=1) for s in _FIELD_SHAPES)
"""The longest array a file may hold: the largest dimension of any field (ϑ_b's rows)."""
MAX_DEPTH: int = 2 + max(len(s) for s in _FIELD_SHAPES)
"""The deepest nesting a file may hold: the top level, a table, and the deepest field's
dimensions (a matrix: ``{"params": {"theta_b_hat_0": [[...]]}}``)."""
_MESSAGE_LIMIT = 200


def _short(value: Any, limit: int = 40) -> str:
    """``repr(value)`` cut to ``limit`` characters (a value quoted in an error message)."""
    text = repr(value) if not isinstance(value, (list, dict)) else f"a {type(value).__name__} of {len(value)}"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _one_line(message: str, limit: int = _MESSAGE_LIMIT) -> str:
    line = " ".join(message.split())
    return line if len(line) <= limit else line[: limit - 3] + "..."


class ParamsFileError(ParamError):
    """A parameter file that cannot be used; the message, one line of at most about 200
    characters besides the path, names the file and the field."""

    def __init__(self, message: str) -> None:
        super().__init__(_one_line(message))


@dataclass(frozen=True)
class ParamsFile:
    """What a parameter file describes.

    Attributes:
        preset: ``"paper"`` or ``"recommended"``.
        case: Section 4's case, 1 or 2.
        model: the robot (11)-(12); the recommended preset's prior, and the simulated plant.
        params: the controller's parameters: the preset, then ``overrides``.
        seed: the paper preset's seed of its random initial estimates (``PAPER_SEED``
            unless the file gives one; None for the recommended preset).
        overrides: the ``[params]`` keys the file gave, in its order.
        path: the file read (None if built in memory).
    """

    preset: Preset
    case: int
    model: RobotModel
    params: Params
    seed: int | None = None
    overrides: tuple[str, ...] = ()
    path: Path | None = field(default=None, compare=False)

    def to_dict(self) -> dict[str, Any]:
        """The file's content with every field of ``model`` and ``params``, as plain
        Python values (floats, ints, bools, strings, nested lists)."""
        top: dict[str, Any] = {"preset": self.preset, "case": self.case}
        if self.preset == "paper":
            top["seed"] = PAPER_SEED if self.seed is None else self.seed  # None: Params.paper's default
        top["model"] = _plain(self.model.to_dict())
        top["params"] = _plain(self.params.to_dict())
        return top

    def changed(self) -> tuple[str, ...]:
        """The fields of ``params`` that differ (bit for bit) from the preset's values for
        this preset, case, model and seed."""
        base = build_params(self.preset, self.case, self.model, seed=self.seed).to_dict()
        return tuple(k for k, v in self.params.to_dict().items() if not _same(v, base[k]))

    def summary(self) -> str:
        """One line: the preset, case, robot and the fields that differ from the preset."""
        m = self.model
        changed = self.changed()
        diff = f"{len(changed)} of {len(Params.FIELDS)} parameters differ from the preset"
        if changed:
            diff += " (" + ", ".join(changed[:8]) + (", ..." if len(changed) > 8 else "") + ")"
        seed = f", seed {self.seed}" if self.seed is not None else ""
        given = f"{len(self.overrides)} keys in [params]; " if self.path is not None else ""
        return (
            f"{self.preset} preset, Case {self.case}{seed}; robot m = {m.m:g} kg, J = {m.J:g} kg m^2, "
            f"r = {m.r:g} m, l = {m.l:g} m; {given}{diff}"
        )


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        x, y = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
        return x.shape == y.shape and x.tobytes() == y.tobytes()
    if isinstance(a, float) and isinstance(b, float):
        return math.copysign(1.0, a) == math.copysign(1.0, b) and (a == b or (math.isnan(a) and math.isnan(b)))
    return bool(a == b)


def _plain(d: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, np.ndarray):
            out[k] = v.tolist()
        elif isinstance(v, np.generic):
            out[k] = v.item()
        else:
            out[k] = v
    return out


def build_params(preset: Preset, case: int, model: RobotModel | None = None, *, seed: int | None = None) -> Params:
    """The preset's parameters: ``Params.recommended(case, model)`` or
    ``Params.paper(case, seed=seed)`` (which takes nothing from ``model``)."""
    if preset not in PRESETS:
        raise ParamError(f"`preset` must be one of {', '.join(PRESETS)}, got {preset!r}")
    if preset == "recommended" and seed is not None:
        raise ParamError("`seed` applies to the paper preset only (the recommended preset is not random)")
    return preset_params(preset, case, seed=seed, model=model)


# --------------------------------------------------------------------------- reading


def format_of(path: str | Path) -> Format:
    """The format a path's suffix names (``.toml`` or ``.json``)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".toml":
        return "toml"
    if suffix == ".json":
        return "json"
    raise ParamsFileError(f"{path}: unknown file type {suffix or '(no suffix)'!r}; use .toml or .json")


def _unknown(where: str, key: str, known: tuple[str, ...]) -> str:
    near = difflib.get_close_matches(key[:100], known, n=1)
    hint = f" (did you mean `{near[0]}`?)" if near else f" (known: {', '.join(known)})"
    shown = key if len(key) <= 40 else key[:37] + "..."
    return f"{where}: unknown key `{shown}`{hint}"


def _numeric(where: str, value: Any, fmt: Format) -> Any:
    """A numeric field's value with JSON's non-finite strings decoded; a bool, a string
    or a table is refused (the bindings would read a bool as 0 or 1)."""
    if isinstance(value, bool):
        raise ParamsFileError(f"{where} must be a number or a list of numbers, got a bool")
    if isinstance(value, str):
        if fmt == "json" and value.lower() in _NON_FINITE:
            return _NON_FINITE[value.lower()]
        hint = ' (JSON writes non-finite numbers as "inf", "-inf" or "nan")' if fmt == "json" else ""
        raise ParamsFileError(f"{where} must be a number or a list of numbers, got the string {_short(value)}{hint}")
    if isinstance(value, list):
        return [_numeric(f"{where}[{i}]", v, fmt) for i, v in enumerate(value)]
    if isinstance(value, dict):
        raise ParamsFileError(f"{where} must be a number or a list of numbers, got a table")
    return value


def _table(raw: Mapping[str, Any], name: str) -> dict[str, Any]:
    value = raw.get(name, {})
    if not isinstance(value, dict):
        raise ParamsFileError(f"`{name}` must be a table ([{name}]), got {type(value).__name__}")
    return dict(value)


def _top(raw: Mapping[str, Any], preset: str | None, case: int | None) -> tuple[Preset, int, int | None]:
    for key in raw:
        if key not in _TOP_KEYS:
            raise ParamsFileError(_unknown("top level", key, _TOP_KEYS))
    p = raw.get("preset", "recommended") if preset is None else preset
    if not isinstance(p, str) or p not in PRESETS:
        raise ParamsFileError(f"`preset` must be one of {', '.join(repr(x) for x in PRESETS)}, got {_short(p)}")
    c = raw.get("case", 1) if case is None else case
    if isinstance(c, bool) or not isinstance(c, int) or c not in (1, 2):
        raise ParamsFileError(f"`case` must be 1 or 2, got {_short(c)}")
    seed = raw.get("seed")
    if seed is not None:
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**64:
            raise ParamsFileError(f"`seed` must be an integer in [0, 2^64), got {_short(seed)}")
        if p != "paper":
            raise ParamsFileError("`seed` applies to the paper preset only (the recommended preset is not random)")
    elif p == "paper":
        seed = PAPER_SEED
    return p, c, seed


def _where(path: list[str]) -> str:
    """A value's place for messages: ``[params] `k_s``` (a table, then the field)."""
    if not path:
        return "the file"
    head = f"[{_short(path[0], 20).strip(chr(39))}]" if len(path) > 1 else ""
    key = path[1] if len(path) > 1 else path[0]
    shown = key if len(key) <= 40 else key[:37] + "..."
    return f"{head} `{shown}`".strip()


def _check_sizes(raw: Mapping[str, Any]) -> None:
    """Refuses nesting deeper than :data:`MAX_DEPTH` and arrays longer than
    :data:`MAX_LENGTH` (iteratively, before anything recurses into or formats them)."""
    stack: list[tuple[Any, list[str], int]] = [(raw, [], 1)]
    while stack:
        value, path, depth = stack.pop()
        if depth > MAX_DEPTH and isinstance(value, (Mapping, list)):
            raise ParamsFileError(f"{_where(path)} is nested more than {MAX_DEPTH} levels deep (no field is)")
        if isinstance(value, Mapping):
            stack.extend((v, [*path, str(k)] if len(path) < 2 else path, depth + 1) for k, v in value.items())
        elif isinstance(value, list):
            if len(value) > MAX_LENGTH:
                raise ParamsFileError(
                    f"{_where(path)} is an array of {len(value)} elements; no field has more than {MAX_LENGTH}"
                )
            stack.extend((v, path, depth + 1) for v in value)


_JSON_TOKEN = re.compile(r'"((?:\\.|[^"\\])*)"(\s*:)?|[\[\]{}]')
_TOML_TOKEN = re.compile(
    r"^[ \t]*\[+[ \t]*([^\]\n]*?)[ \t]*\]+"  # a table header (or a matrix row's line)
    r"|^[ \t]*([^=\[\]{}\s#]+)[ \t]*="  # a key
    r"|\"(?:\\.|[^\"\\\n])*\"|'[^'\n]*'|#[^\n]*"  # strings and comments: no nesting inside
    r"|[\[\]{}]",
    re.M,
)


def _check_nesting(text: str, fmt: Format) -> None:
    """Refuses a text nested deeper than :data:`MAX_DEPTH` (arrays and tables) before a
    parser recurses into it, naming the line and the field."""
    depth, keys, table = 0, ["", ""], ""
    for m in (_JSON_TOKEN if fmt == "json" else _TOML_TOKEN).finditer(text):
        tok = m.group(0)
        if fmt == "toml" and m.group(1) is not None and depth == 0:
            table = m.group(1)  # a table header: its brackets are not nesting
            continue
        if fmt == "toml" and m.group(2) is not None:
            if depth == 0:
                keys = [table, m.group(2)] if table else [m.group(2)]
            continue
        if fmt == "json" and m.group(2):
            if depth in (1, 2):
                keys = [*keys[: depth - 1], m.group(1)]
            continue
        # TOML's top level (and a [table] header's table) are levels without brackets.
        limit = MAX_DEPTH if fmt == "json" else MAX_DEPTH - 1 - (1 if table else 0)
        for ch in tok if tok[:1] not in "\"'#" else "":
            if ch in "[{":
                depth += 1
                if depth > limit:
                    line = text.count("\n", 0, m.start()) + 1
                    raise ParamsFileError(
                        f"line {line}: {_where([k for k in keys if k])} is nested more than "
                        f"{MAX_DEPTH} levels deep (no field is)"
                    )
            elif ch in "]}":
                depth = max(depth - 1, 0)


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise ParamsFileError(f"duplicate key `{_short(k).strip(chr(39))}` (a key may appear once)")
        out[k] = v
    return out


def parse_params(
    raw: Mapping[str, Any], *, fmt: Format = "toml", preset: str | None = None, case: int | None = None
) -> ParamsFile:
    """A :class:`ParamsFile` from a parsed file (see the module docstring).  ``preset`` and
    ``case``, if given, are used where the file has none and must agree where it has.
    Errors raise :class:`ParamsFileError` naming the field (without the file name)."""
    _check_sizes(raw)
    for name, given in (("preset", preset), ("case", case)):
        if given is not None and name in raw and raw[name] != given:
            raise ParamsFileError(f"`{name}` is {_short(raw[name])} in the file but {given!r} was asked for")
    p, c, seed = _top(raw, preset, case)
    model_raw = _table(raw, "model")
    for key in model_raw:
        if key not in RobotModel.FIELDS:
            raise ParamsFileError(_unknown("[model]", key, RobotModel.FIELDS))
    model_raw = {k: _numeric(f"[model] `{k}`", v, fmt) for k, v in model_raw.items()}
    params_raw = _table(raw, "params")
    for key, value in params_raw.items():
        if key not in Params.FIELDS:
            raise ParamsFileError(_unknown("[params]", key, Params.FIELDS))
        if key in _NUMERIC_PARAMS:
            params_raw[key] = _numeric(f"[params] `{key}`", value, fmt)
    try:
        model = RobotModel.from_dict({**_plain(RobotModel.paper().to_dict()), **model_raw})
    except (TypeError, ValueError) as exc:
        raise ParamsFileError(f"[model]: {exc}") from exc
    base = build_params(p, c, model, seed=seed)
    try:
        params = Params.from_dict({**base.to_dict(), **params_raw})
        params.validate()
    except (TypeError, ValueError) as exc:
        raise ParamsFileError(f"[params]: {exc}") from exc
    return ParamsFile(p, c, model, params, seed=seed, overrides=tuple(params_raw))


def load_params(path: str | Path, *, preset: str | None = None, case: int | None = None) -> ParamsFile:
    """Reads a parameter file (``.toml`` or ``.json``; see the module docstring).

    Raises:
        ParamsFileError: the file cannot be parsed or a field is unknown, of the wrong
            type or shape, or rejected by the parameters' validation; the message starts
            with the file's name.
        OSError: the file cannot be read.
    """
    p = Path(path)
    fmt = format_of(p)
    data = p.read_bytes()
    try:
        text = data.decode("utf-8")
        _check_nesting(text, fmt)
        raw: Any = tomllib.loads(text) if fmt == "toml" else json.loads(text, object_pairs_hook=_no_duplicates)
    except ParamsFileError as exc:
        raise ParamsFileError(f"{p}: {exc}") from None
    except RecursionError:
        raise ParamsFileError(f"{p}: nested too deeply to read (no field is nested more than {MAX_DEPTH})") from None
    except (tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ParamsFileError(f"{p}: not valid {fmt.upper()}: {exc}") from None
    if not isinstance(raw, dict):
        raise ParamsFileError(f"{p}: the file must hold a table (a JSON object), got {type(raw).__name__}")
    try:
        pf = parse_params(raw, fmt=fmt, preset=preset, case=case)
    except ParamError as exc:  # the validation's own errors too: name the file
        raise ParamsFileError(f"{p}: {exc}") from exc
    return ParamsFile(pf.preset, pf.case, pf.model, pf.params, pf.seed, pf.overrides, p)


# --------------------------------------------------------------------------- writing


def _toml_float(x: float) -> str:
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(x)  # the shortest string that reads back to the same double


def _toml_string(s: str) -> str:
    out = ['"']
    for ch in s:
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch in "\b\t\n\f\r":
            out.append({"\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _toml_key(k: str) -> str:
    bare = k != "" and all(c.isascii() and (c.isalnum() or c in "_-") for c in k)
    return k if bare else _toml_string(k)


def _toml_value(v: Any, indent: str = "") -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return _toml_float(v)
    if isinstance(v, str):
        return _toml_string(v)
    if isinstance(v, (list, tuple)):
        if v and all(isinstance(x, (list, tuple)) for x in v):  # a matrix: one row a line
            inner = indent + "  "
            rows = ",\n".join(inner + _toml_value(x, inner) for x in v)
            return f"[\n{rows},\n{indent}]"
        return "[" + ", ".join(_toml_value(x, indent) for x in v) + "]"
    raise TypeError(f"cannot write a {type(v).__name__} as a TOML value")


def to_toml(data: Mapping[str, Any], *, header: str = "") -> str:
    """TOML text of ``data``: strings, bools, ints, floats (inf and nan as TOML's own),
    lists of them (nested: one row a line) and nested tables (``[a.b]``).  ``header``
    lines become comments at the top."""
    lines = [f"# {h}".rstrip() for h in header.splitlines()]

    def emit(table: Mapping[str, Any], prefix: tuple[str, ...]) -> None:
        plain = [(k, v) for k, v in table.items() if not isinstance(v, Mapping)]
        subs = [(k, v) for k, v in table.items() if isinstance(v, Mapping)]
        if prefix and (plain or not subs):
            if lines:
                lines.append("")
            lines.append("[" + ".".join(_toml_key(p) for p in prefix) + "]")
        for k, v in plain:
            lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
        for k, v in subs:
            emit(v, (*prefix, k))

    emit(data, ())
    return "\n".join(lines) + "\n"


def _json_ready(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, Mapping):
        return {k: _json_ready(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_ready(x) for x in v]
    return v


def _json_text(v: Any, indent: str) -> str:
    if isinstance(v, Mapping):
        if not v:
            return "{}"
        inner = indent + "  "
        items = ",\n".join(f"{inner}{json.dumps(k)}: {_json_text(x, inner)}" for k, x in v.items())
        return "{\n" + items + "\n" + indent + "}"
    if isinstance(v, (list, tuple)) and v and all(isinstance(x, (list, tuple, Mapping)) for x in v):
        inner = indent + "  "  # a matrix: one row a line
        return "[\n" + ",\n".join(inner + _json_text(x, inner) for x in v) + "\n" + indent + "]"
    return json.dumps(v, allow_nan=False)


def to_json(data: Mapping[str, Any]) -> str:
    """JSON text of ``data`` (lists of numbers on one line), non-finite floats as the
    strings ``"inf"``, ``"-inf"``, ``"nan"`` (standard JSON; see the module docstring)."""
    return _json_text(_json_ready(data), "") + "\n"


_HEADER = """omrctl parameter file: `omrctl simulate --params FILE`, `omrctl params check FILE`.
The controller is the preset built from [model], then every key of [params] replaces the
preset's value. A key kept here keeps its value when [model] changes: delete the keys the
preset should derive from the new robot (recommended: l, g_o, b_max, w, theta_a_*, eta_*).
Field meanings: Params.describe(name), docs/derivation.md; format: docs/cli.md."""


def dump_params(pf: ParamsFile, fmt: Format = "toml") -> str:
    """The text of a file holding ``pf`` with every field (``fmt``: ``"toml"`` or ``"json"``)."""
    if fmt == "toml":
        return to_toml(pf.to_dict(), header=_HEADER)
    if fmt == "json":
        return to_json(pf.to_dict())
    raise ValueError(f"fmt must be one of {', '.join(FORMATS)}, got {fmt!r}")


def write_params(path: str | Path, pf: ParamsFile) -> Path:
    """Writes ``pf`` to ``path`` in the format its suffix names; returns the path."""
    p = Path(path)
    text = dump_params(pf, format_of(p))
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text, encoding="utf-8")
    return p


def preset_file(preset: Preset, case: int, model: RobotModel | None = None, *, seed: int | None = None) -> ParamsFile:
    """The :class:`ParamsFile` of a preset with no overrides (what ``omrctl params dump`` writes)."""
    m = model if model is not None else RobotModel.paper()
    if preset == "paper" and seed is None:
        seed = PAPER_SEED
    return ParamsFile(preset, case, m, build_params(preset, case, m, seed=seed), seed=seed)
