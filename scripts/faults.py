"""Faults with the robot in the loop: what the controller does, and whether tracking recovers.

    python scripts/faults.py [--out docs/reliability] [--duration 30] [--t-fault 10]

Each run is the Case 1 circle at 1 kHz from the paper's start ξ(0) = [0.1, 0.1, 0.1]
(Rust controller, Python plant), with one fault at t_f = 10 s, when the funnel has
contracted to ρ ≈ 0.053 (ρ_∞ = 0.05):

* ``wheel``   — wheel 1 stops responding for 0.5 s: the plant gets 0 V on wheel 1
  whatever the controller commands (its motor still has its back-EMF drag b_1 ω_1).
* ``mass``    — the mass jumps to 1.3 m (a payload is dropped on): the plant is rebuilt
  with m → 1.3 m, keeping its state; J, a, b unchanged.
* ``push``    — a push out of the funnel: an external force of 200 N along x for 0.2 s
  (40 N s; the wheels can exert at most 48-96 N each at 12 V). ``push_inside``, 100 N
  for 0.2 s, is the contrast that stays inside (the threshold lies between 140 and
  160 N).
* ``stale``   — the sensor returns a stale value for 0.2 s: the controller keeps getting
  the ξ, ξ̇ of t_f while t advances (the reference does advance). ``stale_0.1s`` is the
  contrast.
* ``restart`` — at t_f the controller is snapshotted, pickled, and a new
  ``Controller(params)`` is restored from it (a warm restart, as after a reboot with the
  state in storage); the run must be bitwise identical to the uninterrupted one.
  ``cold`` is the contrast: a new controller without a restore.

For each it writes ``fault_<name>.png`` (e/ρ, e with the funnel, u around the fault) and
prints a Markdown table: peak |e|/ρ after the fault, time outside the funnel, time to
re-enter it for good, time to get back within 2x the nominal tracking error, the
saturated share of the first 2 s, and the tail error (last 5 s) against the nominal
run's. "recovers" means: finite, back inside the funnel for the last 5 s, and tail
max |e| within 1.5x nominal. Exits non-zero if a run is not finite, if |u| > u_max at
any step, or if the warm restart is not bitwise identical to the uninterrupted run; a
fault from which tracking does not recover is reported (it is a finding about the law,
not a failure of this script).

The functions are importable (tests/test_faults.py runs shortened versions).
"""

from __future__ import annotations

import argparse
import math
import pickle
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

import omrctl
from omrctl.plant import Plant, PlantParams
from omrctl.references import Circle

ROOT = Path(__file__).resolve().parents[1]
XI0 = (0.1, 0.1, 0.1)


# --------------------------------------------------------------------------- faults


@dataclass
class Fault:
    """No fault; the base of the others. ``t_f`` is the onset, ``length`` the duration."""

    name: str = "nominal"
    t_f: float = 10.0
    length: float = 0.0
    title: str = "nominal"

    def active(self, t: float) -> bool:
        return self.t_f <= t < self.t_f + self.length

    def measurement(self, t: float, xi: tuple, xi_dot: tuple) -> tuple[tuple, tuple]:
        return xi, xi_dot

    def plant_input(self, t: float, u: list[float]) -> list[float]:
        return u

    def disturbance(self) -> Callable[[float], tuple[float, float, float]] | None:
        return None

    def on_step(self, k: int, t: float, loop: Loop) -> None:
        pass


@dataclass
class WheelStops(Fault):
    name: str = "wheel"
    length: float = 0.5
    title: str = "wheel 1 receives 0 V for 0.5 s"

    def plant_input(self, t: float, u: list[float]) -> list[float]:
        return [0.0, u[1], u[2]] if self.active(t) else u


@dataclass
class MassChange(Fault):
    name: str = "mass"
    factor: float = 1.3
    title: str = "mass m → 1.3 m at t_f (plant rebuilt, state kept)"

    def on_step(self, k: int, t: float, loop: Loop) -> None:
        if k == loop.k_of(self.t_f):
            old = loop.plant
            new = Plant(old.params.scaled({"m": self.factor}), max_step=old.max_step)
            new.reset(old.xi, old.xi_dot, old.t)
            loop.plant = new


@dataclass
class Push(Fault):
    name: str = "push"
    length: float = 0.2
    force: float = 200.0
    title: str = "push out of the funnel: 200 N along x for 0.2 s"

    def disturbance(self) -> Callable[[float], tuple[float, float, float]]:
        t0, t1, f = self.t_f, self.t_f + self.length, self.force

        def d(t: float) -> tuple[float, float, float]:
            return (f, 0.0, 0.0) if t0 <= t < t1 else (0.0, 0.0, 0.0)

        return d


@dataclass
class StaleSensor(Fault):
    name: str = "stale"
    length: float = 0.2
    title: str = "sensor frozen for 0.2 s (same ξ, ξ̇ while t advances)"
    _held: tuple | None = None

    def measurement(self, t: float, xi: tuple, xi_dot: tuple) -> tuple[tuple, tuple]:
        if self.active(t):
            if self._held is None:
                self._held = (xi, xi_dot)
            return self._held
        return xi, xi_dot


@dataclass
class Restart(Fault):
    name: str = "restart"
    warm: bool = True
    title: str = "restart at t_f: snapshot → pickle → new Controller → restore"

    def on_step(self, k: int, t: float, loop: Loop) -> None:
        if k == loop.k_of(self.t_f):
            fresh = omrctl.Controller(loop.params)
            if self.warm:
                fresh.restore(pickle.loads(pickle.dumps(loop.ctrl.snapshot())))
            loop.ctrl = fresh


def cold_restart(t_f: float = 10.0) -> Restart:
    return Restart(name="cold", warm=False, t_f=t_f,
                   title="cold restart at t_f: new Controller, no restore")


def all_faults(t_f: float) -> list[Fault]:
    """The five faults, with a milder contrast for the two that leave the funnel."""
    return [
        WheelStops(t_f=t_f),
        MassChange(t_f=t_f),
        Push(name="push_inside", force=100.0, t_f=t_f,
             title="push inside the funnel: 100 N along x for 0.2 s"),
        Push(t_f=t_f),
        StaleSensor(name="stale_0.1s", length=0.1, t_f=t_f,
                    title="sensor frozen for 0.1 s"),
        StaleSensor(t_f=t_f),
        Restart(t_f=t_f),
        cold_restart(t_f),
    ]


# --------------------------------------------------------------------------- loop


@dataclass
class Trace:
    """A recorded run; arrays have one row per control sample."""

    name: str
    title: str
    t: np.ndarray
    e: np.ndarray  # true tracking error ξ − ξ_d
    rho: np.ndarray
    u: np.ndarray  # commanded by the controller
    u_plant: np.ndarray  # what the plant received
    switch: np.ndarray
    det: np.ndarray
    saturated: np.ndarray
    theta_norm: np.ndarray  # ‖ϑ̂_a‖_F, ‖ϑ̂_b‖_F every sample
    wall: float
    completed: bool
    fault: Fault = field(repr=False, default_factory=Fault)

    @property
    def ratio(self) -> np.ndarray:
        return np.abs(self.e) / self.rho


class Loop:
    """The closed loop a fault can reach into (``plant`` and ``ctrl`` may be replaced)."""

    def __init__(self, params: omrctl.Params, rate_hz: float, fault: Fault) -> None:
        self.params = params
        self.rate_hz = rate_hz
        self.ctrl = omrctl.Controller(params)
        self.plant = Plant(PlantParams(), disturbance=fault.disturbance())
        self.plant.reset(XI0, (0.0, 0.0, 0.0), 0.0)

    def k_of(self, t: float) -> int:
        return int(round(t * self.rate_hz))


def run(fault: Fault | None = None, *, duration: float = 30.0, rate_hz: float = 1000.0,
        case: int = 1, params: omrctl.Params | None = None,
        freeze_above: float | None = None) -> Trace:
    """One closed-loop run with ``fault``.

    ``freeze_above`` emulates a candidate core change from outside, through snapshots:
    after any step on which the controller sees max_i |e_i|/ρ_i above it, ϑ̂_a and ϑ̂_b
    are put back to their values before that step (ŝ and the rest are kept), i.e. the
    adaptation is frozen near the funnel wall.
    """
    fault = fault if fault is not None else Fault()
    params = params if params is not None else omrctl.Params.paper(case)
    loop = Loop(params, rate_hz, fault)
    ref = Circle()
    dt = 1.0 / rate_hz
    n = int(round(duration * rate_hz)) + 1
    T = np.arange(n) * dt
    E = np.full((n, 3), np.nan)
    RHO = np.full((n, 3), np.nan)
    U = np.full((n, 3), np.nan)
    UP = np.full((n, 3), np.nan)
    SW = np.full(n, np.nan)
    DET = np.full(n, np.nan)
    SAT = np.zeros(n, dtype=bool)
    TH = np.full((n, 2), np.nan)
    completed = True
    wall0 = time.perf_counter()
    for k in range(n):
        t = k * dt
        fault.on_step(k, t, loop)
        xi, xd = loop.plant.xi, loop.plant.xi_dot
        r = ref(t)
        xm, xdm = fault.measurement(t, xi, xd)
        if freeze_above is not None:
            before = loop.ctrl.snapshot()
        try:
            out = loop.ctrl.step(t, xm, xdm, r[0], r[1], r[2])
        except omrctl.StepError:
            completed = False
            break
        if freeze_above is not None and float((np.abs(out.e) / out.rho).max()) > freeze_above:
            d = loop.ctrl.snapshot().to_dict()
            b = before.to_dict()
            d["theta_a_hat"], d["theta_b_hat"] = b["theta_a_hat"], b["theta_b_hat"]
            loop.ctrl.restore(omrctl.Snapshot.from_dict(d))
        u = out.u.tolist()
        up = fault.plant_input(t, u)
        E[k] = (xi[0] - r[0][0], xi[1] - r[0][1], xi[2] - r[0][2])
        RHO[k] = out.rho
        U[k] = u
        UP[k] = up
        SW[k] = out.switch
        DET[k] = out.det
        SAT[k] = out.saturated
        if k % 10 == 0:
            d = loop.ctrl.snapshot().to_dict()
            TH[k] = (np.linalg.norm(d["theta_a_hat"]), np.linalg.norm(d["theta_b_hat"]))
        if k + 1 < n:
            loop.plant.advance(up, dt)
            if not all(math.isfinite(v) for v in loop.plant.xi + loop.plant.xi_dot):
                completed = False
                break
    wall = time.perf_counter() - wall0
    return Trace(fault.name, fault.title, T, E, RHO, U, UP, SW, DET, SAT, TH, wall,
                 completed, fault)


# --------------------------------------------------------------------------- figures of merit


def summarise(tr: Trace, nominal: Trace, u_max: float, tail: float = 5.0) -> dict[str, Any]:
    t = tr.t
    tf = tr.fault.t_f
    after = t >= tf
    ratio = tr.ratio.max(axis=1)
    abs_e = np.abs(tr.e).max(axis=1)
    nom_abs_e = np.abs(nominal.e).max(axis=1)
    steady = (nominal.t >= tf - 5.0) & (nominal.t < tf)
    band = 2.0 * float(nom_abs_e[steady].max())  # 2x the nominal error just before t_f
    out_mask = after & (ratio >= 1.0)
    dt = float(t[1] - t[0])
    if out_mask.any():
        reenter = float(t[np.flatnonzero(out_mask)[-1]] + dt - tf)
    else:
        reenter = 0.0
    off = after & (abs_e > band)
    recover = float(t[np.flatnonzero(off)[-1]] + dt - tf) if off.any() else 0.0
    first2 = after & (t < tf + 2.0)
    tail_m = t >= t[-1] - tail
    return {
        "name": tr.name,
        "title": tr.title,
        "finite": bool(tr.completed and np.isfinite(tr.u).all() and np.isfinite(tr.e).all()),
        "u_ok": bool(np.abs(tr.u).max() <= u_max),
        "peak_ratio": float(ratio[after].max()),
        "peak_e": float(abs_e[after].max()),
        "time_outside": float(out_mask.sum() * dt),
        "reenter": reenter,
        "recover": recover,
        "band": band,
        "sat_share": float(tr.saturated[first2].mean()),
        "peak_u": float(np.abs(tr.u[first2]).max()),
        "tail_e": float(abs_e[tail_m].max()),
        "nominal_tail_e": float(nom_abs_e[tail_m].max()),
        "peak_switch": float(np.nanmax(tr.switch[after])),
        "theta_b_jump": float(np.nanmax(np.abs(tr.theta_norm[after, 1]
                                              - nominal.theta_norm[after, 1]))),
    }


def identical(a: Trace, b: Trace) -> bool:
    """Bitwise equality of every recorded signal."""
    return all(np.array_equal(getattr(a, f), getattr(b, f), equal_nan=True)
               for f in ("e", "rho", "u", "u_plant", "switch", "det", "saturated", "theta_norm"))


# --------------------------------------------------------------------------- plots


def _fig(rows: int, height: float = 2.3):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, height * rows), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(rows, 1, sharex=True)


AXES = ("x_p", "y_p", "θ")
COLORS = ("C0", "C1", "C2")


def plot_fault(tr: Trace, nominal: Trace, summary: dict[str, Any], path: Path,
               before: float = 1.0, after: float = 6.0, contrast: Trace | None = None) -> None:
    tf = tr.fault.t_f
    m = (tr.t >= tf - before) & (tr.t <= tf + after)
    t = tr.t[m]
    fig, ax = _fig(5, height=2.1)
    for a in ax:
        if tr.fault.length > 0:
            a.axvspan(tf, tf + tr.fault.length, color="r", alpha=0.12, lw=0)
        else:
            a.axvline(tf, color="r", alpha=0.5, lw=1)
        a.grid(alpha=0.3)
    for i in range(3):
        ax[0].plot(t, tr.e[m, i] / tr.rho[m, i], COLORS[i], lw=1, label=f"e/ρ {AXES[i]}")
        ax[0].plot(t, nominal.e[m, i] / nominal.rho[m, i], COLORS[i], lw=0.6, ls=":")
    ax[0].axhline(1.0, color="k", ls="--", lw=0.8)
    ax[0].axhline(-1.0, color="k", ls="--", lw=0.8)
    if summary["peak_ratio"] > 2.0:
        ax[0].set_yscale("symlog", linthresh=1.0)
        ax[1].set_yscale("symlog", linthresh=0.01, linscale=0.5)
    ax[0].set_ylabel("e_i / ρ_i")
    ax[0].legend(loc="upper right", fontsize=7, ncol=3)
    for i in range(3):
        ax[1].plot(t, tr.e[m, i], COLORS[i], lw=1, label=f"e {AXES[i]}")
    ax[1].plot(t, tr.rho[m, 0], "k--", lw=0.8, label="±ρ")
    ax[1].plot(t, -tr.rho[m, 0], "k--", lw=0.8)
    ax[1].set_ylabel("e [m, rad]")
    ax[1].legend(loc="upper right", fontsize=7, ncol=4)
    for i in range(3):
        ax[2].plot(t, tr.u[m, i], COLORS[i], lw=0.8, label=f"u_{i + 1} commanded")
        if not np.array_equal(tr.u[m, i], tr.u_plant[m, i]):
            ax[2].plot(t, tr.u_plant[m, i], COLORS[i], lw=1.2, ls="--",
                       label=f"u_{i + 1} at the wheel")
    ax[2].set_ylabel("u [V]")
    ax[2].legend(loc="upper right", fontsize=7, ncol=4)
    ax[3].plot(t, np.abs(tr.e[m]).max(axis=1), "k", lw=0.8, label="max|e| (fault)")
    ax[3].plot(t, np.abs(nominal.e[m]).max(axis=1), "0.6", lw=0.8, ls=":", label="nominal")
    if contrast is not None:
        ax[3].plot(t, np.abs(contrast.e[m]).max(axis=1), "C4", lw=0.8, label=contrast.title)
    ax[3].axhline(summary["band"], color="g", ls="--", lw=0.8, label="2x nominal")
    ax[3].set_yscale("log")
    ax[3].set_ylabel("max_i |e_i|")
    ax[3].legend(loc="upper right", fontsize=7, ncol=3)
    th = tr.theta_norm[m]
    keep = np.isfinite(th[:, 0])
    ax[4].plot(t[keep], th[keep, 0], "C3", lw=1, label="‖ϑ̂_a‖_F")
    ax[4].plot(t[keep], th[keep, 1], "C5", lw=1, label="‖ϑ̂_b‖_F")
    ax[4].set_yscale("log")
    ax[4].set_ylabel("estimates")
    tw = ax[4].twinx()
    tw.plot(t, tr.switch[m], "k", lw=0.7, label="ϱ (right)")
    tw.set_ylim(-0.05, 1.05)
    tw.set_ylabel("ϱ")
    h1, l1 = ax[4].get_legend_handles_labels()
    h2, l2 = tw.get_legend_handles_labels()
    ax[4].legend(h1 + h2, l1 + l2, loc="upper right", fontsize=7, ncol=3)
    ax[4].set_xlabel("t [s]")
    if summary["recovered"]:
        verdict = (f"back in the funnel after {summary['reenter']:.3f} s, within 2x "
                   f"nominal after {summary['recover']:.2f} s")
    else:
        verdict = "does NOT recover"
    fig.suptitle(
        f"{tr.title}\npeak |e|/ρ {summary['peak_ratio']:.3g}, {verdict}; tail max|e| "
        f"{summary['tail_e']:.2e} (nominal {summary['nominal_tail_e']:.2e})", fontsize=9)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def plot_restart(nominal: Trace, warm: Trace, cold: Trace, s_cold: dict[str, Any],
                 path: Path) -> None:
    tf = warm.fault.t_f
    m = (nominal.t >= tf - 1.0) & (nominal.t <= tf + 8.0)
    t = nominal.t[m]
    fig, ax = _fig(5, height=2.0)
    for a in ax:
        a.axvline(tf, color="r", alpha=0.5, lw=1)
        a.grid(alpha=0.3)
    for i in range(3):
        ax[0].plot(t, nominal.e[m, i], COLORS[i], lw=2.5, alpha=0.35,
                   label=f"uninterrupted {AXES[i]}")
        ax[0].plot(t, warm.e[m, i], COLORS[i], lw=0.8, ls="--", label=f"warm restart {AXES[i]}")
    ax[0].set_ylabel("e [m, rad]")
    ax[0].legend(loc="upper right", fontsize=7, ncol=3)
    diff = np.abs(warm.u - nominal.u).max(axis=1)[m]
    ax[1].plot(t, diff, "k", lw=1)
    ax[1].set_ylabel("max|Δu|, warm vs\nuninterrupted [V]")
    ax[1].set_ylim(-1, 1)
    ax[1].text(0.01, 0.75, "bitwise identical: every recorded signal equal, Δ = 0 exactly"
               if identical(nominal, warm) else "NOT identical",
               transform=ax[1].transAxes, fontsize=8)
    for i in range(3):
        ax[2].plot(t, cold.e[m, i], COLORS[i], lw=1, label=f"cold restart {AXES[i]}")
        ax[2].plot(t, nominal.e[m, i], COLORS[i], lw=0.6, ls=":")
    ax[2].set_ylabel("e [m, rad]")
    ax[2].legend(loc="upper right", fontsize=7, ncol=3, title="dotted: uninterrupted",
                 title_fontsize=7)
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
        f"(uninterrupted {s_cold['nominal_tail_e']:.2e})", fontsize=9)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


# --------------------------------------------------------------------------- main


def fmt_row(s: dict[str, Any]) -> str:
    ok = "yes" if s["recovered"] else "**no**"
    return (f"| {s['name']} | {s['peak_ratio']:.2f} | {s['time_outside']:.3f} | "
            f"{s['reenter']:.3f} | {s['recover']:.2f} | {s['sat_share']:.2f} | "
            f"{s['peak_u']:.1f} | {s['peak_switch']:.1e} | {s['tail_e']:.2e} "
            f"({s['tail_e'] / s['nominal_tail_e']:.2f}x) | {ok} |")


HEADER = ("| fault | peak \\|e\\|/ρ after t_f | time outside funnel [s] | back in funnel "
          "after [s] | within 2x nominal after [s] | saturated share, first 2 s | peak "
          "\\|u\\| [V] | peak ϱ | tail max\\|e\\| (vs nominal) | recovers |\n"
          "|---|---|---|---|---|---|---|---|---|---|")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "reliability")
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--t-fault", type=float, default=10.0)
    ap.add_argument("--freeze-above", type=float, default=0.9,
                    help="threshold of |e|/ρ for the emulated adaptation freeze (last table)")
    args = ap.parse_args(argv)

    u_max = omrctl.Params.paper(1).u_max
    wall0 = time.perf_counter()
    nominal = run(None, duration=args.duration)
    traces = {f.name: run(f, duration=args.duration) for f in all_faults(args.t_fault)}
    failures: list[str] = []
    rows = []
    contrasts = {"push": "push_inside", "stale": "stale_0.1s"}
    summaries: dict[str, dict[str, Any]] = {}
    for name, tr in traces.items():
        s = summarise(tr, nominal, u_max)
        s["recovered"] = bool(s["finite"] and s["tail_e"] <= 1.5 * s["nominal_tail_e"]
                              and (tr.ratio[tr.t >= tr.t[-1] - 5.0] < 1.0).all())
        summaries[name] = s
        rows.append(s)
        if not s["finite"]:
            failures.append(f"{name}: not finite")
        if not s["u_ok"]:
            failures.append(f"{name}: |u| > u_max")
    if not identical(traces["restart"], nominal):
        failures.append("restart: the warm restart is not bitwise identical")
    plot_restart(nominal, traces["restart"], traces["cold"], summaries["cold"],
                 args.out / "fault_restart.png")
    for name in ("wheel", "mass", "push", "stale"):
        s = summaries[name]
        long = not s["recovered"]
        plot_fault(traces[name], nominal, s, args.out / f"fault_{name}.png",
                   after=12.0 if long else 6.0,
                   contrast=traces[contrasts[name]] if name in contrasts else None)
    s_nom = summarise(nominal, nominal, u_max)
    print(f"nominal run: tail max|e| {s_nom['tail_e']:.2e}, max|e| over [t_f − 5 s, t_f) "
          f"{s_nom['band'] / 2:.2e}; {len(traces) + 1} runs of {args.duration:g} s in "
          f"{time.perf_counter() - wall0:.1f} s")
    print(f"warm restart bitwise identical to the uninterrupted run: "
          f"{identical(traces['restart'], nominal)}")
    print()
    print(HEADER)
    for s in rows:
        print(fmt_row(s))
    print()
    for s in rows:
        print(f"{s['name']}: peak |e| {s['peak_e']:.3e}, ‖ϑ̂_b‖ deviation from nominal "
              f"{s['theta_b_jump']:.3f}")
    print()
    print(f"A candidate core change, emulated through snapshot/restore: the adaptation "
          f"frozen on steps where max |e_i|/ρ_i > {args.freeze_above:g}:")
    print()
    print(HEADER)
    for f in all_faults(args.t_fault):
        if f.name in ("push", "stale", "push_inside", "stale_0.1s"):
            tr = run(f, duration=args.duration, freeze_above=args.freeze_above)
            s = summarise(tr, nominal, u_max)
            s["recovered"] = bool(s["finite"] and s["tail_e"] <= 1.5 * s["nominal_tail_e"]
                                  and (tr.ratio[tr.t >= tr.t[-1] - 5.0] < 1.0).all())
            print(fmt_row(s))
    print()
    print(f"wrote {args.out}/fault_*.png")
    if failures:
        print("FAILED:")
        for f in failures:
            print("  -", f)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
