"""The progress bar (omrctl.core.progress), alone and in a closed-loop run."""

from __future__ import annotations

import io

import pytest

from omrctl.core.progress import Progress, format_seconds
from omrctl.loop import simulate
from tests.dummy_controller import ComputedTorquePD


def test_progress_bar_modes(capsys: pytest.CaptureFixture[str]) -> None:
    buf = io.StringIO()
    bar = Progress(1000, enabled=True, stream=buf, refresh=0.0)
    for k in range(0, 1001, 100):
        bar.update(k)
    bar.close()
    out = buf.getvalue()
    assert "100.0%" in out and "ETA" in out and out.endswith("\n")

    quiet = io.StringIO()  # not a TTY -> automatic mode stays silent
    bar = Progress(1000, enabled=None, stream=quiet)
    assert bar.next_check > 1000
    bar.update(500)
    bar.close()
    assert quiet.getvalue() == ""

    off = io.StringIO()
    bar = Progress(10, enabled=False, stream=off)
    bar.update(5)
    bar.close()
    assert off.getvalue() == ""
    assert format_seconds(75.2) == "1:15" and format_seconds(3725) == "1:02:05"

    simulate(ComputedTorquePD(), duration=0.2, rate_hz=1000.0, progress=True)
    assert "100.0%" in capsys.readouterr().err
    simulate(ComputedTorquePD(), duration=0.2, rate_hz=1000.0)
    assert capsys.readouterr().err == ""
