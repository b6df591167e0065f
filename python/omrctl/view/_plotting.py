"""matplotlib, imported on demand: it is the optional extra ``omrctl[plot]``.

Figures are drawn on :class:`matplotlib.figure.Figure` objects rendered by the Agg canvas
directly, so importing this never selects or changes the global pyplot backend and works
headless.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["PLOT_EXTRA", "require_matplotlib", "new_figure", "save_figure"]

PLOT_EXTRA = "pip install 'omrctl[plot]'"
"""The command that installs what plotting needs."""


def require_matplotlib(what: str = "plotting") -> None:
    """Raises ``ModuleNotFoundError`` naming the ``plot`` extra if matplotlib is missing."""
    try:
        import matplotlib  # noqa: F401
    except ModuleNotFoundError as exc:
        raise ModuleNotFoundError(
            f"{what} needs matplotlib, which is the optional extra 'plot' of omrctl: {PLOT_EXTRA}"
        ) from exc


def new_figure(width: float, height: float, *, what: str = "plotting") -> Any:
    """A constrained-layout figure of ``width`` x ``height`` inches on an Agg canvas."""
    require_matplotlib(what)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Any, path: str | Path, dpi: int) -> Path:
    """Writes ``fig`` to ``path`` (creating its directory) and returns the path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=dpi)
    return p
