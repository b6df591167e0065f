"""What a firmware-in-the-loop run leaves in its ``--out`` directory, as ``omrctl
simulate`` does: ``metrics.json`` (the settings, the verdict, the link counters and the
figures of merit of :mod:`omrctl.loop.metrics` from MuJoCo's true pose), ``result.npz``,
``errors.png``, ``control.png``, ``trajectory.png``, ``link.png`` (the firmware's status
bits, ``xi_ratio`` and the injected faults) and ``run.gif``; ``wire.bin`` is written by
the run itself.
"""

from __future__ import annotations

import json
import math
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ... import _omrctl
from ...core.funnel import Funnel
from ...loop import SimResult, metrics_of
from .codec import Status
from .driver import FilConfig, FilTrace
from .faults import Fate
from .verdict import Verdict, gaps, true_ratio

__all__ = ["report", "run_replay", "to_result", "write_outputs"]

_IMPLS = {0: "Rust", 1: "C"}


def run_replay(tool: Sequence[str], wire: Path, timeout: float = 600.0) -> tuple[bool, str]:
    """Runs the replay tool on ``wire``; (identical, its one line of output)."""
    try:
        done = subprocess.run([*tool, str(wire)], capture_output=True, text=True, timeout=timeout, check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return False, f"replay tool failed to run: {exc}"
    line = (done.stdout.strip() or done.stderr.strip()).splitlines()
    return done.returncode == 0, (line[-1] if line else f"exit status {done.returncode}")


def to_result(trace: FilTrace, config: FilConfig, label: str) -> SimResult:
    """The run as a :class:`~omrctl.loop.SimResult` (for the figures and the animation):
    the true state, the applied voltages and the funnel; the controller's internal
    signals do not cross the link and are NaN (the switch, unknown, is zero)."""
    params = config.params()
    n = trace.t.size
    rho = Funnel.of(params).rho(trace.t) if n else np.zeros((0, 3))
    nan3 = np.full((n, 3), np.nan)
    nan1 = np.full(n, np.nan)
    zeros = np.zeros(n)
    traction = (trace.status >> int(Status.TRACTION_LIMITED) & 1).astype(bool)
    no = np.zeros(n, dtype=bool)
    e = trace.xi - trace.xi_d
    return SimResult(
        t=trace.t,
        xi=trace.xi,
        xi_dot=trace.xi_dot,
        xi_d=trace.xi_d,
        xi_d_dot=trace.xi_d_dot,
        xi_d_ddot=trace.xi_d_ddot,
        u=trace.u,
        u_a=nan3,
        u_s=nan3,
        switch=zeros,
        s=nan3,
        eps=nan3,
        e=e,
        rho=rho,
        det=nan1,
        s_hat=nan3,
        eta_hat=nan3,
        force_scale=nan1,
        saturated=no,
        traction_limited=traction,
        funnel_violated=(np.abs(e) >= rho).any(axis=1),
        gain_capped=no,
        metrics=metrics_of(trace.t, e, rho, trace.u, zeros, 1.0 / config.rate_hz),
        rate_hz=config.rate_hz,
        completed=trace.completed,
        wall_time=trace.wall_time,
        label=label,
        error=trace.error,
        meta={"firmware_in_the_loop": trace.link},
    )


def _clean(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    return x


def _stall_figures(trace: FilTrace, params: _omrctl.Params, rate_hz: float) -> list[dict[str, Any]]:
    """For every gap of 50+ periods: when the outputs were zero, and what the true
    funnel ratio did during the gap and in the 2 s after it."""
    ratio = true_ratio(trace, params).max(axis=1)
    out = []
    for g in gaps(trace.valid, trace.duty):
        if g.length < 50:
            continue
        after = ratio[g.last + 1 : g.last + 1 + round(2.0 * rate_hz)]
        out.append(
            {
                "start_s": g.first / rate_hz,
                "length_ms": 1e3 * g.length / rate_hz,
                "zero_after_last_valid_ms": None if g.zero_at is None else 1e3 * (g.zero_at - g.first + 1) / rate_hz,
                "max_true_ratio_during": float(np.max(ratio[g.first : g.last + 1])),
                "max_true_ratio_2s_after": float(np.max(after)) if after.size else None,
            }
        )
    return out


def _reset_figures(trace: FilTrace, params: _omrctl.Params, rate_hz: float) -> list[dict[str, Any]]:
    """For every reset: the boot the firmware reported and the true funnel ratio in the
    2 s after it and over the rest of the run."""
    ratio = true_ratio(trace, params).max(axis=1)
    boots = dict(trace.hellos)
    out = []
    for k, kind in trace.resets:
        after = ratio[k : k + round(2.0 * rate_hz)]
        hello = boots.get(k)
        out.append(
            {
                "at_s": k / rate_hz,
                "kind": kind,
                "boot": None if hello is None else ("warm" if hello.boot == 1 else "cold"),
                "max_true_ratio_2s_after": float(np.max(after)) if after.size else None,
                "max_true_ratio_to_end": float(np.max(ratio[k:])) if k < ratio.size else None,
            }
        )
    return out


def report(trace: FilTrace, config: FilConfig, verdict: Verdict, result: SimResult) -> dict[str, Any]:
    """The content of ``metrics.json``."""
    m = result.metrics.to_dict()
    fates = {f.name.lower(): int(np.sum(trace.fate == int(f))) for f in Fate}
    n = max(trace.t.size, 1)
    doc: dict[str, Any] = _clean(
        {
            "command": "omrctl fil",
            "link": trace.link,
            "preset": "recommended",
            "case": config.case,
            "rate_hz": config.rate_hz,
            "duration_s": config.duration,
            "seed": config.seed,
            "faults": config.faults.describe(),
            "fault_seed": config.faults.seed,
            "pose_fixes_hz": config.fix_rate_hz,
            "verdict": verdict.to_dict(),
            "completed": trace.completed,
            "error": trace.error,
            "periods": int(trace.t.size),
            "sensor_frames": fates,
            "firmware_frame_errors": int(trace.frame_errors[-1]) if trace.t.size else 0,
            "firmware_watchdog_trips": int(trace.wd_trips[-1]) if trace.t.size else 0,
            "host_frame_errors": trace.host_frame_errors,
            "firmware_impl": _IMPLS.get(trace.hellos[0][1].impl, "?") if trace.hellos else None,
            "hellos": [
                {"period": k, "boot": h.boot, "version": h.version, "impl": h.impl, "case": h.case}
                for k, h in trace.hellos
            ],
            "resets": _reset_figures(trace, config.params(), config.rate_hz),
            "stalls": _stall_figures(trace, config.params(), config.rate_hz),
            "hold_share": float(np.mean(trace.status >> int(Status.HOLD) & 1)) if trace.t.size else 0.0,
            "wall_time_s": trace.wall_time,
            "wall_per_period_us": 1e6 * trace.wall_time / n,
            "funnel_held": verdict.funnel_held,
            "max_ratio": m["max_ratio"],
            "tail_max_abs_e": m["tail_max_abs_e"],
            "iae": m["iae"],
            "control_energy": m["control_energy"],
            "max_abs_u": m["max_abs_u"],
        }
    )
    return doc


def _link_figure(trace: FilTrace, path: Path, title: str, dpi: int) -> Path:
    from ...view._plotting import new_figure, save_figure

    fig = new_figure(7.0, 5.0, what="omrctl fil")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    # the firmware reports 0 in periods it did not step: leave those out
    idle = (1 << Status.HOLD) | (1 << Status.STALE) | (1 << Status.EST_REJECT) | (1 << Status.CTL_REJECT)
    ratio = np.where(trace.status & idle, np.nan, trace.xi_ratio)
    ax1.plot(trace.t, ratio, lw=0.8, label=r"firmware $\max_i |e_i| / \rho_i$ (on its estimate)")
    ax1.axhline(1.0, color="k", ls="--", lw=1.0)
    ax1.set_ylabel("ratio")
    ax1.grid(True, alpha=0.3)
    ax1.legend(fontsize=8)
    for i, bit in enumerate((Status.HOLD, Status.RAMP, Status.STALE, Status.WARM, Status.TRACTION_LIMITED)):
        on = (trace.status >> int(bit) & 1).astype(bool)
        ax2.fill_between(trace.t, i, i + 0.8 * on, step="post", lw=0, label=bit.name)
    lost = trace.fate != int(Fate.SENT)
    ax2.fill_between(trace.t, 5, 5 + 0.8 * lost, step="post", lw=0, color="k", label="frame lost (host)")
    ax2.set_yticks([i + 0.4 for i in range(6)], ["HOLD", "RAMP", "STALE", "WARM", "TRACTION", "lost"])
    ax2.set_xlabel("time $t$ [s]")
    fig.suptitle(title, fontsize=9)
    return save_figure(fig, path, dpi)


def write_outputs(
    trace: FilTrace,
    config: FilConfig,
    verdict: Verdict,
    out: Path,
    *,
    label: str,
    animation: bool = True,
    dpi: int = 110,
    progress: bool | None = None,
) -> list[Path]:
    """Writes the files of the module docstring into ``out``; returns their paths."""
    from ...view import plots
    from ...view.animate import animate
    from ...world.plant import PlantParams

    out.mkdir(parents=True, exist_ok=True)
    result = to_result(trace, config, label)
    doc = report(trace, config, verdict, result)
    (out / "metrics.json").write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    paths = [out / "metrics.json", result.to_npz(out / "result.npz")]
    if trace.t.size < 2:
        return paths
    paths += [
        plots.plot_errors(result, out / "errors.png", title=f"Tracking errors and funnel: {label}", dpi=dpi),
        plots.plot_control(result, out / "control.png", title=f"Control effort: {label}", dpi=dpi),
        plots.plot_trajectory(result, out / "trajectory.png", title=f"Trajectory: {label}", dpi=dpi),
        _link_figure(trace, out / "link.png", f"Link and watchdog: {label}", dpi),
    ]
    if animation:
        paths.append(animate(result, out / "run.gif", robot=PlantParams(), title=label, progress=progress))
    return paths
