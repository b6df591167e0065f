"""PNG figures mirroring the paper's Section 4 (Figures 3-8).

Figures are drawn on :class:`matplotlib.figure.Figure` objects rendered by the Agg
canvas directly, so importing this module never selects or changes the global
pyplot backend and works headless.  matplotlib is the optional extra ``omrctl[plot]``;
without it, importing this module raises an error that says so.

* Figure 3 -- x-y trajectory vs. the reference circle (Case 1).
* Figures 4 / 7 -- tracking errors e_i(t) (13) with the funnel +-rho_i(t) (15),
  black dashed (Case 1 / Case 2).
* Figure 5 -- smooth switching signal varrho(t) (32) (Case 1).
* Figures 6 / 8 -- control effort u_i(t) (30) (Case 1 / Case 2).

Beyond the paper's figures (``omrctl reproduce`` writes them too):

* :func:`plot_switches` -- varrho(t) of several runs, e.g. the paper's law started at the
  model, which reproduces the order Section 4 describes for Figure 5.
* :func:`plot_learning` -- what the adaptation learns: eta_hat against the true eta (24)
  per axis, and the relative error of B_hat = Y_a^T theta_hat_a, for several runs.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..loop import SimResult
from ._plotting import new_figure, require_matplotlib, save_figure

require_matplotlib("omrctl.view.plots")

__all__ = [
    "plot_trajectory",
    "plot_errors",
    "plot_switch",
    "plot_control",
    "plot_switches",
    "plot_learning",
    "paper_figures",
]

_ERR_LABELS = (r"$e_1 = x_p - x_d$ [m]", r"$e_2 = y_p - y_d$ [m]", r"$e_3 = \theta - \theta_d$ [rad]")
_U_LABELS = (r"$u_1$ [V]", r"$u_2$ [V]", r"$u_3$ [V]")


def _new_figure(width: float, height: float) -> Any:
    return new_figure(width, height, what="omrctl.view.plots")


def _as_list(results: SimResult | Sequence[SimResult]) -> list[SimResult]:
    return [results] if isinstance(results, SimResult) else list(results)


def _name(res: SimResult, i: int) -> str:
    return res.label or f"run {i + 1}"


def plot_trajectory(
    results: SimResult | Sequence[SimResult],
    path: str | Path,
    *,
    title: str = "Trajectory of the mobile robot vs. reference",
    dpi: int = 150,
) -> Path:
    """Figure 3: actual x-y path of each run against the reference (dashed black)."""
    runs = _as_list(results)
    fig = _new_figure(6.0, 6.0)
    ax = fig.add_subplot(1, 1, 1)
    ref = runs[0]
    ax.plot(ref.xi_d[:, 0], ref.xi_d[:, 1], "k--", lw=1.2, label="reference $\\xi_d$")
    for i, res in enumerate(runs):
        (line,) = ax.plot(res.xi[:, 0], res.xi[:, 1], lw=1.4, label=f"actual ({_name(res, i)})")
        ax.plot(res.xi[0, 0], res.xi[0, 1], "o", color=line.get_color(), ms=5)
    ax.plot(ref.xi_d[0, 0], ref.xi_d[0, 1], "ks", ms=5, label="start of reference")
    ax.set_xlabel("$x_p$ [m]")
    ax.set_ylabel("$y_p$ [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title)
    return save_figure(fig, path, dpi)


def plot_errors(
    result: SimResult,
    path: str | Path,
    *,
    title: str = "Tracking errors under prescribed performance",
    dpi: int = 150,
) -> Path:
    """Figures 4 / 7: e_i(t) = xi_i - xi_d,i with +-rho_i(t) dashed black, 3 stacked axes."""
    fig = _new_figure(7.0, 7.0)
    axes = fig.subplots(3, 1, sharex=True)
    e = result.tracking_error
    for i, ax in enumerate(axes):
        ax.plot(result.t, e[:, i], lw=1.2, label=f"$e_{i + 1}$")
        ax.plot(result.t, result.rho[:, i], "k--", lw=1.0, label=rf"$\pm\rho_{i + 1}$")
        ax.plot(result.t, -result.rho[:, i], "k--", lw=1.0)
        ax.set_ylabel(_ERR_LABELS[i])
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time $t$ [s]")
    fig.suptitle(title)
    return save_figure(fig, path, dpi)


def plot_switch(
    result: SimResult,
    path: str | Path,
    *,
    title: str = r"Switching signal $\varrho(t)$",
    dpi: int = 150,
) -> Path:
    """Figure 5: the smooth switching function varrho of (32) vs. time."""
    fig = _new_figure(7.0, 3.5)
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(result.t, result.switch, lw=1.2)
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel("time $t$ [s]")
    ax.set_ylabel(r"$\varrho$ [-]")
    ax.grid(True, alpha=0.3)
    ax.set_title(title)
    return save_figure(fig, path, dpi)


def plot_control(
    result: SimResult,
    path: str | Path,
    *,
    title: str = "Control effort",
    dpi: int = 150,
) -> Path:
    """Figures 6 / 8: wheel voltages u_i(t) of (30), 3 stacked axes."""
    fig = _new_figure(7.0, 7.0)
    axes = fig.subplots(3, 1, sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(result.t, result.u[:, i], lw=1.0)
        ax.set_ylabel(_U_LABELS[i])
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time $t$ [s]")
    fig.suptitle(title)
    return save_figure(fig, path, dpi)


def plot_switches(
    results: Sequence[SimResult],
    path: str | Path,
    *,
    title: str = r"Switching signal $\varrho(t)$",
    dpi: int = 150,
) -> Path:
    """varrho(t) of (32) for several runs on one axis."""
    fig = _new_figure(7.0, 3.5)
    ax = fig.add_subplot(1, 1, 1)
    for i, res in enumerate(results):
        ax.plot(res.t, res.switch, lw=1.2, label=_name(res, i))
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel("time $t$ [s]")
    ax.set_ylabel(r"$\varrho$ [-]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    return save_figure(fig, path, dpi)


def plot_learning(
    traces: Sequence[Any],
    path: str | Path,
    *,
    title: str = "What the adaptation learns",
    dpi: int = 150,
) -> Path:
    """For each trace (attributes ``label``, ``t``, ``eta_hat`` (m, 3), ``eta`` (m, 3),
    ``b_rel_error`` (m,); :class:`omrctl.studies.reproduce.LearningTrace`): eta_hat against the
    true eta per axis (one row of axes per trace), and the relative error of B_hat."""
    fig = _new_figure(10.0, 2.6 * len(traces) + 2.6)
    n = len(traces)
    axes = fig.subplots(n + 1, 3, squeeze=False)
    names = (r"$\eta_1$ [m/s$^2$]", r"$\eta_2$ [m/s$^2$]", r"$\eta_3$ [rad/s$^2$]")
    for r, tr in enumerate(traces):
        for i in range(3):
            ax = axes[r][i]
            ax.plot(tr.t, tr.eta[:, i], "k", lw=1.0, label=r"true $\eta$")
            ax.plot(tr.t, tr.eta_hat[:, i], lw=1.0, label=r"$\hat\eta$")
            ax.set_ylabel(names[i], fontsize=8)
            ax.set_xlabel("time $t$ [s]", fontsize=8)
            ax.grid(True, alpha=0.3)
            if i == 0:
                ax.set_title(tr.label, fontsize=9, loc="left")
        axes[r][0].legend(fontsize=7)
    gs = axes[n][0].get_gridspec()
    for ax in axes[n]:
        ax.remove()
    ax = fig.add_subplot(gs[n, :])
    for tr in traces:
        ax.semilogy(tr.t, tr.b_rel_error, lw=1.2, label=tr.label)
    ax.set_xlabel("time $t$ [s]")
    ax.set_ylabel(r"$\|\hat B - B\|_F / \|B\|_F$")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle(title)
    return save_figure(fig, path, dpi)


def paper_figures(case1: SimResult, case2: SimResult, out_dir: str | Path, *, dpi: int = 150) -> list[Path]:
    """Write fig3.png ... fig8.png in ``out_dir`` for Section 4's two cases.

    Case 1: rho_inf = 0.05, alpha_0 = 0.5; Case 2: rho_inf = 0.02, alpha_0 = 1.0.
    Returns the paths in figure order.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [
        plot_trajectory(
            case1, out / "fig3.png", title="Fig. 3: actual trajectory following a circle (Case 1)", dpi=dpi
        ),
        plot_errors(case1, out / "fig4.png", title="Fig. 4: tracking errors under PPC (Case 1)", dpi=dpi),
        plot_switch(case1, out / "fig5.png", title=r"Fig. 5: switching signal $\varrho$ (Case 1)", dpi=dpi),
        plot_control(case1, out / "fig6.png", title="Fig. 6: control effort (Case 1)", dpi=dpi),
        plot_errors(case2, out / "fig7.png", title="Fig. 7: tracking errors under PPC (Case 2)", dpi=dpi),
        plot_control(case2, out / "fig8.png", title="Fig. 8: control effort (Case 2)", dpi=dpi),
    ]
