"""The evaluation report's plots (matplotlib: the ``plot`` extra)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ...view._plotting import new_figure, save_figure
from .runner import Evaluation, push_force
from .spec import CONTROLLERS, EXTRA_CONTROLLERS, MAIN_CONTROLLERS, SCENARIOS, conditions, plant_conditions
from .stats import stats
from .tables import label

__all__ = ["plot_boxplots", "plot_success", "plot_rate_sweep", "plot_push_sweep", "plot_traces", "plot_tuning"]


_COLOURS = {
    "paper": "C0",
    "recommended": "C8",
    "rec_no_adapt": "goldenrod",
    "rec_no_fuzzy": "teal",
    "rec_no_composite": "orchid",
    "literal": "C7",
    "no_composite": "C1",
    "no_pp": "C2",
    "no_switch": "C3",
    "no_fuzzy": "C9",
    "pid": "C4",
    "ct": "C5",
    "ct_no_eta": "C6",
}


_MARKERS = {
    "paper": "o",
    "recommended": "d",
    "rec_no_adapt": "<",
    "rec_no_fuzzy": ">",
    "rec_no_composite": "X",
    "literal": "x",
    "no_composite": "s",
    "no_pp": "^",
    "no_switch": "v",
    "no_fuzzy": "D",
    "pid": "P",
    "ct": "*",
    "ct_no_eta": "h",
}


def _style(key: str) -> dict[str, Any]:
    """Colour, marker and dash of a controller's curve (dashed for the ablations, so that
    curves lying on top of the presets' stay visible)."""
    dashed = key not in ("paper", "recommended", "pid", "ct")
    return {
        "color": _COLOURS[key],
        "marker": _MARKERS[key],
        "ms": 4,
        "mfc": "none",
        "ls": "--" if dashed else "-",
        "lw": 1.2,
        "label": key,
    }


def _figure(width: float, height: float) -> Any:
    return new_figure(width, height, what="the evaluation report's plots")


def plot_boxplots(ev: Evaluation, path: Path, condition: str, dpi: int, group: str = "main") -> Path | None:
    """max |e|/ρ and IAE over the Monte Carlo runs, one column per scenario."""
    scen = [s for s in SCENARIOS if ev.main(s, condition, group) is not None]
    if not scen:
        return None
    fig = _figure(4.2 * len(scen), 7.5)
    axes = fig.subplots(2, len(scen), squeeze=False)
    for j, sc in enumerate(scen):
        jr = ev.main(sc, condition, group)
        assert jr is not None
        keys = list(jr.runs)
        for i, (metric, ylabel) in enumerate((("max_ratio", "max |e|/ρ"), ("iae", "IAE (sum of axes)"))):
            ax = axes[i][j]
            data, labels = [], []
            for key in keys:
                m = jr.runs[key].metrics
                comp = m["completed"] > 0.5
                v = m[metric][comp]
                data.append(v if v.size else np.array([np.nan]))
                labels.append(f"{key}\n{int(comp.sum())}/{comp.size}")
            bp = ax.boxplot(data, patch_artist=True, showfliers=True, flierprops={"markersize": 2})
            for patch, key in zip(bp["boxes"], keys, strict=True):
                patch.set_facecolor(_COLOURS[key])
                patch.set_alpha(0.6)
            ax.set_xticks(range(1, len(keys) + 1), labels, rotation=60, fontsize=7)
            ax.set_yscale("log")
            ax.grid(True, axis="y", alpha=0.3)
            if metric == "max_ratio":
                ax.axhline(1.0, color="k", ls="--", lw=0.8)
                ax.set_title(SCENARIOS[sc].label)
            if j == 0:
                ax.set_ylabel(ylabel)
    cond_label = (conditions(ev.config.duration) if group == "main" else plant_conditions())[condition].label
    fig.suptitle(f"Monte Carlo, {cond_label} (completed runs; label: key, completed/runs)")
    return save_figure(fig, path, dpi)


def plot_success(ev: Evaluation, path: Path, dpi: int) -> Path:
    """Success-rate heat maps, controllers × conditions, one per scenario."""
    conds = conditions(ev.config.duration)
    scen = list(ev.config.scenarios)
    keys = list(MAIN_CONTROLLERS + EXTRA_CONTROLLERS)
    fig = _figure(5.0 * min(2, len(scen)), 4.2 * math.ceil(len(scen) / 2))
    axes = fig.subplots(math.ceil(len(scen) / 2), min(2, len(scen)), squeeze=False)
    for idx, sc in enumerate(scen):
        ax = axes[idx // 2][idx % 2]
        cols = [c for c in conds.values() if ev.main(sc, c.key) is not None]
        grid = np.full((len(keys), len(cols)), np.nan)
        for j, c in enumerate(cols):
            jr = ev.main(sc, c.key)
            assert jr is not None
            for i, key in enumerate(keys):
                if key in jr.runs:
                    grid[i, j] = 100.0 * float(jr.runs[key].metrics["success"].mean())
        ax.imshow(grid, cmap="RdYlGn", vmin=0.0, vmax=100.0, aspect="auto")
        for i in range(len(keys)):
            for j in range(len(cols)):
                if not math.isnan(grid[i, j]):
                    ax.text(j, i, f"{grid[i, j]:.0f}", ha="center", va="center", fontsize=7)
        ax.set_xticks(range(len(cols)), [c.key for c in cols], rotation=30, fontsize=8)
        ax.set_yticks(range(len(keys)), keys, fontsize=8)
        ax.set_title(f"{SCENARIOS[sc].label}: success rate [%]")
    for idx in range(len(scen), axes.shape[0] * axes.shape[1]):
        axes[idx // 2][idx % 2].set_visible(False)
    return save_figure(fig, path, dpi)


def plot_rate_sweep(ev: Evaluation, path: Path, dpi: int) -> Path | None:
    """Success rate and tail error against the control rate, one row per scenario."""
    scen = [s for s in ev.config.sweep_scenarios if ev.sweep(s)]
    if not scen:
        return None
    fig = _figure(11.0, 3.8 * len(scen))
    axes = fig.subplots(len(scen), 2, squeeze=False)
    for i, sc in enumerate(scen):
        jobs = ev.sweep(sc)
        rates = np.array([j.job.rate_hz for j in jobs])
        for key in MAIN_CONTROLLERS:
            succ = [100.0 * float(j.runs[key].metrics["success"].mean()) for j in jobs]
            med, lo, hi = [], [], []
            for j in jobs:
                st = stats(j.runs[key].metrics["tail_max_e"][j.runs[key].metrics["completed"] > 0.5])
                med.append(np.nan if st is None else st["median"])
                lo.append(np.nan if st is None else st["q1"])
                hi.append(np.nan if st is None else st["q3"])
            axes[i][0].plot(rates, succ, **_style(key))
            axes[i][1].plot(rates, med, **_style(key))
            axes[i][1].fill_between(rates, lo, hi, color=_COLOURS[key], alpha=0.12)
        rho_inf = float(min(SCENARIOS[sc].funnel.rho_inf))
        axes[i][1].axhline(rho_inf, color="k", ls="--", lw=0.8, label="ρ∞")
        for ax in axes[i]:
            ax.set_xscale("log")
            ax.grid(True, alpha=0.3)
            ax.set_xlabel("control rate [Hz]")
        axes[i][1].set_yscale("log")
        axes[i][0].set_ylabel("success rate [%]")
        axes[i][1].set_ylabel("tail max |e| (median, IQR)")
        axes[i][0].set_title(f"{SCENARIOS[sc].label}, ±30 % plant: funnel held")
        axes[i][1].set_title(f"{SCENARIOS[sc].label}: error in the last {ev.config.tail_window:g} s")
    axes[0][1].legend(fontsize=7, ncol=2)
    return save_figure(fig, path, dpi)


def plot_push_sweep(ev: Evaluation, path: Path, dpi: int) -> Path | None:
    """Success rate against push force, and run 0's max |e_i|/ρ_i around each push."""
    jobs = ev.pushes()
    if not jobs:
        return None
    forces = np.array([push_force(j.job) for j in jobs])
    shown = ("paper", "recommended", "pid", "ct")
    fig = _figure(13.0, 7.0)
    axes = fig.subplots(2, 3)
    ax0 = axes[0][0]
    for key in MAIN_CONTROLLERS:
        succ = [100.0 * float(j.runs[key].metrics["success"].mean()) for j in jobs]
        ax0.plot(forces, succ, **_style(key))
    ax0.set_xlabel("push force [N] (0.2 s along x_p)")
    ax0.set_ylabel("success rate [%]")
    ax0.set_title("funnel held through the push")
    ax0.grid(True, alpha=0.3)
    ax0.legend(fontsize=7)
    t_push = jobs[0].job.condition.push.start if jobs[0].job.condition.push else 0.0
    cmap = [f"C{i}" for i in range(len(jobs))]
    flat = [axes[0][1], axes[0][2], axes[1][0], axes[1][1]]
    for ax, key in zip(flat, shown, strict=True):
        for c, j in zip(cmap, jobs, strict=True):
            tr = j.runs[key].trace
            if tr is None or tr.t.size == 0:
                continue
            w = (tr.t >= t_push - 0.5) & (tr.t <= t_push + 3.0)
            ratio = (np.abs(tr.e[w]) / tr.rho[w]).max(axis=1)
            ax.plot(tr.t[w] - t_push, ratio, color=c, lw=1.0, label=f"{push_force(j.job):g} N")
        ax.axhline(1.0, color="k", ls="--", lw=0.8)
        ax.set_yscale("log")
        ax.set_ylim(1e-2, 1e3)
        ax.set_title(f"{label(key)}: run 0")
        ax.set_xlabel("time after push onset [s]")
        ax.set_ylabel("max_i |e_i|/ρ_i")
        ax.grid(True, alpha=0.3)
    flat[0].legend(fontsize=7)
    axes[1][2].set_visible(False)
    return save_figure(fig, path, dpi)


def plot_traces(
    ev: Evaluation, path: Path, scenario: str, condition: str, dpi: int, window: tuple[float, float] | None = None
) -> Path | None:
    """Run 0 of every controller: e_1(t) and ±ρ_1(t), one panel per controller, with the
    switch ϱ(t) (grey, right axis) for the core variants.  None if the job did not run
    or kept no trace."""
    jr = ev.main(scenario, condition)
    keys = [] if jr is None else [k for k in jr.runs if jr.runs[k].trace is not None]
    if jr is None or not keys:
        return None
    ncol = 3
    nrow = math.ceil(len(keys) / ncol)
    fig = _figure(12.0, 2.6 * nrow)
    axes = fig.subplots(nrow, ncol, squeeze=False, sharex=True)
    for idx, key in enumerate(keys):
        ax = axes[idx // ncol][idx % ncol]
        tr = jr.runs[key].trace
        assert tr is not None
        w = np.ones(tr.t.size, dtype=np.bool_) if window is None else (tr.t >= window[0]) & (tr.t <= window[1])
        ax.plot(tr.t[w], tr.e[w, 0], color=_COLOURS[key], lw=1.0, label="$e_1$")
        ax.plot(tr.t[w], tr.rho[w, 0], "k--", lw=0.8)
        ax.plot(tr.t[w], -tr.rho[w, 0], "k--", lw=0.8)
        lim = 1.3 * float(np.max(tr.rho[w, 0]))
        ax.set_ylim(-lim, lim)
        if CONTROLLERS[key].kind == "core":
            twin = ax.twinx()
            twin.plot(tr.t[w], tr.switch[w], color="0.5", lw=0.8)
            twin.set_ylim(-0.05, 1.05)
            twin.tick_params(labelsize=7, colors="0.4")
        failed = jr.runs[key].metrics["completed"][0] < 0.5
        ax.set_title(label(key) + (" (failed)" if failed else ""), fontsize=9)
        ax.grid(True, alpha=0.3)
    for idx in range(len(keys), nrow * ncol):
        axes[idx // ncol][idx % ncol].set_visible(False)
    for idx in range(max(0, len(keys) - ncol), len(keys)):  # the lowest panel of each column
        axes[idx // ncol][idx % ncol].tick_params(labelbottom=True)
        axes[idx // ncol][idx % ncol].set_xlabel("t [s]")
    fig.suptitle(
        f"{SCENARIOS[scenario].label}, {jr.job.condition.label}, run 0: "
        "x-error $e_1$, the funnel ±ρ₁ (clipped to the plot) and ϱ (grey, right axis)"
    )
    return save_figure(fig, path, dpi)


def plot_tuning(ev: Evaluation, path: Path, dpi: int) -> Path:
    """The baselines' tuning curves, IAE against bandwidth, the chosen points marked."""
    fig = _figure(7.0, 4.0)
    ax = fig.add_subplot(1, 1, 1)
    for kind, key in (("pid", "pid"), ("ct", "ct")):
        t = ev.tuning[kind]
        w = np.asarray(t.omegas)
        iae = np.asarray(t.iae)
        feas = np.asarray(t.completed) & (np.asarray(t.sat_share) <= ev.config.max_sat_share)
        ax.plot(w, iae, "-", color=_COLOURS[key], lw=1.0, label=label(key))
        ax.plot(w[feas], iae[feas], "o", color=_COLOURS[key], ms=3)
        ax.plot(w[~feas], iae[~feas], "x", color=_COLOURS[key], ms=5)
        ci = int(np.argmin(np.abs(w - t.chosen)))
        ax.plot([t.chosen], [iae[ci]], "*", color="k", ms=12)
        ax.annotate(f"ω = {t.chosen:.3g}", (t.chosen, iae[ci]), textcoords="offset points", xytext=(5, 8), fontsize=8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("bandwidth ω [rad/s]")
    ax.set_ylabel("IAE, Case 1 circle, exact plant")
    ax.set_title("Baseline tuning (x: limit active too long; ★ chosen)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path, dpi)


# --------------------------------------------------------------------------- claims
