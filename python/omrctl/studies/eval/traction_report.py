"""The report's sections of the traction and robot-size axes (groups ``"traction"`` and
``"size"``, :mod:`omrctl.studies.eval.traction`): a table per group with the figures the
targets name, then each target, measured and judged, all from the runs."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..._omrctl import Params
from ...core._typing import FloatArray
from ...world.mujoco.slip import SLIP_FLOOR, SLIP_SETTLE, SLIP_SHARE
from .jobs import JobResult, mujoco_available
from .runner import Evaluation
from .spec import SCENARIOS
from .tables import fmt, md_table, pct
from .traction import GRIP_OVERESTIMATE, SIZE_SPREAD

__all__ = ["Figures", "figures", "size_section", "traction_section"]

TAIL_SHARE = 1.0 / 50.0
"""The tail target: ρ∞ / 50."""


@dataclass(frozen=True)
class Figures:
    """One job's figures of the recommended preset (``rec``) against the paper preset on
    the same runs; maxima over the completed runs, ratios as medians of the per-run ones.

    Attributes:
        runs, held, completed: runs, runs inside the funnel throughout, runs completed.
        f_max: the recommended preset's traction limit [N per wheel].
        max_ratio: largest max |e|/ρ.
        max_slip, max_slip_late, slip_time: the largest wheel slip [m/s], after the first
            second [m/s], the longest time with a wheel slipping by > 10 % [s].
        tail_share: the largest tail max |e| over ρ∞ / 50.
        iae_ratio, energy_ratio: median per-run IAE and energy against the paper preset.
        iae_ratio_max, energy_ratio_max: their largest.
        paper_held: runs the paper preset held the funnel in.
    """

    runs: int
    held: int
    completed: int
    f_max: float
    max_ratio: float
    max_slip: float
    max_slip_late: float
    slip_time: float
    tail_share: float
    iae_ratio: float
    energy_ratio: float
    iae_ratio_max: float
    energy_ratio_max: float
    paper_held: int


def _max(v: FloatArray) -> float:
    v = v[~np.isnan(v)]
    return float(np.max(v)) if v.size else float("nan")


def _ratios(a: FloatArray, b: FloatArray) -> FloatArray:
    with np.errstate(divide="ignore", invalid="ignore"):
        r: FloatArray = a / b
    return r[np.isfinite(r)]


def figures(jr: JobResult) -> Figures:
    """The figures of one traction or size job."""
    job = jr.job
    case = SCENARIOS[job.scenario].case
    model = job.condition.controller_model()
    rec = jr.runs["recommended"].metrics
    paper = jr.runs["paper"].metrics if "paper" in jr.runs else None
    done = rec["completed"] > 0.5
    rho_inf = float(np.min(SCENARIOS[job.scenario].funnel.rho_inf))
    both = done & (paper["completed"] > 0.5) if paper is not None else np.zeros_like(done)
    iae = _ratios(rec["iae"][both], paper["iae"][both]) if paper is not None else np.array([])
    energy = _ratios(rec["energy"][both], paper["energy"][both]) if paper is not None else np.array([])
    return Figures(
        runs=int(done.size),
        held=int((rec["success"] > 0.5).sum()),
        completed=int(done.sum()),
        f_max=float(Params.recommended(case, model).f_max),
        max_ratio=_max(rec["max_ratio"][done]),
        max_slip=_max(rec["max_slip"][done]),
        max_slip_late=_max(rec["max_slip_late"][done]),
        slip_time=_max(rec["slip_time"][done]),
        tail_share=_max(rec["tail_max_e"][done]) / (TAIL_SHARE * rho_inf),
        iae_ratio=float(np.median(iae)) if iae.size else float("nan"),
        energy_ratio=float(np.median(energy)) if energy.size else float("nan"),
        iae_ratio_max=float(np.max(iae)) if iae.size else float("nan"),
        energy_ratio_max=float(np.max(energy)) if energy.size else float("nan"),
        paper_held=int((paper["success"] > 0.5).sum()) if paper is not None else 0,
    )


def _row(jr: JobResult, f: Figures, slip: bool) -> list[str]:
    row = [
        jr.job.condition.label,
        SCENARIOS[jr.job.scenario].label,
        fmt(f.f_max),
        f"{pct(f.held, f.runs)} of {f.runs}",
        fmt(f.max_ratio),
        fmt(f.tail_share, 2),
    ]
    if slip:
        row += [fmt(f.max_slip), fmt(1e3 * f.slip_time, 2), fmt(f.max_slip_late)]
    return row + [
        f"{fmt(f.iae_ratio, 2)} ({fmt(f.iae_ratio_max, 2)})",
        f"{fmt(f.energy_ratio, 2)} ({fmt(f.energy_ratio_max, 2)})",
        pct(f.paper_held, f.runs),
    ]


def _header(slip: bool) -> list[str]:
    head = ["condition", "scenario", "f_max [N]", "funnel held", "max e/ρ", "tail / (ρ∞/50)"]
    if slip:
        head += ["max slip [m/s]", "slip > 10 % [ms]", "slip after 1 s [m/s]"]
    return head + ["IAE / paper, median (max)", "energy / paper, median (max)", "paper: funnel held"]


def _verdict(ok: bool) -> str:
    return "**met**" if ok else "**not met**"


def _count(items: Sequence[tuple[JobResult, Figures]]) -> tuple[int, int]:
    return sum(f.held for _, f in items), sum(f.runs for _, f in items)


def _runs(items: Sequence[tuple[JobResult, Figures]], metric: str) -> FloatArray:
    """A per-run metric of the recommended preset over the completed runs of ``items``."""
    ms = [jr.runs["recommended"].metrics for jr, _ in items]
    vals = [m[metric][m["completed"] > 0.5] for m in ms]
    return np.concatenate(vals) if vals else np.array([])


def _paired(items: Sequence[tuple[JobResult, Figures]], metric: str) -> FloatArray:
    vals = []
    for jr, _ in items:
        a, b = jr.runs["recommended"].metrics, jr.runs["paper"].metrics
        both = (a["completed"] > 0.5) & (b["completed"] > 0.5)
        vals.append(_ratios(a[metric][both], b[metric][both]))
    return np.concatenate(vals) if vals else np.array([])


def _tails(items: Sequence[tuple[JobResult, Figures]]) -> tuple[int, int]:
    """Runs with tail max |e| ≤ ρ∞/50, of the completed runs."""
    ok = n = 0
    for jr, _ in items:
        m = jr.runs["recommended"].metrics
        done = m["completed"] > 0.5
        bound = TAIL_SHARE * float(np.min(SCENARIOS[jr.job.scenario].funnel.rho_inf))
        ok += int((m["tail_max_e"][done] <= bound).sum())
        n += int(done.sum())
    return ok, n


def _traction_targets(items: Sequence[tuple[JobResult, Figures]]) -> list[str]:
    grid = [x for x in items if x[0].job.condition.key.startswith("tr_mu")]
    over = [x for x in items if x[0].job.condition.key.startswith("tr_over")]
    world = [x for x in items if not x[0].job.condition.key.startswith(("tr_mu", "tr_over"))]
    under = grid + world
    lines = []
    for what, sel in (("every floor μ, lag and gear friction", grid), ("the slope and the payload", world)):
        if sel:
            k, n = _count(sel)
            bad = sorted({f"{jr.job.condition.label} ({SCENARIOS[jr.job.scenario].label})" for jr, f in sel
                          if f.held < f.runs})  # fmt: skip
            lines.append(
                f"- Funnel held in 100 % of runs, {what}: {_verdict(k == n)} ({k} of {n} runs"
                + (f"; lost in: {', '.join(bad)}" if bad else "")
                + ")."
            )
    st, late = _runs(under, "slip_time"), _runs(under, "max_slip_late")
    lines.append(
        f"- No wheel slips by more than {100 * SLIP_SHARE:g} % of its rim speed for more than 20 ms in a run: "
        f"{_verdict(bool(st.size) and float(np.max(st)) <= 0.02)} (longest {fmt(1e3 * _max(st), 3)} ms; "
        f"{int((st > 0.02).sum())} of {st.size} runs above)."
    )
    lines.append(
        f"- Largest slip after the first {SLIP_SETTLE:g} s ≤ 0.05 m/s: "
        f"{_verdict(bool(late.size) and float(np.max(late)) <= 0.05)} (largest {fmt(_max(late))} m/s)."
    )
    ok, n = _tails(under)
    lines.append(f"- Tail max |e| ≤ ρ∞/50: {_verdict(n > 0 and ok == n)} ({ok} of {n} runs).")
    for name, metric, bound in (("IAE", "iae", 0.5), ("Energy", "energy", 2.0)):
        r = _paired(under, metric)
        inside = int((r <= bound).sum())
        lines.append(
            f"- {name} ≤ {bound:g}× the paper preset's on the same runs: {_verdict(r.size > 0 and inside == r.size)} "
            f"({inside} of {r.size} runs; median ratio {fmt(float(np.median(r)) if r.size else None, 2)}, "
            f"largest {fmt(_max(r), 2)})."
        )
    if over:
        k, n = _count(over)
        lines.append(f"- With the grip overestimated by {100 * (GRIP_OVERESTIMATE - 1):g} %, the funnel is still "
                     f"held: {_verdict(k == n)} ({k} of {n} runs).")  # fmt: skip
    return lines


def traction_section(ev: Evaluation) -> list[str]:
    """The ``traction`` group: the recommended preset with the model's grip on MuJoCo."""
    jobs = ev.group("traction")
    cfg = ev.config
    if not jobs:
        if cfg.traction_conditions and cfg.traction_scenarios and not mujoco_available():
            return [
                "## Traction on MuJoCo\n",
                "Skipped: the `mujoco` package is not installed (`pip install 'omrctl[mujoco]'`).\n",
            ]
        return []
    items = [(jr, figures(jr)) for jr in jobs]
    spread = jobs[0].job.condition.spread
    parts = [
        "## Traction on MuJoCo\n",
        "The recommended preset at 12 V with the model's grip μ equal to the floor's (so `Params.recommended` "
        "derives the traction limit f_max from it; Section 4's robot as printed has μ = ∞ and no limit, which the "
        "MuJoCo group above runs), and the paper preset on the same runs. Plant constants m, J, a_i, b_i × "
        f"U[{1 - spread:g}, {1 + spread:g}]; {cfg.traction_runs} runs of {cfg.traction_duration:g} s per job at "
        f"{cfg.rate_hz:g} Hz (tail window {jobs[0].job.tail_window:g} s). The slope tilts gravity; the payload "
        "is plant (11)'s default (`Payload()`) on the engine's chassis; in the last conditions the model's μ is "
        f"{GRIP_OVERESTIMATE:g}× the floor's. Maxima over the runs. **slip > 10 %**: the longest time in a "
        f"run with some wheel slipping by more than {100 * SLIP_SHARE:g} % of its rim speed |r ω_i| (and more "
        f"than {1e3 * SLIP_FLOOR:g} mm/s, the contacts' creep); **slip after 1 s**: the largest wheel slip "
        f"after the first {SLIP_SETTLE:g} s (`MujocoPlant.slip_time`, `max_slip_late`). Ratios to the paper "
        "preset: median over the runs (largest in brackets).\n",
        md_table(_header(True), [_row(jr, f, True) for jr, f in items]) + "\n",
        "**Targets** (the recommended preset with the model's grip; the slip, tail, IAE and energy targets "
        "over every condition but the overestimated grip):\n\n" + "\n".join(_traction_targets(items)) + "\n",
    ]
    return parts


def size_section(ev: Evaluation) -> list[str]:
    """The ``size`` group: each robot of the size axis with its own recommended preset."""
    jobs = ev.group("size")
    if not jobs:
        return []
    items = [(jr, figures(jr)) for jr in jobs]
    model = [x for x in items if x[0].job.condition.engine == "model"]
    mj = [x for x in items if x[0].job.condition.engine == "mujoco"]
    parts = [
        "## Robot size\n",
        "Each robot of `omrctl.core.robots.size_axis` (equal and unequal motors, μ = 1) with its own preset, "
        f"`Params.recommended(case, robot)`, against plant constants m, J, a_i, b_i × U[{1 - SIZE_SPREAD:g}, "
        f"{1 + SIZE_SPREAD:g}]: on plant (11) (Section 4's h scaled to the robot's mass) with "
        f"{model[0][0].job.n_runs if model else 0} runs of {model[0][0].job.duration if model else 0:g} s per "
        f"job, and on MuJoCo (the robot's own constants and floor) with {mj[0][0].job.n_runs if mj else 0} "
        f"runs of {mj[0][0].job.duration if mj else 0:g} s. The paper preset (tuned for Section 4's robot) on "
        "the same runs for comparison.\n",
    ]
    if model:
        parts.append("**Plant (11)**\n\n" + md_table(_header(False), [_row(jr, f, False) for jr, f in model]) + "\n")
    if mj:
        parts.append("**MuJoCo**\n\n" + md_table(_header(True), [_row(jr, f, True) for jr, f in mj]) + "\n")
    if model:
        k, n = _count(model)
        robots = {jr.job.condition.robot for jr, _ in model}
        bad = sorted({f"{jr.job.condition.label} ({SCENARIOS[jr.job.scenario].label})" for jr, f in model
                      if f.held < f.runs})  # fmt: skip
        parts.append(
            f"**Target**: every robot of the size axis gets a preset and holds the funnel on plant (11) with the "
            f"robot ±{100 * SIZE_SPREAD:g} % off its model: {_verdict(k == n)} ({len(robots)} robots, {k} of {n} "
            "runs" + (f"; lost in: {', '.join(bad)}" if bad else "") + ").\n"
        )
    if mj:
        k, n = _count(mj)
        parts.append(f"On MuJoCo the recommended preset held the funnel in {k} of {n} runs.\n")
    return parts
