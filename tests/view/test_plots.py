"""The paper's figures (omrctl.view.plots) from two short closed-loop runs."""

from __future__ import annotations

from pathlib import Path

from omrctl.loop import simulate
from tests.dummy_controller import ComputedTorquePD


def test_paper_figures_are_written(tmp_path: Path) -> None:
    from omrctl.view.plots import paper_figures

    c1 = simulate(ComputedTorquePD(), duration=2.0, rate_hz=200.0, progress=False, label="case 1")
    c2 = simulate(ComputedTorquePD(kp=64.0, kd=16.0), duration=2.0, rate_hz=200.0, progress=False, label="case 2")
    paths = paper_figures(c1, c2, tmp_path / "figs", dpi=60)
    assert [p.name for p in paths] == [f"fig{i}.png" for i in range(3, 9)]
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
