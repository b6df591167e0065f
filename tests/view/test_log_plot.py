"""`omrctl plot` (omrctl.view.log_plot) of a closed-loop log and an open-loop one."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tests.identify_helpers import ROBOT, _log, _run


def test_plot_draws_a_closed_loop_log_and_an_open_loop_one(tmp_path: Path) -> None:
    s = _run("simulate", "--rate", "200", "--duration", "1", "--out", str(tmp_path / "run"), "--no-animation",
             "--no-progress")  # fmt: skip
    assert s.returncode == 0, s.stderr
    p = _run("plot", str(tmp_path / "run" / "log.csv"), "--out", str(tmp_path / "plots"))
    assert p.returncode == 0, p.stderr
    assert {f.name for f in (tmp_path / "plots").iterdir()} == {
        "trajectory.png",
        "control.png",
        "errors.png",
        "switch.png",
    }
    t = np.arange(2001) / 1000.0
    u = np.column_stack([np.sin(3 * t), np.cos(2 * t), -np.sin(t)])
    from omrctl.loop.log import write_log

    write_log(tmp_path / "open.csv", _log(ROBOT, t, u))
    q = _run("plot", str(tmp_path / "open.csv"), "--out", str(tmp_path / "open"))
    assert q.returncode == 0, q.stderr
    assert {f.name for f in (tmp_path / "open").iterdir()} == {"trajectory.png", "control.png"}
