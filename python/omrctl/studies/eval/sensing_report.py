"""The report's section on the sensing axis (the ``"sensing"`` group): the four sensing
modes on every scenario, the slip events, and the sensing targets of the recommended
preset with the estimator in the loop, each judged met or not from the runs.

Tail errors are paired run for run with the true-state run of the same scenario, event,
controller and draws (:func:`omrctl.studies.eval.stats.paired`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ...core._typing import FloatArray
from .jobs import JobResult
from .runner import Evaluation
from .sensing import (
    COUNTS_PER_REV,
    EVENT_LENGTH,
    FIX_LATENCY,
    FIX_RATE_HZ,
    FIX_SIGMA,
    GYRO_BIAS,
    GYRO_SIGMA,
    LOW_MU,
    MODES,
    SENSING_METRICS,
    SETTLE,
    SLIP_MIN,
    STALL_DAMPING,
    STALL_WHEEL,
    sensing_key,
)
from .spec import SCENARIOS, SENSING_CONTROLLERS
from .stats import median, paired, stats, summarise
from .tables import failure_table, fmt, label, md_table, med, pct, ratio

__all__ = ["sensing_summary", "sensing_section", "sensing_targets", "tail_ratio"]

MODE_LABELS = {
    "true": "true state",
    "fixes": "estimator + fixes",
    "none": "estimator, no fixes",
    "odometry": "odometry",
}
EVENT_LABELS = {"low_mu": f"low-μ patch (μ = {LOW_MU:g})", "stall": f"wheel {STALL_WHEEL + 1} stalled"}

Target = tuple[str, str, bool | None]


def sensing_summary(jr: JobResult) -> dict[str, dict[str, Any]]:
    """Per controller: :func:`~omrctl.studies.eval.stats.stats` of every sensing figure
    (:data:`~omrctl.studies.eval.sensing.SENSING_METRICS`) over the completed runs
    (``flag_delay`` over the runs that flagged, with the count of those that never did)."""
    out: dict[str, dict[str, Any]] = {}
    for key, cr in jr.runs.items():
        m = cr.metrics
        comp = m["completed"] > 0.5
        row: dict[str, Any] = {}
        for name in SENSING_METRICS:
            v = m[name][comp] if name in m else np.array([])
            row[name] = stats(v[np.isfinite(v)]) if name == "flag_delay" else stats(v)
        fd = m["flag_delay"][comp] if "flag_delay" in m else np.array([])
        row["never_flagged"] = int(np.isinf(fd).sum())
        out[key] = row
    return out


def _job(ev: Evaluation, scenario: str, mode: str, event: str = "") -> JobResult | None:
    return ev.main(scenario, sensing_key(mode, event), "sensing")


def tail_ratio(ev: Evaluation, scenario: str, mode: str, key: str, event: str = "") -> FloatArray:
    """Per-run tail max |e| of ``mode`` over the true-state run's (same draws), for one
    controller; the runs both completed."""
    a, b = _job(ev, scenario, mode, event), _job(ev, scenario, "true", event)
    if a is None or b is None or key not in a.runs or key not in b.runs:
        return np.array([])
    return paired(a.runs[key], b.runs[key], "tail_max_e")


def _metric(jr: JobResult, key: str, name: str) -> FloatArray:
    """A sensing figure of one controller over its completed runs (NaN dropped)."""
    m = jr.runs[key].metrics
    if name not in m:
        return np.array([])
    v = m[name][m["completed"] > 0.5]
    out: FloatArray = v[~np.isnan(v)]
    return out


def _med_worst(v: FloatArray, digits: int = 3) -> str:
    if v.size == 0:
        return "—"
    return f"{fmt(float(np.median(v)), digits)} ({fmt(float(np.max(v)), digits)})"


def _delay_cell(v: FloatArray) -> str:
    """Flag delays [s] as ms: median (worst) of those flagged, and how many never were."""
    if v.size == 0:
        return "—"
    hit = v[np.isfinite(v)]
    never = int(v.size - hit.size)
    cell = f"{fmt(1e3 * float(np.median(hit)))} ({fmt(1e3 * float(np.max(hit)))})" if hit.size else "never"
    return cell + (f"; {never} of {v.size} never" if never and hit.size else "")


def _row(ev: Evaluation, sc: str, mode: str, key: str, event: str) -> list[str] | None:
    jr = _job(ev, sc, mode, event)
    if jr is None or key not in jr.runs:
        return None
    s = summarise(jr.runs[key])
    n, failed = s["runs"], s["runs"] - s["completed"]
    r = tail_ratio(ev, sc, mode, key, event)
    on_board = mode in ("fixes", "none")
    row = [
        label(key),
        MODE_LABELS[mode],
        pct(s["success"], n) + (f" ({failed} failed)" if failed else ""),
        fmt(med(s, "tail_max_e")),
        "—" if mode == "true" else _med_worst(r),
        fmt(med(s, "tail_chatter")),
        "—" if mode == "true" else _med_worst(_metric(jr, key, "vel_err_rms")),
    ]
    if event:
        row += [
            _med_worst(_metric(jr, key, "slip_event")),
            "—" if mode == "true" else _med_worst(_metric(jr, key, "vel_err_event")),
            _delay_cell(_metric(jr, key, "flag_delay")) if on_board else "—",
            fmt(median(_metric(jr, key, "false_flags")), 2) if on_board else "—",
        ]
    else:
        row += [
            "—" if mode == "true" else _med_worst(_metric(jr, key, "drift_xy")),
            "—" if mode == "true" else _med_worst(_metric(jr, key, "drift_theta")),
            fmt(median(_metric(jr, key, "bias_end")), 3) if on_board else "—",
        ]
    return row


def _table(ev: Evaluation, sc: str, event: str = "") -> str:
    head = ["controller", "sensing", "funnel held", "tail max |e|", "tail / true-state tail, median (worst)",
            "tail chatter [V/s]", "vel err RMS [m/s], median (worst)"]  # fmt: skip
    if event:
        head += ["wheel slip in the event [m/s], median (worst)", "vel err in the event [m/s], median (worst)",
                 "flagged after [ms], median (worst)", "false flags"]  # fmt: skip
    else:
        head += ["pose error at the end [m], median (worst)", "heading error at the end [rad]", "b̂ at the end [rad/s]"]
    rows = [r for key in SENSING_CONTROLLERS for mode in MODES if (r := _row(ev, sc, mode, key, event)) is not None]
    return md_table(head, rows)


def _pooled(jobs: Sequence[JobResult], key: str, name: str) -> FloatArray:
    vals = [_metric(jr, key, name) for jr in jobs if key in jr.runs]
    return np.concatenate(vals) if vals else np.array([])


def _held(jobs: Sequence[JobResult], key: str) -> tuple[int, int]:
    s = n = 0
    for jr in jobs:
        if key in jr.runs:
            m = jr.runs[key].metrics
            s += int((m["success"] > 0.5).sum())
            n += int(m["success"].size)
    return s, n


def _nominal(ev: Evaluation, mode: str) -> list[JobResult]:
    return [jr for sc in ev.config.sensing_scenarios if (jr := _job(ev, sc, mode)) is not None]


def sensing_targets(ev: Evaluation, key: str = "recommended") -> list[Target]:
    """The sensing targets of controller ``key`` (target, measured, met; None: not run)."""
    fixes, none = _nominal(ev, "fixes"), _nominal(ev, "none")
    if not fixes:
        return [("sensing axis", "not run", None)]
    where = ", ".join(SCENARIOS[jr.job.scenario].label for jr in fixes)
    out: list[Target] = []
    for mode, jobs in (("fixes", fixes), ("none", none)):
        s, n = _held(jobs, key)
        out.append((f"{MODE_LABELS[mode]} ({where}): funnel held in 100 % of runs", f"{s} of {n} ({pct(s, n)})",
                    n > 0 and s == n))  # fmt: skip
    ratios = [tail_ratio(ev, jr.job.scenario, "fixes", key) for jr in fixes]
    r = np.concatenate(ratios) if ratios else np.array([])
    per = "; ".join(f"{SCENARIOS[j.job.scenario].label} {ratio(median(x))}" for j, x in zip(fixes, ratios, strict=True))
    worst = ratio(float(np.max(r))) if r.size else "—"
    out.append(("estimator + fixes: tail error ≤ 2× the true-state run's (median of the paired ratios, every scenario)",
                f"{ratio(median(r))} pooled, worst run {worst} (by scenario: {per})",
                bool(r.size and all(x.size and median(x) <= 2.0 for x in ratios))))  # fmt: skip
    ch = np.concatenate([jr.runs[key].metrics["tail_chatter"][jr.runs[key].metrics["completed"] > 0.5] for jr in fixes])
    out.append(("estimator + fixes: tail chattering index ≤ 30 V/s",
                f"median {fmt(median(ch))} V/s, worst {fmt(float(np.max(ch)) if ch.size else math.nan)} V/s",
                bool(ch.size and median(ch) <= 30.0)))  # fmt: skip
    out += _event_targets(ev, key)
    th = _pooled(none, key, "drift_theta")
    xy = _pooled(none, key, "drift_xy")
    secs = fmt(ev.config.mujoco_duration)
    out.append((f"estimator, no fixes: drift over {secs} s reported; heading ≤ 0.02 rad with the bias estimate",
                f"heading median {fmt(median(th))} rad, worst {fmt(float(np.max(th)) if th.size else math.nan)} rad; "
                f"position median {fmt(median(xy))} m, worst {fmt(float(np.max(xy)) if xy.size else math.nan)} m",
                bool(th.size and float(np.max(th)) <= 0.02)))  # fmt: skip
    return out


def _event_targets(ev: Evaluation, key: str) -> list[Target]:
    """Flag delay and velocity error of the estimator with fixes through each slip event."""
    out: list[Target] = []
    sc = ev.config.sensing_scenarios[0] if ev.config.sensing_scenarios else ""
    for event in ev.config.sensing_events:
        jr = _job(ev, sc, "fixes", event)
        if jr is None or key not in jr.runs:
            continue
        out.append(_flag_target(jr, key, event))
        v = _metric(jr, key, "vel_err_event")
        out.append((f"{EVENT_LABELS[event]}: velocity-estimate error ≤ 0.05 m/s through the event",
                    f"worst {fmt(float(np.max(v)) if v.size else math.nan)} m/s (median {fmt(median(v))})",
                    bool(v.size and float(np.max(v)) <= 0.05)))  # fmt: skip
    return out


def _flag_target(jr: JobResult, key: str, event: str) -> Target:
    """A slipping wheel flagged within 20 ms, over the runs in which a wheel slipped
    faster than :data:`SLIP_MIN` during the event (not judged if none did)."""
    m = jr.runs[key].metrics
    comp = m["completed"] > 0.5
    d, slip = m["flag_delay"][comp], m["slip_event"][comp]
    slipped = slip > SLIP_MIN
    hit = d[slipped & np.isfinite(d)]
    what = f"{EVENT_LABELS[event]}: the slipping wheel flagged within 20 ms"
    largest = f"largest slip {fmt(float(np.max(slip)) if slip.size else math.nan)} m/s"
    if not slipped.any():
        flagged = int(np.isfinite(d).sum())
        return (what, f"no wheel slipped faster than {SLIP_MIN:g} m/s in any of the {slip.size} runs ({largest}); "
                f"flagged in {flagged}", None)  # fmt: skip
    worst = f", after {fmt(1e3 * float(np.max(hit)))} ms at worst" if hit.size else ""
    n = int(slipped.sum())
    return (what, f"flagged in {hit.size} of the {n} runs with a slip above {SLIP_MIN:g} m/s{worst} ({largest})",
            bool(hit.size == n and float(np.max(hit)) <= 0.02))  # fmt: skip


def _intro(ev: Evaluation, jobs: Sequence[JobResult]) -> str:
    cfg = ev.config
    return (
        "What the controller is told, on the MuJoCo robot (±30 % constants, MuJoCo's defaults): the **true "
        "state**; the **estimator** (`omrctl.EstimatorBank`, docs/estimator.md, default parameters, each row "
        "started at its true start pose, Section 4's robot as its model) on the robot's raw signals, **with** "
        "and **without pose fixes**; and **odometry**, today's naive dead reckoning (`EncoderOdometry`: "
        "encoder angles differenced over one sample through the forward kinematics, the gyro's heading "
        "integrated, the position integrated). The sensors are the same in every mode: "
        f"{COUNTS_PER_REV} counts per wheel revolution from the MuJoCo wheel joints (a spinning wheel shows), "
        f"gyro σ {GYRO_SIGMA:g} rad/s per sample with a bias of {GYRO_BIAS:g} rad/s, pose fixes at "
        f"{FIX_RATE_HZ:g} Hz with σ {1e3 * FIX_SIGMA[0]:g} mm / {1e3 * FIX_SIGMA[2]:g} mrad, "
        f"{1e3 * FIX_LATENCY:g} ms old. The noise is drawn per run and shared by the controllers. "
        f"{cfg.mujoco_runs} runs of {cfg.mujoco_duration:g} s per job at {cfg.rate_hz:g} Hz (tail window "
        f"{jobs[0].job.tail_window:g} s); every mode runs on the same draws, so a mode's tail error is paired "
        "run for run with the true-state run's. **vel err RMS**: RMS of |ξ̂̇_xy − ξ̇_xy| after "
        f"{SETTLE:g} s (the start-of-run wheel spin is before); **pose error at the end**: |ξ̂_xy − ξ_xy| at the "
        "end of the run (the drift without fixes).\n"
    )


def _events_intro(ev: Evaluation) -> str:
    t0 = 0.5 * ev.config.mujoco_duration
    return (
        f"Slip events on the {SCENARIOS[ev.config.sensing_scenarios[0]].label}, over [{t0:g}, "
        f"{t0 + EVENT_LENGTH:g}) s, every row alike: wheel {STALL_WHEEL + 1} braked (joint damping "
        f"{STALL_DAMPING:g} N m s/rad: it all but stops), or the floor's friction dropped to μ = {LOW_MU:g} "
        "(a low-friction patch met in time). **wheel slip in the event**: the largest slip speed of a wheel "
        "during it, rim speed against the wheel centre's (`MujocoPlant.slip`); the flag target is judged on the "
        f"runs where it exceeds {SLIP_MIN:g} m/s. **vel err in the event**: the largest |ξ̂̇_xy − ξ̇_xy| during it; "
        "**flagged after**: from the event's start to the first sample the estimator flags the braked wheel "
        "(stall) or any wheel (low μ), over the runs that flagged; **false flags**: share of the samples "
        f"between {SETTLE:g} s and the event with some wheel flagged. The tail ratio is against the true-state "
        "run through the same event.\n"
    )


def sensing_section(ev: Evaluation) -> list[str]:
    """The section of the report (empty when the group did not run)."""
    jobs = ev.group("sensing")
    if not jobs:
        return []
    cfg = ev.config
    parts = ["## Sensing on MuJoCo\n", _intro(ev, jobs)]
    for sc in cfg.sensing_scenarios:
        if _job(ev, sc, "true") is not None:
            parts.append(f"**{SCENARIOS[sc].label}**\n\n{_table(ev, sc)}\n")
    events = [e for e in cfg.sensing_events if cfg.sensing_scenarios and _job(ev, cfg.sensing_scenarios[0], "true", e)]
    if events:
        parts += ["### Slip events\n", _events_intro(ev)]
        for e in events:
            parts.append(f"**{EVENT_LABELS[e]}**\n\n{_table(ev, cfg.sensing_scenarios[0], e)}\n")
    verdict = {True: "**met**", False: "**not met**", None: "—"}
    rows = sensing_targets(ev)
    parts += [
        "### Targets with the estimator in the loop\n",
        "The recommended preset; the ablations of the estimator's mechanisms are measured by "
        "`python -m omrctl.studies.estimation_study` (docs/estimator.md §7.4), not here.\n",
        md_table(["target", "measured (recommended preset)", "verdict"], [[t, m, verdict[ok]] for t, m, ok in rows])
        + "\n",
        "Failures in the sensing jobs:\n\n" + failure_table(ev, ("sensing",)) + "\n",
    ]
    return parts
