"""The fault figures (matplotlib: the ``plot`` extra)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ...view._plotting import new_figure, save_figure
from .runs import Trace, identical, verdict

__all__ = ["plot_presets", "plot_restart"]


def _fig(rows: int, height: float = 2.3) -> tuple[Any, Any]:
    fig = new_figure(10, height * rows, what="the fault figures")
    return fig, fig.subplots(rows, 1, sharex=True)


AXES = ("x_p", "y_p", "θ")
COLORS = ("C0", "C1", "C2")


def _window(a: Any, tr: Trace) -> None:
    tf = tr.fault.t_f
    if tr.fault.length > 0:
        a.axvspan(tf, tf + tr.fault.length, color="r", alpha=0.12, lw=0)
    else:
        a.axvline(tf, color="r", alpha=0.5, lw=1)
    a.grid(alpha=0.3)


def _verdict_line(s: dict[str, Any]) -> str:
    return f"peak |e|/ρ {s['peak_ratio']:.3g}; {verdict(s).replace('**', '')}"


def plot_presets(
    traces: dict[str, Trace],
    nominals: dict[str, Trace],
    summaries: dict[str, dict[str, Any]],
    path: Path,
    before: float = 1.0,
    after: float = 6.0,
) -> None:
    """One fault with each preset (a column each): e_i/rho_i, u (commanded and at the
    wheel), max|e| against the nominal run with varrho, around the fault."""
    first = next(iter(traces.values()))
    tf = first.fault.t_f
    fig = new_figure(12, 7.2, what="the fault figures")
    ax = fig.subplots(3, len(traces), sharex=True, squeeze=False)
    for c, (preset, tr) in enumerate(traces.items()):
        nom, s = nominals[preset], summaries[preset]
        m = (tr.t >= tf - before) & (tr.t <= tf + after)
        t = tr.t[m]
        for a in ax[:, c]:
            _window(a, tr)
        for i in range(3):
            ax[0, c].plot(t, tr.e[m, i] / tr.rho[m, i], COLORS[i], lw=1, label=f"e/ρ {AXES[i]}")
        for y in (1.0, -1.0):
            ax[0, c].axhline(y, color="k", ls="--", lw=0.8)
        if s["peak_ratio"] > 2.0:
            ax[0, c].set_yscale("symlog", linthresh=1.0)
        ax[0, c].legend(loc="upper right", fontsize=7, ncol=3)
        ax[0, c].set_title(f"{preset}: {_verdict_line(s)}", fontsize=8)
        for i in range(3):
            ax[1, c].plot(t, tr.u[m, i], COLORS[i], lw=0.8, label=f"u_{i + 1} commanded")
            if not np.array_equal(tr.u[m, i], tr.u_plant[m, i], equal_nan=True):
                ax[1, c].plot(t, tr.u_plant[m, i], COLORS[i], lw=1.2, ls="--", label=f"u_{i + 1} at the wheel")
        ax[1, c].legend(loc="upper right", fontsize=6, ncol=3)
        ax[2, c].plot(t, np.abs(tr.e[m]).max(axis=1), "k", lw=0.8, label="max|e|")
        ax[2, c].plot(t, np.abs(nom.e[m]).max(axis=1), "0.6", lw=0.8, ls=":", label="nominal")
        ax[2, c].plot(t, tr.rho[m, 0], "k--", lw=0.6, label="ρ_1")
        ax[2, c].set_yscale("log")
        tw = ax[2, c].twinx()
        tw.plot(t, tr.switch[m], "C4", lw=0.6, alpha=0.6, label="ϱ (right)")
        tw.set_ylim(-0.05, 1.05)
        h1, l1 = ax[2, c].get_legend_handles_labels()
        h2, l2 = tw.get_legend_handles_labels()
        ax[2, c].legend(h1 + h2, l1 + l2, loc="upper right", fontsize=7, ncol=4)
        ax[2, c].set_xlabel("t [s]")
    ax[0, 0].set_ylabel("e_i / ρ_i")
    ax[1, 0].set_ylabel("u [V]")
    ax[2, 0].set_ylabel("max_i |e_i| [m, rad]")
    fig.suptitle(first.title, fontsize=10)
    save_figure(fig, path, 100)


def plot_restart(nominal: Trace, warm: Trace, cold: Trace, s_cold: dict[str, Any], path: Path) -> None:
    """The warm restart against the uninterrupted run, and the cold restart."""
    tf = warm.fault.t_f
    m = (nominal.t >= tf - 1.0) & (nominal.t <= tf + 8.0)
    t = nominal.t[m]
    fig, ax = _fig(5, height=2.0)
    for a in ax:
        a.axvline(tf, color="r", alpha=0.5, lw=1)
        a.grid(alpha=0.3)
    for i in range(3):
        ax[0].plot(t, nominal.e[m, i], COLORS[i], lw=2.5, alpha=0.35, label=f"uninterrupted {AXES[i]}")
        ax[0].plot(t, warm.e[m, i], COLORS[i], lw=0.8, ls="--", label=f"warm restart {AXES[i]}")
    ax[0].set_ylabel("e [m, rad]")
    ax[0].legend(loc="upper right", fontsize=7, ncol=3)
    diff = np.abs(warm.u - nominal.u).max(axis=1)[m]
    ax[1].plot(t, diff, "k", lw=1)
    ax[1].set_ylabel("max|Δu|, warm vs\nuninterrupted [V]")
    ax[1].set_ylim(-1, 1)
    ax[1].text(
        0.01,
        0.75,
        "bitwise identical: every recorded signal equal, Δ = 0 exactly"
        if identical(nominal, warm)
        else "NOT identical",
        transform=ax[1].transAxes,
        fontsize=8,
    )
    for i in range(3):
        ax[2].plot(t, cold.e[m, i], COLORS[i], lw=1, label=f"cold restart {AXES[i]}")
        ax[2].plot(t, nominal.e[m, i], COLORS[i], lw=0.6, ls=":")
    ax[2].set_ylabel("e [m, rad]")
    ax[2].legend(loc="upper right", fontsize=7, ncol=3, title="dotted: uninterrupted", title_fontsize=7)
    ax[3].plot(t, cold.rho[m, 0], "k", lw=1, label="ρ, cold restart")
    ax[3].plot(t, nominal.rho[m, 0], "0.5", lw=1, ls=":", label="ρ, uninterrupted")
    ax[3].set_ylabel("ρ [m, rad]")
    ax[3].legend(loc="upper right", fontsize=7)
    for i in range(3):
        ax[4].plot(t, cold.u[m, i], COLORS[i], lw=0.8, label=f"u_{i + 1} cold")
        ax[4].plot(t, nominal.u[m, i], COLORS[i], lw=0.6, ls=":")
    ax[4].set_ylabel("u [V]")
    ax[4].set_xlabel("t [s]")
    ax[4].legend(loc="upper right", fontsize=7, ncol=3)
    fig.suptitle(
        f"Restart at t = {tf:g} s. Warm (snapshot → pickle → new Controller → restore): "
        f"bitwise identical to the uninterrupted run.\nCold (new Controller, no restore): "
        f"the funnel restarts at ρ_0 and the estimates at ϑ̂(0); peak |u| "
        f"{s_cold['peak_u']:.2f} V, tail max|e| {s_cold['tail_e']:.2e} "
        f"(uninterrupted {s_cold['nominal_tail_e']:.2e})",
        fontsize=9,
    )
    save_figure(fig, path, 110)
