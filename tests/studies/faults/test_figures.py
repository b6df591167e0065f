"""omrctl.studies.faults.figures: the fault figures, drawn from short runs; what each panel
says is read off the figure before it is saved."""

from __future__ import annotations

import importlib
import struct
from pathlib import Path
from typing import Any

import pytest

from omrctl.studies import faults

pytest.importorskip("matplotlib")
figures = importlib.import_module("omrctl.studies.faults.figures")
T_F, DURATION = 1.0, 3.0


def _size(png: Path) -> tuple[int, int]:
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


@pytest.fixture
def drawn(monkeypatch: pytest.MonkeyPatch) -> list[tuple[Any, Path, int]]:
    """The figures as they would be saved, with their path and resolution; the first one
    drawn is written as usual, the others are not rendered (rendering is the slow part)."""
    out: list[tuple[Any, Path, int]] = []
    save = figures.save_figure

    def keep(fig: Any, path: Path, dpi: int) -> Path:
        out.append((fig, path, dpi))
        return save(fig, path, dpi) if len(out) == 1 else path  # type: ignore[no-any-return]

    monkeypatch.setattr(figures, "save_figure", keep)
    return out


def test_the_restart_figure_says_whether_the_warm_restart_is_identical(
    drawn: list[tuple[Any, Path, int]], tmp_path: Path
) -> None:
    nominal = faults.run(None, duration=DURATION)
    warm = faults.run(faults.Restart(t_f=T_F), duration=DURATION)
    cold = faults.run(faults.cold_restart(T_F), duration=DURATION)
    s_cold = faults.summarise(cold, nominal, 12.0, tail=1.0)
    figures.plot_restart(nominal, warm, cold, s_cold, tmp_path / "restart.png")
    assert _size(tmp_path / "restart.png") == (1100, 1100)  # 10 x 10 in at 110 dpi
    fig = drawn[-1][0]
    assert len(fig.axes) == 5
    assert fig.axes[1].texts[0].get_text().startswith("bitwise identical")
    assert f"peak |u| {s_cold['peak_u']:.2f} V" in fig._suptitle.get_text()
    figures.plot_restart(nominal, cold, cold, s_cold, tmp_path / "not.png")  # the cold run is not identical
    assert drawn[-1][0].axes[1].texts[0].get_text() == "NOT identical"
    assert not (tmp_path / "not.png").exists()


def test_a_fault_figure_has_a_column_per_preset_with_its_verdict(
    drawn: list[tuple[Any, Path, int]], tmp_path: Path
) -> None:
    traces, nominals, summaries = {}, {}, {}
    for preset, make in faults.PRESETS.items():
        params = make()
        nominals[preset] = faults.run(None, duration=DURATION, params=params)
        traces[preset] = faults.run(faults.Push(t_f=T_F, force=400.0), duration=DURATION, params=params)
        summaries[preset] = faults.summarise(traces[preset], nominals[preset], 12.0, tail=1.0)
        summaries[preset] |= {"duration_after": DURATION - T_F, "tail": 1.0, "snapshot_rejected": None,
                              "rejected": 0, "intact": True}  # fmt: skip
    figures.plot_presets(traces, nominals, summaries, tmp_path / "push.png")
    fig, path, dpi = drawn[-1]
    assert path == tmp_path / "push.png" and dpi == 100 and tuple(fig.get_size_inches()) == (12.0, 7.2)
    grid = [a for a in fig.axes if a.get_subplotspec() is not None and a.get_label() != "twin"]
    titles = [a.get_title() for a in fig.axes if a.get_title()]
    for preset, s in summaries.items():
        assert f"{preset}: peak |e|/ρ {s['peak_ratio']:.3g}; {faults.verdict(s).replace('**', '')}" in titles
    assert fig._suptitle.get_text() == traces["paper"].title
    left = fig.axes[0]  # e/ρ of the paper preset: symlog once the error went past twice the funnel
    assert summaries["paper"]["peak_ratio"] > 2.0 and left.get_yscale() == "symlog"
    assert len(grid) >= 6
