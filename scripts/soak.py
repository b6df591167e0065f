"""Soak run: one hour of simulated time at 1 kHz on the Case 1 circle (3.6 M steps).

    python scripts/soak.py [--duration 3600] [--rate 1000] [--case 1]
                           [--plot docs/reliability/soak.png] [--log out/soak.npz]

The Rust controller (omrctl.Controller) drives the Python plant (omrctl.world.plant.Plant,
RK4 under a zero-order hold, Section 4's h) on the package's closed loop (omrctl.loop)
from the paper's start ξ(0) = [0.1, 0.1, 0.1] along ξ_d = 0.5 [cos 0.4t, sin 0.4t, 0].
Once per simulated second it logs ‖ϑ̂_a‖_F and
‖ϑ̂_b‖_F (from a snapshot), max |e_i| and max |e_i|/ρ_i over that second, max |u_i|
over that second, and det(Y_aᵀϑ̂_a) and ϱ at the end of it, plus the number of steps that
saturated or touched the funnel wall.

It prints a table, first 10 minutes against last 10 minutes (max and mean of each logged
series), and exits non-zero unless all of these hold:

* bounded: every logged value finite; max |u| <= u_max at every step; after the first
  60 s, |e_i| < ρ_i at every step (the funnel held) — this also bounds e;
* no drift, for each series q of ‖ϑ̂_a‖, ‖ϑ̂_b‖, max|e|, max|u|, |det|: with A the
  window (300 s, 600 s] (the second half of the first 10 minutes: the estimates settle
  within about 3 minutes, |det| falling from 3e-2 to 1.4e-5, which is convergence, not
  drift) and B the last 10 minutes,
    |mean_B(q) − mean_A(q)| <= 5 % of mean_A(q)   and   max_B(q) <= 1.1 max_A(q),
  and the least-squares slope of q over [600 s, end] times that span is within 5 % of
  mean_A(q). (The reference repeats every 2π/0.4 = 15.7 s, so a 10-minute mean averages
  38 periods; a bounded, non-drifting loop changes it by far less than 5 %.)

The run is deterministic. It is not part of the default test command (it takes one to
two minutes). A shorter ``--duration`` runs the same checks, but the drift checks need
the estimates settled in window A: below about 20 minutes they fail on |det|'s
start-up decay.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

import omrctl
from omrctl.core.defaults import PAPER_XI0
from omrctl.core.machine import machine_name
from omrctl.loop import Block, Loop
from omrctl.view._plotting import new_figure, save_figure
from omrctl.world.plant import Plant
from omrctl.world.references import Circle

ROOT = Path(__file__).resolve().parents[1]
SERIES = ("theta_a_norm", "theta_b_norm", "max_abs_e", "max_abs_u", "abs_det")
LABELS = {
    "theta_a_norm": "‖ϑ̂_a‖_F",
    "theta_b_norm": "‖ϑ̂_b‖_F",
    "max_abs_e": "max|e| [m, rad]",
    "max_abs_u": "max|u| [V]",
    "abs_det": "|det B̂|",
    "max_ratio": "max|e|/ρ",
    "switch": "ϱ",
}


class PerSecond:
    """An observer of the closed loop (omrctl.loop) that logs every block of one
    simulated second: the estimates' norms (a snapshot at the block's end), max |e_i|,
    max |e_i|/ρ_i and max |u_i| over the block, det(Y_aᵀϑ̂_a) and ϱ at its end, and the
    steps that saturated or touched the funnel wall."""

    outputs = ("rho", "switch", "det")

    def __init__(self, n_sec: int, u_max: float) -> None:
        self.log = {k: np.full(n_sec, np.nan) for k in (*SERIES, "max_ratio", "switch", "det", "sat", "viol", "t")}
        self.u_max = u_max
        self.sec = 0
        self.bad_u = 0
        self.late_violations = 0
        self.last_report = time.perf_counter()
        self.wall0 = self.last_report

    def update(self, block: Block, loop: Loop) -> None:
        if self.sec >= self.log["t"].size:
            return
        t = block.view("t")
        abs_e = np.abs(block.error[:, 0])
        ratio = (abs_e / block.view("rho")[:, 0]).max(axis=1)
        abs_u = np.abs(block.view("u")[:, 0]).max(axis=1)
        d = loop.controller.snapshot().to_dict()
        log, i = self.log, self.sec
        log["t"][i] = (block.k0 + block.m) * loop.dt  # the steps done by the end of it
        log["theta_a_norm"][i] = float(np.linalg.norm(d["theta_a_hat"]))
        log["theta_b_norm"][i] = float(np.linalg.norm(d["theta_b_hat"]))
        log["max_abs_e"][i] = abs_e.max()
        log["max_abs_u"][i] = abs_u.max()
        log["max_ratio"][i] = ratio.max()
        log["det"][i] = block.view("det")[-1, 0]
        log["abs_det"][i] = abs(log["det"][i])
        log["switch"][i] = block.view("switch")[-1, 0]
        log["sat"][i] = int(block.view("saturated")[:, 0].sum())
        log["viol"][i] = int((ratio >= 1.0).sum())
        self.bad_u += int((abs_u > self.u_max).sum())
        self.late_violations += int(((ratio >= 1.0) & (t >= 60.0)).sum())
        self.sec += 1
        now = time.perf_counter()
        if now - self.last_report > 10.0:
            self.last_report = now
            print(f"  t = {log['t'][i]:7.0f} s simulated, {now - self.wall0:6.1f} s wall, "
                  f"max|e| {log['max_abs_e'][i]:.2e}, ‖ϑ̂_b‖ {log['theta_b_norm'][i]:.4f}", file=sys.stderr)


def run(duration: float, rate_hz: float, case: int) -> dict[str, np.ndarray]:
    """The soak run: whole seconds of ``rate_hz`` steps each on the closed loop."""
    params = omrctl.Params.paper(case)
    per_s = int(round(rate_hz))
    n_sec = int(round(duration))
    steps = n_sec * per_s
    obs = PerSecond(n_sec, params.u_max)
    wall0 = time.perf_counter()
    # (steps - 1) / rate_hz: samples k = 0 .. steps - 1, one block of per_s per second
    loop = omrctl.loop.run(omrctl.Controller(params), Plant(), Circle(), rate_hz=rate_hz,
                          duration=(steps - 1) / rate_hz, xi0=PAPER_XI0, observers=[obs],
                          block_size=per_s)
    wall = time.perf_counter() - wall0
    log = obs.log
    log["_meta"] = np.array([wall, loop.samples, obs.bad_u, obs.late_violations,
                             float(np.max(params.rho_inf)), params.u_max])
    return log


def window(log: dict[str, np.ndarray], lo: float, hi: float) -> np.ndarray:
    t = log["t"]
    return (t > lo) & (t <= hi)


def check(log: dict[str, np.ndarray], duration: float) -> tuple[list[str], dict[str, dict[str, float]]]:
    wall, steps, bad_u, late_viol, rho_inf, u_max = log["_meta"].tolist()
    failures: list[str] = []
    for key in (*SERIES, "max_ratio", "switch", "det"):
        if not np.isfinite(log[key]).all():
            failures.append(f"{key} is not finite")
    if bad_u:
        failures.append(f"|u| > u_max at {int(bad_u)} steps")
    if late_viol:
        failures.append(f"|e| >= rho at {int(late_viol)} steps after t = 60 s")
    span = min(600.0, duration / 2)
    a = window(log, span / 2, span)
    b = window(log, duration - span, duration)
    trend = window(log, span, duration)
    stats: dict[str, dict[str, float]] = {}
    first = window(log, 0.0, span)
    for key in (*SERIES, "max_ratio", "switch"):
        q = log[key]
        s = {
            "first_max": float(q[first].max()),
            "first_mean": float(q[first].mean()),
            "last_max": float(q[b].max()),
            "last_mean": float(q[b].mean()),
            "a_max": float(q[a].max()),
            "a_mean": float(q[a].mean()),
        }
        tt = log["t"][trend]
        slope = float(np.polyfit(tt, q[trend], 1)[0]) if tt.size > 2 else 0.0
        s["trend"] = slope * (duration - span)
        stats[key] = s
        if key in SERIES:
            ref = s["a_mean"]
            tol = 0.05 * ref + 1e-12
            if abs(s["last_mean"] - ref) > tol:
                failures.append(f"{key}: mean drifted {s['a_mean']:.4g} -> {s['last_mean']:.4g}")
            if s["last_max"] > 1.1 * s["a_max"] + 1e-12:
                failures.append(f"{key}: peak grew {s['a_max']:.4g} -> {s['last_max']:.4g}")
            if abs(s["trend"]) > tol:
                failures.append(f"{key}: linear trend {s['trend']:.3g} over the run")
    return failures, stats


def plot(log: dict[str, np.ndarray], path: Path, title: str) -> None:
    wall, steps, bad_u, late_viol, rho_inf, u_max = log["_meta"].tolist()
    fig = new_figure(10, 9, what="the soak plot")
    axes = fig.subplots(3, 2, sharex=True)
    tm = log["t"] / 60.0
    panels = [
        ("theta_a_norm", None, False),
        ("theta_b_norm", None, False),
        ("max_abs_e", rho_inf, True),
        ("max_abs_u", u_max, False),
        ("abs_det", None, True),
        ("switch", None, True),
    ]
    for ax, (key, line, logy) in zip(axes.flat, panels):
        ax.plot(tm, log[key], lw=0.6)
        if line is not None:
            ax.axhline(line, color="k", ls="--", lw=0.8,
                       label="ρ_∞" if key == "max_abs_e" else "u_max")
            ax.legend(loc="upper right", fontsize=8)
        if logy:
            ax.set_yscale("log")
        ax.set_ylabel(LABELS[key])
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("simulated time [min]")
    fig.suptitle(title, fontsize=10)
    save_figure(fig, path, 110)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=3600.0, help="simulated seconds")
    ap.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz]")
    ap.add_argument("--case", type=int, default=1, choices=(1, 2))
    ap.add_argument("--plot", type=Path, default=ROOT / "docs" / "reliability" / "soak.png")
    ap.add_argument("--log", type=Path, default=ROOT / "out" / "soak.npz",
                    help="per-second log (npz)")
    args = ap.parse_args(argv)

    n = int(round(args.duration * args.rate))
    print(f"soak: {n:,} steps, {args.duration:g} s at {args.rate:g} Hz, Case {args.case} circle; "
          f"machine: {machine_name()}")
    log = run(args.duration, args.rate, args.case)
    failures, stats = check(log, args.duration)
    wall, steps, bad_u, late_viol, rho_inf, u_max = log["_meta"].tolist()
    span = min(600.0, args.duration / 2)
    print(f"wall time {wall:.1f} s ({wall / steps * 1e6:.2f} us per step, controller + plant)")
    print(f"saturated steps: {int(log['sat'].sum())} (after 60 s: "
          f"{int(log['sat'][log['t'] > 60].sum())}); steps on or outside the funnel: "
          f"{int(log['viol'].sum())} (after 60 s: {int(late_viol)})")
    print()
    w = f"first {span / 60:g} min"
    l = f"last {span / 60:g} min"
    print(f"| series | {w} max | {w} mean | {l} max | {l} mean | last/first mean "
          f"(first from {span / 120:g} min) | trend over the run |")
    print("|---|---|---|---|---|---|---|")
    for key in (*SERIES, "max_ratio", "switch"):
        s = stats[key]
        ratio = s["last_mean"] / s["a_mean"] if s["a_mean"] else math.nan
        print(f"| {LABELS[key]} | {s['first_max']:.4g} | {s['first_mean']:.4g} | "
              f"{s['last_max']:.4g} | {s['last_mean']:.4g} | {ratio:.4f} | {s['trend']:+.2e} |")
    print()
    args.log.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(args.log, **{k: v for k, v in log.items()})
    plot(log, args.plot, f"Soak: {args.duration / 3600:g} h at {args.rate:g} Hz, Case "
                         f"{args.case} circle ({steps:,.0f} steps); per-second log")
    print(f"wrote {args.plot} and {args.log}")
    if failures:
        print("FAILED:")
        for f in failures:
            print("  -", f)
        return 1
    print("PASSED: bounded (finite, |u| <= u_max, funnel held after 60 s) and no drift "
          "(last 10-minute means within 5 % of minutes 5-10, peaks within 10 %, trend "
          "within 5 %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
