"""Reproduce the paper's Section 4: Figures 3–8 and a metrics table for both cases.

``omrctl reproduce [--out DIR]`` runs Case 1 and Case 2 on the circle for 20 s at 1 kHz
(the figures), optionally also at other rates (acceptance only), prints a table, and
writes ``metrics.json`` beside the PNGs.  Every run uses :meth:`Params.paper`, the
paper's law (docs/derivation.md §1–§8).  Beside the paper's figures it writes:

* ``fig5_model_start.png`` -- the reading that reproduces Section 4's text for Figure 5:
  the paper's law started at the model (ϑ̂_a(0) = ϑ_a,nom) with its σ-leak toward zero,
  ϱ starting at 1 and handing over to the sliding-mode term (docs/derivation.md §6);
* ``learning_paper.png`` / ``learning_recommended.png`` -- η̂ against the true η (24) per
  axis and the relative error of B̂ = Y_aᵀϑ̂_a, for the paper preset and for
  :meth:`Params.recommended` (docs/derivation.md §9), Case 1;
* ``recommended_fig4.png``, ``recommended_fig7.png``, ``recommended_fig6.png`` -- the
  recommended preset's tracking errors (Case 1, Case 2) and voltages (Case 1), drawn as
  the paper's Figures 4, 7 and 6.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._omrctl import Controller, RobotModel
from ..core._typing import FloatArray
from ..core.defaults import PAPER_XI0, RATE_HZ, RUN_SECONDS
from ..core.presets import preset_params
from ..loop import SimResult, simulate
from ..loop.engine import Loop, run
from ..loop.record import Recorder
from ..world.plant import Plant
from ..world.references import Circle

__all__ = [
    "CaseRun",
    "LearningTrace",
    "run_case",
    "learning_trace",
    "acceptance",
    "reproduce",
    "format_table",
]


@dataclass(frozen=True)
class CaseRun:
    """One closed-loop run of a paper case at one control rate."""

    case: int
    rate_hz: float
    result: SimResult
    rho_inf: float
    u_max: float

    @property
    def checks(self) -> dict[str, bool]:
        """The acceptance checks: finite, inside the funnel at every sample, tail error
        at most ρ_∞, and |u| within u_max."""
        m = self.result.metrics
        finite = bool(m.finite and self.result.completed)
        return {
            "finite": finite,
            "funnel_held": finite and bool(m.funnel_held),
            "tail_below_rho_inf": finite and bool(max(m.tail_max_abs_e) <= self.rho_inf),
            "u_within_u_max": finite and bool(max(m.max_abs_u) <= self.u_max),
        }

    @property
    def passed(self) -> bool:
        return all(self.checks.values())

    def to_dict(self) -> dict[str, Any]:
        return {
            "case": self.case,
            "rate_hz": self.rate_hz,
            "rho_inf": self.rho_inf,
            "u_max": self.u_max,
            "wall_time_s": self.result.wall_time,
            "checks": self.checks,
            "passed": self.passed,
            "metrics": self.result.metrics.to_dict(),
        }


def run_case(
    case: int,
    rate_hz: float = RATE_HZ,
    *,
    duration: float = RUN_SECONDS,
    dtype: str = "float64",
    progress: bool | None = None,
    seed: int | None = None,
    preset: str = "paper",
) -> CaseRun:
    """Simulates paper case ``case`` (1 or 2) on the circle with the ``preset`` of
    :data:`omrctl.core.presets.PRESETS` (default the paper's law)."""
    params = preset_params(preset, case, seed=seed)
    ctrl = Controller(params, dtype=dtype)
    tag = "" if preset == "paper" else f"{preset}, "
    res = simulate(
        ctrl,
        xi0=PAPER_XI0,
        duration=duration,
        rate_hz=rate_hz,
        progress=progress,
        label=f"{tag}Case {case}, {rate_hz:g} Hz",
    )
    return CaseRun(case, rate_hz, res, rho_inf=float(min(params.rho_inf)), u_max=float(params.u_max))


def _fmt(x: float, spec: str) -> str:
    return "nan" if not math.isfinite(x) else format(x, spec)


def format_table(runs: Sequence[CaseRun]) -> str:
    """A fixed-width table of the runs' main metrics."""
    head = (
        f"{'case':>4} {'rate':>8} {'max|e|/rho':>10} {'tail max|e|':>11} {'IAE (x,y,th)':>26} "
        f"{'max|u|':>7} {'energy':>9} {'chatter':>9} {'rho>0.5':>7} {'wall':>6} {'ok':>3}"
    )
    lines = [head, "-" * len(head)]
    for r in runs:
        m = r.result.metrics
        iae = ",".join(_fmt(v, ".4f") for v in m.iae)
        lines.append(
            f"{r.case:>4} {r.rate_hz:>6g}Hz {_fmt(max(m.max_ratio), '.3f'):>10} "
            f"{_fmt(max(m.tail_max_abs_e), '.2e'):>11} {iae:>26} {_fmt(max(m.max_abs_u), '.2f'):>7} "
            f"{_fmt(m.control_energy, '.2f'):>9} {_fmt(max(m.chattering_index), '.1f'):>9} "
            f"{_fmt(m.switch_share, '.3f'):>7} {r.result.wall_time:>5.1f}s {'yes' if r.passed else 'NO':>3}"
        )
    return "\n".join(lines)


@dataclass(frozen=True)
class LearningTrace:
    """What the adaptation of one run learnt, sampled every ``every`` seconds: ``eta_hat``
    (the law's estimate) and ``eta`` (the plant's true η (24) at its state), both (m, 3),
    and ``b_rel_error`` (m,), ``‖B̂ − B‖_F/‖B‖_F`` with ``B̂ = Y_aᵀ(θ)ϑ̂_a``."""

    label: str
    t: FloatArray
    eta_hat: FloatArray
    eta: FloatArray
    b_rel_error: FloatArray

    def summary(self, after: float = 5.0) -> dict[str, Any]:
        """After ``after`` s: the median relative error of B̂, RMS(η̂ − η) and RMS(η) per
        axis."""
        k = self.t >= after
        d = self.eta_hat[k] - self.eta[k]
        return {
            "after_s": after,
            "median_b_rel_error": float(np.median(self.b_rel_error[k])),
            "rms_eta_error": np.sqrt((d * d).mean(axis=0)).tolist(),
            "rms_eta": np.sqrt((self.eta[k] ** 2).mean(axis=0)).tolist(),
        }


def learning_trace(
    preset: str, case: int = 1, *, rate_hz: float = RATE_HZ, duration: float = RUN_SECONDS, every: float = 0.01
) -> LearningTrace:
    """Runs ``preset`` (:data:`omrctl.core.presets.PRESETS`) on the paper's Case ``case`` circle and samples
    η̂, the true η and B̂'s error every ``every`` seconds."""
    ctrl = Controller(preset_params(preset, case))
    plant = Plant()
    model = RobotModel.paper()
    stride = max(1, round(every * rate_hz))
    times: list[float] = []
    eta: list[Any] = []
    err: list[float] = []

    def on_step(k: int, t: float, loop: Loop) -> None:
        if k % stride:
            return
        p = loop.plant
        th = float(p.xi[2])
        times.append(t)
        eta.append(p.acceleration((0.0, 0.0, 0.0)))  # ξ̈ at u = 0 is η (24)
        b = model.input_gain(th)
        err.append(float(np.linalg.norm(ctrl.input_gain_estimate(th) - b) / np.linalg.norm(b)))

    rec = Recorder(("eta_hat",), every=stride)
    run(ctrl, plant, Circle(), rate_hz=rate_hz, duration=duration, xi0=PAPER_XI0, on_step=on_step, observers=[rec])
    # on_step sees the estimates before step k; the recorded η̂ is step k's output.
    eta_hat = np.asarray(rec.arrays()["eta_hat"], dtype=np.float64).reshape(-1, 3)
    m = min(len(times), eta_hat.shape[0])
    return LearningTrace(
        label=f"{preset}, Case {case}",
        t=np.asarray(times[:m]),
        eta_hat=eta_hat[:m],
        eta=np.asarray(eta[:m], dtype=np.float64),
        b_rel_error=np.asarray(err[:m]),
    )


def acceptance(rates: Sequence[float], *, duration: float = RUN_SECONDS, progress: bool | None = None) -> list[CaseRun]:
    """Both cases at every rate in ``rates``."""
    return [run_case(c, r, duration=duration, progress=progress) for r in rates for c in (1, 2)]


def reproduce(
    out: str | Path = "out",
    *,
    rate_hz: float = RATE_HZ,
    extra_rates: Sequence[float] = (),
    duration: float = RUN_SECONDS,
    progress: bool | None = None,
    dpi: int = 150,
) -> tuple[list[CaseRun], list[Path]]:
    """Runs both cases, writes fig3.png … fig8.png, the extra figures of the module
    docstring and metrics.json into ``out`` (the figures need the ``plot`` extra)."""
    from ..view import plots

    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    main = [run_case(c, rate_hz, duration=duration, progress=progress) for c in (1, 2)]
    figures = plots.paper_figures(main[0].result, main[1].result, out_dir, dpi=dpi)
    start = [run_case(c, rate_hz, duration=duration, progress=progress, preset="model start") for c in (1, 2)]
    rec = [run_case(c, rate_hz, duration=duration, progress=progress, preset="recommended") for c in (1, 2)]
    learn = [learning_trace(p, 1, rate_hz=rate_hz, duration=duration) for p in ("paper", "recommended")]
    figures += [
        plots.plot_switches(
            [r.result for r in start],
            out_dir / "fig5_model_start.png",
            title=r"Fig. 5 in Section 4's order: the paper's law started at the model, $\varrho(t)$",
            dpi=dpi,
        ),
        plots.plot_learning(
            [learn[0]], out_dir / "learning_paper.png", title="Paper preset: what the adaptation learns", dpi=dpi
        ),
        plots.plot_learning(
            [learn[1]],
            out_dir / "learning_recommended.png",
            title="Recommended preset: what the adaptation learns",
            dpi=dpi,
        ),
        plots.plot_errors(
            rec[0].result,
            out_dir / "recommended_fig4.png",
            title="Recommended preset: tracking errors (Case 1)",
            dpi=dpi,
        ),
        plots.plot_errors(
            rec[1].result,
            out_dir / "recommended_fig7.png",
            title="Recommended preset: tracking errors (Case 2)",
            dpi=dpi,
        ),
        plots.plot_control(
            rec[0].result,
            out_dir / "recommended_fig6.png",
            title="Recommended preset: control effort (Case 1)",
            dpi=dpi,
        ),
    ]
    extra = acceptance([r for r in extra_rates if r != rate_hz], duration=duration, progress=progress)
    runs = main + extra
    first_below = [
        float(r.result.t[np.argmax(r.result.switch < 0.5)]) if (r.result.switch < 0.5).any() else None for r in start
    ]
    report = {
        "command": "omrctl reproduce",
        "duration_s": duration,
        "figure_rate_hz": rate_hz,
        "figures": [p.name for p in figures],
        "runs": [r.to_dict() for r in runs],
        "all_passed": all(r.passed for r in runs),
        "model_start": {
            "runs": [r.to_dict() for r in start],
            "switch_at_0": [float(r.result.switch[0]) for r in start],
            "switch_first_below_half_s": first_below,
        },
        "recommended": {"runs": [r.to_dict() for r in rec]},
        "learning": {tr.label: tr.summary() for tr in learn},
        "wall_time_s": time.perf_counter() - t0,
    }
    (out_dir / "metrics.json").write_text(json.dumps(report, indent=2, allow_nan=False) + "\n")
    return runs, figures
