"""omrctl.studies.eval.figures: each plot of the report is drawn for the jobs that ran, at
the size it is laid out for, and is left out (None, no file) for jobs that did not."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest

from omrctl.studies.eval import CONTROLLERS, Evaluation
from omrctl.studies.eval.figures import (
    _COLOURS,
    _MARKERS,
    _style,
    plot_boxplots,
    plot_push_sweep,
    plot_rate_sweep,
    plot_traces,
    plot_tuning,
)
from tests.eval_helpers import without_group

pytest.importorskip("matplotlib")
DPI = 10  # small images: the layout is what is checked, not the pixels


def _size(png: Path) -> tuple[int, int]:
    """Width and height of a PNG image (its IHDR chunk)."""
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_every_controller_has_its_own_style_and_the_ablations_are_dashed() -> None:
    assert set(_COLOURS) == set(_MARKERS) == set(CONTROLLERS)
    assert len({(_COLOURS[k], _MARKERS[k]) for k in CONTROLLERS}) == len(CONTROLLERS)
    assert {k for k in CONTROLLERS if _style(k)["ls"] == "-"} == {"paper", "recommended", "pid", "ct"}


def test_the_plots_of_what_ran_are_drawn_at_their_size(tiny_evaluation: Evaluation, tmp_path: Path) -> None:
    ev = tiny_evaluation
    box = plot_boxplots(ev, tmp_path / "box.png", "mc", DPI)
    assert box == tmp_path / "box.png" and _size(box) == (42, 75)  # one scenario: 4.2 x 7.5 in
    sweep = plot_rate_sweep(ev, tmp_path / "sweep.png", DPI)
    assert sweep is not None and _size(sweep) == (110, 38)  # one scenario row: 11 x 3.8 in
    push = plot_push_sweep(ev, tmp_path / "push.png", DPI)
    assert push is not None and push.is_file()
    traces = plot_traces(ev, tmp_path / "sub" / "traces.png", "circle1", "exact", DPI)
    assert traces is not None and _size(traces) == (120, 26 * 5)  # 13 controllers in 3 columns: 5 rows of 2.6 in
    assert _size(plot_tuning(ev, tmp_path / "tuning.png", DPI)) == (70, 40)


def test_the_plots_of_what_did_not_run_are_left_out(tiny_evaluation: Evaluation, tmp_path: Path) -> None:
    ev = tiny_evaluation
    assert plot_boxplots(ev, tmp_path / "a.png", "no_such_condition", DPI) is None
    assert plot_boxplots(ev, tmp_path / "b.png", "mc", DPI, group="mujoco") is None
    assert plot_rate_sweep(without_group(ev, "sweep"), tmp_path / "c.png", DPI) is None
    assert plot_push_sweep(without_group(ev, "push"), tmp_path / "d.png", DPI) is None
    assert plot_traces(ev, tmp_path / "e.png", "figure8", "exact", DPI) is None
    assert plot_traces(ev, tmp_path / "f.png", "circle1", "mc", DPI) is None  # ran, but kept no trace
    assert list(tmp_path.iterdir()) == []
