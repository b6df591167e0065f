"""`omrctl identify` (omrctl.app.identify_cli): plan -> simulate --play -> fit, and refusals in one line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from omrctl.loop.log import read_log, read_profile
from tests.identify_helpers import _run


def test_plan_play_fit_from_the_command_line(tmp_path: Path) -> None:
    (tmp_path / "robot.toml").write_text(
        "[model]\nm = 6.0\nJ = 0.21\nr = 0.04\nl = 0.25\na = [0.15, 0.12, 0.18]\nb = [0.006, 0.009, 0.005]\n"
    )
    p = _run("identify", "plan", "--params", str(tmp_path / "robot.toml"), "--duration", "6", "--band", "0.5,3",
             "--out", str(tmp_path / "plan.csv"))  # fmt: skip
    assert p.returncode == 0, p.stderr
    s = _run("simulate", "--params", str(tmp_path / "robot.toml"), "--play", str(tmp_path / "plan.csv"),
             "--out", str(tmp_path / "run"), "--no-animation", "--no-progress")  # fmt: skip
    assert s.returncode == 0, s.stderr
    _, u, meta = read_profile(tmp_path / "plan.csv")
    log = read_log(tmp_path / "run" / "log.csv")
    assert meta["band_hz"] == "0.5-3" and log.reference is None and not log.outputs
    np.testing.assert_allclose(log.u, u[: log.n], atol=1e-9)
    f = _run("identify", "fit", str(tmp_path / "run" / "log.csv"), "--r", "0.04", "--l", "0.25", "--m", "6",
             "--bootstrap", "20", "--figure", str(tmp_path / "fit.png"))  # fmt: skip
    assert f.returncode == 0, f.stderr
    assert (tmp_path / "fit.png").stat().st_size > 0 and "[model]" in f.stdout


def test_plan_refuses_impossible_settings_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from omrctl.app.cli import main

    out = ["--out", str(tmp_path / "p.csv")]
    assert main(["identify", "plan", "--band", "3,1", *out]) == 2
    assert "band must satisfy 0 < f_lo < f_hi" in capsys.readouterr().err
    assert main(["identify", "plan", "--radius", "0.0001", *out]) == 2
    assert "no safe amplitude" in capsys.readouterr().err
    assert not (tmp_path / "p.csv").exists()
    assert main(["identify", "plan", *out]) == 0
    assert main(["identify", "fit", out[1], "--r", "0.05", "--l", "0.4", "--m", "10"]) == 2
    assert "a voltage profile" in capsys.readouterr().err
