"""omrctl.view._plotting: matplotlib on demand, on its own Agg canvas (the global pyplot
backend untouched), and the ``plot`` extra named where it is missing."""

from __future__ import annotations

import struct
import subprocess
import sys
from pathlib import Path

import pytest

from omrctl.view._plotting import PLOT_EXTRA, new_figure, require_matplotlib, save_figure

pytest.importorskip("matplotlib")


def test_a_figure_is_drawn_and_saved_without_choosing_a_backend(tmp_path: Path) -> None:
    code = (
        "import matplotlib; before = matplotlib.get_backend()\n"
        "from omrctl.view._plotting import new_figure, save_figure\n"
        "fig = new_figure(2.0, 1.5)\n"
        "fig.add_subplot(1, 1, 1).plot([0, 1], [1, 0])\n"
        f"save_figure(fig, {str(tmp_path / 'a' / 'b.png')!r}, 40)\n"
        "print(matplotlib.get_backend() == before)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["True"]  # the backend as it was
    data = (tmp_path / "a" / "b.png").read_bytes()  # the directory was created
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and struct.unpack(">II", data[16:24]) == (80, 60)


def test_the_figure_has_constrained_layout_and_save_returns_the_path(tmp_path: Path) -> None:
    fig = new_figure(3.0, 2.0)
    assert tuple(fig.get_size_inches()) == (3.0, 2.0) and fig.get_layout_engine() is not None
    assert save_figure(fig, str(tmp_path / "f.png"), 10) == tmp_path / "f.png"


def test_without_matplotlib_the_error_names_what_needed_it_and_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(ModuleNotFoundError, match="the report's plots needs matplotlib") as info:
        require_matplotlib("the report's plots")
    assert PLOT_EXTRA in str(info.value) and PLOT_EXTRA == "pip install 'omrctl[plot]'"
    with pytest.raises(ModuleNotFoundError, match="optional extra 'plot'"):
        new_figure(1.0, 1.0, what="x")


def test_plotting_without_matplotlib_names_the_extra(tmp_path: Path) -> None:
    block = "import sys; sys.modules['matplotlib'] = None\n"
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            block + "from omrctl.app.cli import main; "
            f"sys.exit(main(['reproduce', '--out', {str(tmp_path)!r}, '--rates', '']))",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and "omrctl[plot]" in proc.stderr, proc.stderr
    proc = subprocess.run(
        [sys.executable, "-c", block + "import omrctl.view.plots"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode != 0 and "omrctl[plot]" in proc.stderr
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            block + "import omrctl, omrctl.studies.eval, omrctl.studies.faults; "
            "print(omrctl.simulate(omrctl.Controller(omrctl.Params.paper(1)), duration=0.1).completed)",
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0 and proc.stdout.strip() == "True", proc.stderr
