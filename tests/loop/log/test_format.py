"""The robot log format: round trips, wrapping counters, the columns' one source, and a
clear one-line refusal (no traceback, from the command line) of every bad-log class."""

from __future__ import annotations

import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import omrctl
from omrctl.loop.log import COLUMNS, Log, LogError, Playback, RawTap, SensorSpec, log_of_run, read_log, write_log
from omrctl.studies.identify import PlanSpec, plan
from omrctl.world.plant import Plant, PlantParams

ROOT = Path(__file__).resolve().parents[3]


def _excitation_log(seconds: float, spec: SensorSpec) -> Log:
    t, u, _ = plan(PlantParams(), PlanSpec(duration=seconds, band=(0.5, 3.0), ramp_s=0.2))
    tap = RawTap(spec, 1000.0, seed=3)
    res = omrctl.simulate(
        Playback(t, u), plant=Plant(PlantParams(), h=None), xi0=(0.0, 0.0, 0.0), duration=seconds,
        sensor=tap, progress=False,
    )  # fmt: skip
    return log_of_run(tap, res, closed_loop=False)


@pytest.fixture(scope="module")
def good(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 3 s excitation log of plant (11), CSV, 16-bit counters (they wrap in it)."""
    log = _excitation_log(3.0, SensorSpec(counter_bits=16))
    return write_log(tmp_path_factory.mktemp("logs") / "good.csv", log)


def test_csv_and_npz_round_trip(good: Path, tmp_path: Path) -> None:
    a = read_log(good)
    b = read_log(write_log(tmp_path / "again.npz", a))
    np.testing.assert_array_equal(a.counts, b.counts)
    np.testing.assert_allclose(b.u, a.u, rtol=0, atol=0)
    np.testing.assert_array_equal(a.fix_mask(), b.fix_mask())
    assert (a.counts_per_rev, a.counter_bits) == (b.counts_per_rev, b.counter_bits) == (8192, 16)


def test_wrapped_counters_unwrap_to_the_unwrapped_log() -> None:
    """The same run logged with 16-bit and with non-wrapping counters gives the same wheel
    angles; the 16-bit log does wrap (its raw counts differ)."""
    wrapped = _excitation_log(2.0, SensorSpec(counter_bits=16))
    plain = _excitation_log(2.0, SensorSpec(counter_bits=0))
    assert (wrapped.counts != plain.counts).any() and wrapped.counts.min() >= 0
    np.testing.assert_array_equal(wrapped.unwrapped_counts() - wrapped.counts[:1], plain.counts - plain.counts[:1])
    np.testing.assert_array_equal(wrapped.wheel_angles(), plain.wheel_angles())


def test_output_columns_come_from_the_output_table() -> None:
    names = {c.name for c in COLUMNS}
    for name, kind, _ in omrctl.Output.schema():
        if name in ("u", "dt"):
            assert name not in names
        elif kind == "vec3":
            assert {f"{name}.{i}" for i in (1, 2, 3)} <= names
        else:
            assert name in names


def test_the_document_lists_every_column() -> None:
    text = (ROOT / "docs" / "log-format.md").read_text(encoding="utf-8")
    table = set(re.findall(r"^\| `([^`]+)` \| `\[([^]]+)\]`", text, flags=re.M))
    fixed = {(c.name, c.unit) for c in COLUMNS if c.group != "output"}
    assert fixed <= table
    assert {(n, u) for n, u in table if (n, u) not in fixed} == set()


def _edit(lines: list[str], fn: Callable[[list[str]], list[str]]) -> str:
    return "\n".join(fn(list(lines))) + "\n"


def _data_start(lines: list[str]) -> int:
    return next(i for i, ln in enumerate(lines) if not ln.startswith("#")) + 1


def _set_cell(lines: list[str], row: int, col: int, value: str) -> list[str]:
    i = _data_start(lines) + row
    cells = lines[i].split(",")
    cells[col] = value
    lines[i] = ",".join(cells)
    return lines


def _short(lines: list[str]) -> list[str]:
    return lines[: _data_start(lines) + 1000]


def _flat(lines: list[str]) -> list[str]:
    for i in range(_data_start(lines), len(lines)):
        cells = lines[i].split(",")
        cells[1:4] = ["0.5", "0.5", "0.5"]
        lines[i] = ",".join(cells)
    return lines


def _gap(lines: list[str]) -> list[str]:
    s = _data_start(lines)
    return lines[: s + 1000] + lines[s + 1100 :]


def _swap_time(lines: list[str]) -> list[str]:
    return _set_cell(lines, 700, 0, lines[_data_start(lines) + 699].split(",")[0])


def _undeclared_wrap(lines: list[str]) -> list[str]:
    return [("# counter_bits = 0" if ln.startswith("# counter_bits") else ln) for ln in lines]


def _wrap_range(lines: list[str]) -> list[str]:
    return _set_cell(lines, 900, 4, "70000")


BAD: dict[str, tuple[Callable[[list[str]], list[str]], str]] = {
    "too short": (_short, "too short"),
    "no excitation": (_flat, "no excitation"),
    "NaN": (lambda ls: _set_cell(ls, 400, 7, "nan"), "column gyro: not finite"),
    "not a number": (lambda ls: _set_cell(ls, 400, 2, "abc"), "column u2: 'abc' is not a number"),
    "gap": (_gap, "gap of 0.101 s"),
    "non-increasing time": (_swap_time, "does not increase"),
    "undeclared counter wrap": (_undeclared_wrap, "undeclared counter wrap"),
    "counter beyond its width": (_wrap_range, "outside the declared 16-bit counter range"),
    "unknown column": (lambda ls: [ln.replace("gyro [rad/s]", "gyr [rad/s]") for ln in ls], "did you mean 'gyro'"),
    "wrong unit": (lambda ls: [ln.replace("t [s]", "t [ms]", 1) for ln in ls], "unit [ms], expected [s]"),
    "not a log": (lambda ls: ls[1:], "not an omrctl log"),
}


def _fit_cli(path: Path) -> subprocess.CompletedProcess[str]:
    argv = [sys.executable, "-m", "omrctl", "identify", "fit", str(path), "--r", "0.05", "--l", "0.4", "--m", "10",
            "--bootstrap", "20"]  # fmt: skip
    return subprocess.run(argv, capture_output=True, text=True, timeout=120, check=False)


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_log_is_refused_in_one_line(case: str, good: Path, tmp_path: Path) -> None:
    edit, message = BAD[case]
    bad = tmp_path / "bad.csv"
    bad.write_text(_edit(good.read_text(encoding="utf-8").splitlines(), edit), encoding="utf-8")
    with pytest.raises(LogError):
        log = read_log(bad)
        from omrctl.studies.identify import fit

        fit(log, r=0.05, l=0.4, m=10.0, bootstrap=0)
    done = _fit_cli(bad)
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr and done.stdout == ""
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert message in done.stderr, done.stderr


def test_the_good_log_fits_from_the_command_line(good: Path, tmp_path: Path) -> None:
    """The control for the refusals: the same file unedited gives a parameter file."""
    from omrctl.core.params_io import load_params

    done = _fit_cli(good)
    assert done.returncode == 0, done.stderr
    (tmp_path / "robot.toml").write_text(done.stdout, encoding="utf-8")
    model = load_params(tmp_path / "robot.toml").model
    assert model.m == 10.0 and abs(model.J / 0.5 - 1.0) < 0.01
    np.testing.assert_allclose(model.a, (0.2, 0.3, 0.4), rtol=0.01)


def test_write_refuses_an_unknown_suffix(tmp_path: Path, good: Path) -> None:
    with pytest.raises(LogError, match=r"\.csv or \.npz"):
        write_log(tmp_path / "x.txt", read_log(good))
