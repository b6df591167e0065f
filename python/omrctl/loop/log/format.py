"""The robot log: one table of samples, as CSV (with a header of names and units) or .npz.

A log holds, per sample k: the time ``t`` [s], the wheel voltages ``u1..u3`` [V] applied
over ``[t_k, t_{k+1})``, the three wheel encoder counters ``enc1..enc3`` [count] (integer
counters that may wrap), the chassis rate gyro ``gyro`` [rad/s], and optionally pose
fixes ``x_fix, y_fix, theta_fix`` (an external localisation, present at some samples),
the reference ``x_d, y_d, theta_d`` and the controller's outputs (named after the core's
output table, :meth:`omrctl.Output.schema`).  docs/log-format.md is the user's
description; :data:`COLUMNS` is the one list of columns that the reader, the writer and
that document follow.

:func:`read_log` refuses a bad log with one :class:`LogError` whose message names what is
wrong (the column, the line, the time): an unknown or missing column, a wrong unit, a
value that is not a number, NaN or inf, time that does not increase, a gap in time, a
counter beyond its declared width or a jump of more than half a revolution in one sample
(a wrap the header does not declare).  Wrapping counters are unwrapped on reading
(:meth:`Log.wheel_angles`).
"""

from __future__ import annotations

import csv
import difflib
import io
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from ..._omrctl import Output
from ...core._typing import FloatArray

__all__ = [
    "COLUMNS",
    "Column",
    "Log",
    "LogError",
    "MAGIC",
    "OUTPUT_COLUMNS",
    "read_log",
    "read_profile",
    "write_log",
    "write_profile",
]

MAGIC = "# omrctl-log 1"
"""The first line of a CSV log (the format's name and version)."""

IntArray = npt.NDArray[np.int64]


class LogError(ValueError):
    """A log that cannot be used; the message names the file and what is wrong."""


@dataclass(frozen=True)
class Column:
    """One column: its name, unit, group and meaning."""

    name: str
    unit: str
    group: str  # "time", "input", "encoder", "gyro", "pose", "reference", "output"
    meaning: str


def _output_columns() -> tuple[Column, ...]:
    """The controller's outputs, from the core's output table: a vector ``v`` is
    ``v.1, v.2, v.3``, a scalar or flag one column.  ``u`` is the log's ``u1..u3`` and
    ``dt`` is the time column's difference, so neither is repeated."""
    cols: list[Column] = []
    for name, kind, doc in Output.schema():
        if name in ("u", "dt"):
            continue
        unit = "bool" if kind == "flag" else "out"
        if kind == "vec3":
            cols += [Column(f"{name}.{i}", unit, "output", f"{doc} (component {i})") for i in (1, 2, 3)]
        else:
            cols.append(Column(name, unit, "output", doc))
    return tuple(cols)


OUTPUT_COLUMNS = _output_columns()
"""The optional controller-output columns (unit ``out``: the unit the output table gives
the quantity; ``bool``: 0 or 1)."""

COLUMNS: tuple[Column, ...] = (
    Column("t", "s", "time", "sample time t_k, strictly increasing"),
    *(Column(f"u{i}", "V", "input", f"voltage of wheel {i} held over [t_k, t_(k+1))") for i in (1, 2, 3)),
    *(Column(f"enc{i}", "count", "encoder", f"encoder counter of wheel {i} (integer, may wrap)") for i in (1, 2, 3)),
    Column("gyro", "rad/s", "gyro", "chassis yaw rate from the rate gyro"),
    Column("x_fix", "m", "pose", "pose fix x_p (empty: no fix at this sample)"),
    Column("y_fix", "m", "pose", "pose fix y_p"),
    Column("theta_fix", "rad", "pose", "pose fix theta (unwrapped)"),
    Column("x_d", "m", "reference", "reference x_d"),
    Column("y_d", "m", "reference", "reference y_d"),
    Column("theta_d", "rad", "reference", "reference theta_d"),
    *OUTPUT_COLUMNS,
)
"""Every column a log can have, in the order a log is written."""

_BY_NAME = {c.name: c for c in COLUMNS}
_REQUIRED = tuple(c.name for c in COLUMNS if c.group in ("time", "input", "encoder", "gyro"))
_GROUP_COLS = {g: tuple(c.name for c in COLUMNS if c.group == g) for g in ("pose", "reference")}
_GAP_FACTOR = 3.0


@dataclass(frozen=True)
class Log:
    """A robot log (see the module docstring).

    Attributes:
        t: sample times (n,) [s].
        u: wheel voltages (n, 3) [V].
        counts: the encoder counters as logged (n, 3) (wrapped if ``counter_bits`` > 0).
        gyro: yaw rate (n,) [rad/s].
        counts_per_rev: counts per wheel revolution (after quadrature and gearing).
        counter_bits: width of the wrapping counters (unsigned, modulo 2^bits); 0 for
            counters that never wrap.
        pose: pose fixes (n, 3), NaN rows where there is no fix; None without fixes.
        reference: the reference pose (n, 3), or None.
        outputs: controller outputs by output name (vectors (n, 3), scalars (n,)).
        meta: free ``key = value`` header lines (the source, the excitation's band, ...).
    """

    t: FloatArray
    u: FloatArray
    counts: IntArray
    gyro: FloatArray
    counts_per_rev: int
    counter_bits: int = 0
    pose: FloatArray | None = None
    reference: FloatArray | None = None
    outputs: Mapping[str, FloatArray] = field(default_factory=dict)
    meta: Mapping[str, str] = field(default_factory=dict)

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.t.size)

    @property
    def duration(self) -> float:
        """t_last - t_first [s]."""
        return float(self.t[-1] - self.t[0]) if self.n else 0.0

    def unwrapped_counts(self) -> IntArray:
        """The counters with their wraps undone (each step taken modulo 2^bits into
        [-2^(bits-1), 2^(bits-1)))."""
        if self.counter_bits == 0 or self.n == 0:
            return self.counts.astype(np.int64)
        span = 1 << self.counter_bits
        half = span >> 1
        raw = np.diff(self.counts.astype(np.int64), axis=0)
        d: IntArray = np.asarray(np.mod(raw + half, span) - half, dtype=np.int64)
        out: IntArray = np.concatenate([self.counts[:1].astype(np.int64), self.counts[:1] + np.cumsum(d, axis=0)])
        return out

    def wheel_angles(self) -> FloatArray:
        """Wheel angles (n, 3) [rad] from the unwrapped counters, 0 at the first sample."""
        c = self.unwrapped_counts()
        out: FloatArray = (c - c[:1]).astype(np.float64) * (2.0 * math.pi / self.counts_per_rev)
        return out

    def fix_mask(self) -> npt.NDArray[np.bool_]:
        """True at the samples with a pose fix."""
        if self.pose is None:
            return np.zeros(self.n, dtype=np.bool_)
        return np.asarray(np.isfinite(self.pose).all(axis=1), dtype=np.bool_)

    def with_meta(self, **kv: str) -> Log:
        """A copy with header lines added."""
        return replace(self, meta={**self.meta, **kv})


# ---------------------------------------------------------------------------- writing


def _columns_of(log: Log) -> list[tuple[str, npt.NDArray[Any]]]:
    cols: list[tuple[str, npt.NDArray[Any]]] = [("t", log.t)]
    cols += [(f"u{i + 1}", log.u[:, i]) for i in range(3)]
    cols += [(f"enc{i + 1}", log.counts[:, i]) for i in range(3)]
    cols.append(("gyro", log.gyro))
    for group, arr in (("pose", log.pose), ("reference", log.reference)):
        if arr is not None:
            cols += [(name, arr[:, i]) for i, name in enumerate(_GROUP_COLS[group])]
    for c in OUTPUT_COLUMNS:
        base, _, comp = c.name.partition(".")
        if base in log.outputs:
            a = np.asarray(log.outputs[base])
            cols.append((c.name, a[:, int(comp) - 1] if comp else a))
    return cols


def _cell(name: str, v: Any) -> str:
    if name.startswith("enc"):
        return str(int(v))
    f = float(v)
    if math.isnan(f) and _BY_NAME[name].group == "pose":
        return ""
    return f"{f:.10g}"


def write_log(path: str | Path, log: Log) -> Path:
    """Writes ``log`` as CSV (``.csv``) or numpy archive (``.npz``); returns the path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    cols = _columns_of(log)
    if p.suffix == ".npz":
        arrays: dict[str, Any] = {name: np.asarray(a) for name, a in cols}
        arrays["__meta__"] = np.array(_header_lines(log))
        np.savez_compressed(p, **arrays)
        return p
    if p.suffix != ".csv":
        raise LogError(f"{p}: a log is .csv or .npz, not {p.suffix or 'no suffix'}")
    buf = io.StringIO()
    buf.write("\n".join(_header_lines(log)) + "\n")
    buf.write(",".join(f"{name} [{_BY_NAME[name].unit}]" for name, _ in cols) + "\n")
    lists = [a.tolist() for _, a in cols]
    names = [name for name, _ in cols]
    for k in range(log.n):
        buf.write(",".join(_cell(nm, lst[k]) for nm, lst in zip(names, lists, strict=True)) + "\n")
    p.write_text(buf.getvalue(), encoding="utf-8")
    return p


def write_profile(path: str | Path, t: FloatArray, u: FloatArray, meta: Mapping[str, str]) -> Path:
    """Writes a voltage profile: the time and voltage columns of the format alone (what
    ``omrctl simulate --play`` and the firmware play), with ``meta`` as header lines."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    head = [MAGIC, "# kind = profile", *(f"# {k} = {v}" for k, v in meta.items())]
    if p.suffix == ".npz":
        cols: dict[str, Any] = {"t": np.asarray(t), **{f"u{i + 1}": np.asarray(u[:, i]) for i in range(3)}}
        np.savez_compressed(p, __meta__=np.array(head), **cols)
        return p
    if p.suffix != ".csv":
        raise LogError(f"{p}: a profile is .csv or .npz, not {p.suffix or 'no suffix'}")
    rows = [f"{a:.10g},{b:.10g},{c:.10g},{d:.10g}" for a, b, c, d in zip(t.tolist(), *u.T.tolist(), strict=True)]
    p.write_text("\n".join([*head, "t [s],u1 [V],u2 [V],u3 [V]", *rows]) + "\n", encoding="utf-8")
    return p


def _header_lines(log: Log) -> list[str]:
    lines = [MAGIC, f"# counts_per_rev = {log.counts_per_rev}", f"# counter_bits = {log.counter_bits}"]
    lines += [f"# {k} = {v}" for k, v in log.meta.items()]
    return lines


# ---------------------------------------------------------------------------- reading


def _parse_meta(src: str, lines: list[str], profile: bool = False) -> tuple[int, int, dict[str, str]]:
    meta: dict[str, str] = {}
    for line in lines[1:]:
        key, eq, value = line[1:].partition("=")
        if not eq:
            raise LogError(f"{src}: header line {line!r} is not '# key = value'")
        meta[key.strip()] = value.strip()
    if not profile and meta.get("kind") == "profile":
        raise LogError(f"{src}: a voltage profile (t and u only, omrctl identify plan), not a log of a run")
    ints: dict[str, int] = {}
    for key, lo in (("counts_per_rev", 1), ("counter_bits", 0)):
        text = meta.pop(key, None)
        if text is None and profile:
            text = "1" if key == "counts_per_rev" else "0"
        if text is None:
            raise LogError(f"{src}: the header has no '# {key} = ...' line")
        try:
            ints[key] = int(text)
        except ValueError:
            raise LogError(f"{src}: {key} = {text!r} is not an integer") from None
        hi = 63 if key == "counter_bits" else 1 << 40
        if not lo <= ints[key] <= hi:
            raise LogError(f"{src}: {key} = {ints[key]} is out of range [{lo}, {hi}]")
    return ints["counts_per_rev"], ints["counter_bits"], meta


def _parse_header(src: str, row: list[str], required: tuple[str, ...]) -> list[str]:
    names: list[str] = []
    for cell in row:
        text = cell.strip()
        name, _, rest = text.partition(" [")
        if not rest.endswith("]"):
            raise LogError(f"{src}: column {text!r} must be written 'name [unit]'")
        unit = rest[:-1]
        col = _BY_NAME.get(name)
        if col is None:
            near = difflib.get_close_matches(name, list(_BY_NAME), n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise LogError(f"{src}: unknown column {name!r}{hint}")
        if unit != col.unit:
            raise LogError(f"{src}: column {name}: unit [{unit}], expected [{col.unit}]")
        if name in names:
            raise LogError(f"{src}: column {name} appears twice")
        names.append(name)
    _require_columns(src, names, required)
    return names


def _require_columns(src: str, names: list[str], required: tuple[str, ...]) -> None:
    for name in required:
        if name not in names:
            raise LogError(f"{src}: missing column {name} [{_BY_NAME[name].unit}]")
    for group, cols in _GROUP_COLS.items():
        have = [c for c in cols if c in names]
        if have and len(have) != len(cols):
            missing = next(c for c in cols if c not in names)
            raise LogError(f"{src}: the {group} columns need {', '.join(cols)}; {missing} is missing")
    for c in OUTPUT_COLUMNS:
        base, _, comp = c.name.partition(".")
        if comp and c.name in names:
            for j in (1, 2, 3):
                if f"{base}.{j}" not in names:
                    raise LogError(f"{src}: column {c.name} needs {base}.{j} beside it")


def _number(src: str, line: int, name: str, text: str) -> float:
    text = text.strip()
    if text == "":
        if _BY_NAME[name].group == "pose":
            return math.nan
        raise LogError(f"{src}: line {line}, column {name}: empty")
    try:
        v = float(text)
    except ValueError:
        raise LogError(f"{src}: line {line}, column {name}: {text!r} is not a number") from None
    if not math.isfinite(v):
        raise LogError(f"{src}: line {line}, column {name}: not finite ({text})")
    if name.startswith("enc") and v != math.floor(v):
        raise LogError(f"{src}: line {line}, column {name}: a counter must be an integer, got {text}")
    return v


def _read_csv(p: Path, required: tuple[str, ...]) -> tuple[dict[str, FloatArray], int, int, dict[str, str], int]:
    src = str(p)
    text = p.read_text(encoding="utf-8")
    lines = text.splitlines()
    head = [ln for ln in lines if ln.startswith("#")]
    if not lines or lines[0].strip() != MAGIC:
        raise LogError(f"{src}: not an omrctl log (the first line must be {MAGIC!r})")
    cpr, bits, meta = _parse_meta(src, head, required != _REQUIRED)
    first = len(head)
    rows = list(csv.reader(lines[first:]))
    if not rows:
        raise LogError(f"{src}: no column header")
    names = _parse_header(src, rows[0], required)
    values: list[list[float]] = [[] for _ in names]
    for j, row in enumerate(rows[1:]):
        line = first + 2 + j
        if not row:
            continue
        if len(row) != len(names):
            raise LogError(f"{src}: line {line}: {len(row)} fields, the header has {len(names)}")
        for i, (name, cell) in enumerate(zip(names, row, strict=True)):
            values[i].append(_number(src, line, name, cell))
    return {nm: np.array(v, dtype=np.float64) for nm, v in zip(names, values, strict=True)}, cpr, bits, meta, first + 2


def _read_npz(p: Path, required: tuple[str, ...]) -> tuple[dict[str, FloatArray], int, int, dict[str, str], int]:
    src = str(p)
    try:
        z = np.load(p, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise LogError(f"{src}: not a numpy archive: {exc}") from None
    with z:
        if "__meta__" not in z.files:
            raise LogError(f"{src}: not an omrctl log (no __meta__ header array)")
        head = [str(s) for s in z["__meta__"].tolist()]
        if not head or head[0] != MAGIC:
            raise LogError(f"{src}: not an omrctl log (the header must start with {MAGIC!r})")
        cpr, bits, meta = _parse_meta(src, head, required != _REQUIRED)
        names = [n for n in z.files if n != "__meta__"]
        for name in names:
            if name not in _BY_NAME:
                near = difflib.get_close_matches(name, list(_BY_NAME), n=1)
                raise LogError(f"{src}: unknown column {name!r}" + (f" (did you mean {near[0]!r}?)" if near else ""))
        _require_columns(src, names, required)
        cols = {n: np.asarray(z[n], dtype=np.float64) for n in names}
    for name, a in cols.items():
        if a.ndim != 1 or a.size != cols["t"].size:
            raise LogError(f"{src}: column {name} has shape {a.shape}, expected ({cols['t'].size},)")
        bad = ~np.isfinite(a)
        if _BY_NAME[name].group == "pose":
            bad = bad & ~np.isnan(a)
        if bad.any():
            raise LogError(f"{src}: row {int(np.argmax(bad))}, column {name}: not finite ({a[bad][0]})")
        if name.startswith("enc") and (a != np.floor(a)).any():
            raise LogError(f"{src}: column {name}: a counter must be an integer")
    return cols, cpr, bits, meta, 0


def _load(
    path: str | Path, required: tuple[str, ...]
) -> tuple[str, dict[str, FloatArray], int, int, dict[str, str], int]:
    p = Path(path)
    if p.suffix not in (".csv", ".npz"):
        raise LogError(f"{p}: a log is .csv or .npz, not {p.suffix or 'no suffix'}")
    try:
        cols, cpr, bits, meta, line0 = _read_npz(p, required) if p.suffix == ".npz" else _read_csv(p, required)
    except OSError as exc:
        raise LogError(f"{p}: cannot read: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise LogError(f"{p}: not a text file (a CSV log is UTF-8 text)") from None
    return str(p), cols, cpr, bits, meta, line0


def read_log(path: str | Path) -> Log:
    """Reads and checks a log (``.csv`` or ``.npz``); raises :class:`LogError` naming
    the first problem found (the module docstring lists them)."""
    return _assemble(*_load(path, _REQUIRED))


def read_profile(path: str | Path) -> tuple[FloatArray, FloatArray, dict[str, str]]:
    """Reads the voltages ``(t, u, meta)`` of a voltage profile (a log with at least the
    time and voltage columns, e.g. from ``omrctl identify plan``) or of any log, with the
    same checks on time and values as :func:`read_log`."""
    src, cols, _, _, meta, line0 = _load(path, ("t", "u1", "u2", "u3"))
    _check_time(src, cols["t"], line0)
    return cols["t"], np.stack([cols[f"u{i}"] for i in (1, 2, 3)], axis=1), meta


def _where(line0: int, k: int) -> str:
    return f"line {line0 + k}" if line0 else f"row {k}"


def _check_time(src: str, t: FloatArray, line0: int) -> None:
    if t.size < 2:
        raise LogError(f"{src}: too short: {t.size} sample(s), a log needs at least 2")
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0.0)
    if bad.size:
        k = int(bad[0]) + 1
        raise LogError(f"{src}: {_where(line0, k)}: time {t[k]:g} s does not increase (previous {t[k - 1]:g} s)")
    med = float(np.median(dt))
    gaps = np.flatnonzero(dt > _GAP_FACTOR * med)
    if gaps.size:
        k = int(gaps[0])
        raise LogError(
            f"{src}: gap of {dt[k]:g} s after t = {t[k]:g} s (the median interval is {med:g} s; "
            f"a log must be sampled without gaps longer than {_GAP_FACTOR:g} intervals)"
        )


def _assemble(src: str, cols: dict[str, FloatArray], cpr: int, bits: int, meta: dict[str, str], line0: int) -> Log:
    t = cols["t"]
    _check_time(src, t, line0)
    counts = np.stack([cols[f"enc{i}"] for i in (1, 2, 3)], axis=1).astype(np.int64)
    _check_counters(src, t, counts, cpr, bits)
    pose = np.stack([cols[c] for c in _GROUP_COLS["pose"]], axis=1) if "x_fix" in cols else None
    if pose is not None:
        partial = np.isnan(pose).any(axis=1) & ~np.isnan(pose).all(axis=1)
        if partial.any():
            k = int(np.argmax(partial))
            raise LogError(f"{src}: {_where(line0, k)}: a pose fix needs x_fix, y_fix and theta_fix together")
    ref = np.stack([cols[c] for c in _GROUP_COLS["reference"]], axis=1) if "x_d" in cols else None
    outputs: dict[str, FloatArray] = {}
    for c in OUTPUT_COLUMNS:
        base, _, comp = c.name.partition(".")
        if c.name in cols and base not in outputs:
            outputs[base] = np.stack([cols[f"{base}.{j}"] for j in (1, 2, 3)], axis=1) if comp else cols[c.name]
    return Log(
        t=t,
        u=np.stack([cols[f"u{i}"] for i in (1, 2, 3)], axis=1),
        counts=counts,
        gyro=cols["gyro"],
        counts_per_rev=cpr,
        counter_bits=bits,
        pose=pose,
        reference=ref,
        outputs=outputs,
        meta=meta,
    )


def _check_counters(src: str, t: FloatArray, counts: IntArray, cpr: int, bits: int) -> None:
    if bits:
        span = 1 << bits
        out = (counts < 0) | (counts >= span)
        if out.any():
            k, i = (int(v) for v in np.argwhere(out)[0])
            raise LogError(
                f"{src}: enc{i + 1} = {counts[k, i]} at t = {t[k]:g} s is outside the declared "
                f"{bits}-bit counter range [0, {span - 1}]"
            )
        d = (np.diff(counts, axis=0) + (span >> 1)) % span - (span >> 1)
    else:
        d = np.diff(counts, axis=0)
    jump = np.abs(d) > cpr // 2
    if jump.any():
        k, i = (int(v) for v in np.argwhere(jump)[0])
        what = "an undeclared counter wrap (set counter_bits)" if not bits else "an inconsistent counter"
        raise LogError(
            f"{src}: enc{i + 1} jumps by {int(d[k, i])} counts between t = {t[k]:g} s and {t[k + 1]:g} s, "
            f"more than half a revolution ({cpr // 2} counts) in one sample: {what}"
        )
