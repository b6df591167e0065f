"""A corpus of bad parameter files and run settings through the CLI, in a subprocess.

Every one must end with exit status 2 and a single line of at most about 200 characters
on stderr that names the file and the field, and never a traceback. `simulate` refuses a
run too short to have two samples, which would report NaN metrics.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import omrctl
from omrctl.core.params_io import ParamsFileError, load_params

ENV = {**os.environ, "MPLBACKEND": "Agg"}
MAX_LINE = 240  # "about 200 characters": the message plus a path of a few dozen


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "omrctl", *args], capture_output=True, text=True, timeout=300, cwd=cwd, env=ENV
    )


DEEP = 100_000
BIG = 1_000_000
CORPUS: dict[str, tuple[str, str]] = {
    # name: (file text, what the message must name)
    "deep_array.toml": ("[params]\nk_s = " + "[" * DEEP + "]" * DEEP + "\n", "k_s"),
    "deep_inline_table.toml": ("[params]\nk_s = " + "{a = " * DEEP + "1" + "}" * DEEP + "\n", "k_s"),
    "deep_array.json": ('{"params": {"k_s": ' + "[" * DEEP + "]" * DEEP + "}}", "k_s"),
    "deep_object.json": ('{"params": {"k_s": ' + '{"a": ' * DEEP + "1" + "}" * DEEP + "}}", "k_s"),
    "deep_top.json": ("[" * DEEP + "]" * DEEP, "nest"),
    "huge_array.toml": ("[params]\nk_s = [" + ", ".join(["1.0"] * BIG) + "]\n", "k_s"),
    "huge_array.json": (json.dumps({"params": {"rho_0": [0.5] * BIG}}), "rho_0"),
    "huge_model_array.toml": ("[model]\nm = [" + ", ".join(["1"] * BIG) + "]\n", "m"),
    "huge_string.json": (json.dumps({"params": {"k_s": "x" * BIG}}), "k_s"),
    "huge_key.json": (json.dumps({"params": {"k" * BIG: 1.0}}), "params"),
    "huge_preset.toml": ('preset = "' + "p" * BIG + '"\n', "preset"),
    "huge_case.toml": ("case = [" + ", ".join(["1"] * BIG) + "]\n", "case"),
    "huge_seed.json": (json.dumps({"preset": "paper", "seed": [7] * BIG}), "seed"),
    "duplicate_key.json": ('{"params": {"k_s": 5.0, "k_s": 6.0}}', "k_s"),
    "duplicate_top.json": ('{"case": 1, "case": 2}', "case"),
    "duplicate_key.toml": ("[params]\nk_s = 5.0\nk_s = 6.0\n", "line 3"),
    "bool_scalar.toml": ("[params]\nk_s = true\n", "k_s"),
    "string_vector.json": (json.dumps({"params": {"rho_0": ["0.5"] * 3}}), "rho_0"),
    "matrix_wrong.toml": ("[params]\ntheta_a_min = [[1, 2], [3]]\n", "theta_a_min"),
    "not_utf8.toml": ("[params]\nk_s = '\udcff'\n", "utf-8"),
    "nan_gain.json": (json.dumps({"params": {"k_s": "nan"}}), "k_s"),
    "table_as_model.toml": ("model = 3\n", "model"),
}


def write(tmp: Path, name: str, text: str) -> Path:
    path = tmp / name
    path.write_bytes(text.encode("utf-8", errors="surrogateescape"))
    return path


@pytest.mark.parametrize("name", sorted(CORPUS))
@pytest.mark.parametrize("command", ["check", "simulate"])
def test_a_bad_file_is_one_line_naming_file_and_field(tmp_path: Path, name: str, command: str) -> None:
    text, field = CORPUS[name]
    path = write(tmp_path, name, text)
    args = (
        ["params", "check", str(path)] if command == "check" else ["simulate", "--params", str(path), "--no-progress"]
    )
    r = cli(*args, cwd=tmp_path)
    assert r.returncode == 2, r.stderr[-3000:]
    assert "Traceback" not in r.stderr, r.stderr[-3000:]
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr[:3000]
    line = lines[0]
    assert len(line) <= MAX_LINE, line[:500]
    assert name in line and field in line, line


def test_a_good_file_still_passes(tmp_path: Path) -> None:
    # The corpus's ablation: the limits do not refuse the files the project writes.
    for fmt in ("toml", "json"):
        r = cli("params", "dump", "--format", fmt, cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        path = write(tmp_path, f"dump.{fmt}", r.stdout)
        c = cli("params", "check", str(path), cwd=tmp_path)
        assert c.returncode == 0 and "ok" in c.stdout, c.stderr
        assert load_params(path).params == omrctl.Params.recommended(1)


def test_json_duplicate_keys_are_refused_in_the_library_too(tmp_path: Path) -> None:
    path = write(tmp_path, "dup.json", '{"params": {"k_s": 5.0, "k_s": 6.0}}')
    with pytest.raises(ParamsFileError, match="duplicate key `k_s`"):
        load_params(path)
    load_params(write(tmp_path, "single.json", '{"params": {"k_s": 6.0}}'))


@pytest.mark.parametrize(("rate", "duration"), [("1e-9", "0.2"), ("1", "0.4"), ("2", "0.2"), ("1000", "0.0004")])
def test_simulate_refuses_a_run_of_fewer_than_two_samples(tmp_path: Path, rate: str, duration: str) -> None:
    r = cli("simulate", "--rate", rate, "--duration", duration, "--no-progress", "--no-animation", cwd=tmp_path)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "samples" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "run" / "metrics.json").exists()


def test_simulate_refuses_a_sample_interval_beyond_dt_max(tmp_path: Path) -> None:
    # 0.5 Hz: every step after the first would be rejected (dt = 2 s > dt_max = 1 s).
    r = cli("simulate", "--rate", "0.5", "--duration", "10", "--no-progress", "--no-animation", cwd=tmp_path)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "dt_max" in r.stderr and "--rate" in r.stderr and "Traceback" not in r.stderr


def test_simulate_runs_two_samples(tmp_path: Path) -> None:
    # The ablation: the shortest accepted run writes finite metrics.
    r = cli("simulate", "--rate", "1000", "--duration", "0.001", "--no-progress", "--no-animation", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert "NaN" not in json.dumps(metrics)
