"""Evaluation suite: baselines, ablations, Monte Carlo robustness and a control-rate sweep.

``omrctl evaluate [--quick]`` runs it and writes a Markdown report (``docs/EVALUATION.md``
by default) with its plots in an ``evaluation/`` directory beside it and the numbers in
``evaluation/results.json``.

**What runs.**  Every controller (:data:`CONTROLLERS`) drives the same plant
(:class:`omrctl.plant.PlantBank`, eq. (11) with Section 4's h, RK4 under a zero-order
hold) through the same bank step interface: the core's :class:`omrctl.ControllerBank`
for the adaptive controller and its ablations, :mod:`omrctl.baselines` for PID and
computed torque.  One *job* is one scenario (:data:`SCENARIOS`) under one condition
(:func:`conditions`) at one control rate; it steps all its controllers times all its
Monte Carlo runs as one batch, so every controller sees the same draws (paired
comparisons).  Jobs are spread over worker processes, with one progress bar.

**Monte Carlo draws** (run i, identical across controllers, scenarios and conditions
wherever they apply):

* initial pose ``xi(0) ~ U[0, 0.2]^3`` ("the initials are randomly generated within
  [0, 0.2]"), redrawn until ``|e_i(0)| < 0.95 rho_0`` on every axis (strictly inside the
  funnel, ERRATA 8: on the circle ``xi_1(0) = 0`` is on the wall), ``xi_dot(0) = 0``;
* initial estimates ``Params.paper(case, seed=seed * 10000 + i)``, i.e. ``U[0, 0.2)``;
* plant constants m, J, a_i, b_i each times ``U[0.7, 1.3]`` (:meth:`PlantParams.perturbed`;
  r and l exact), except in the "exact plant" condition.

**Metrics** (per run, from the *true* error ``e = xi - xi_d`` against the funnel rho(t)
of the scenario's case, whatever the controller is told; conventions of
:mod:`omrctl.metrics`): success (finite and ``|e_i| < rho_i`` at every sample), max
``|e_i|/rho_i``, tail max ``|e_i|`` (last ``tail_window`` s), IAE (summed over the three
axes), RMS of ``|e|``, max ``|u_i|``, control energy ``int |u|^2 dt``, chattering index
(max over wheels of the total variation of u_i per second, whole run and tail), the
share of time with ``varrho > 0.5`` and with the voltage limit active, min ``|det B_hat|``,
and after a push the time to re-enter the funnel for good.  A run *fails* (counted, its
message kept) when a step is rejected (``StepError``) or the voltage or plant state
stops being finite; the other metrics are summarised over the runs that completed.
"""

from __future__ import annotations

import functools
import json
import math
import multiprocessing as mp
import os
import platform
import subprocess
import time
from collections import Counter
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal, Protocol

import numpy as np
import numpy.typing as npt

from ._omrctl import ControllerBank, Params, __version__
from .baselines import ComputedTorqueBank, Funnel, PDGains, PIDBank, PIDGains, RobotModel
from .plant import DelayLine, PlantBank, PlantParams
from .progress import Progress, format_seconds
from .references import Circle, FigureEight, LineWithHeading, Reference

__all__ = [
    "ControllerSpec",
    "Scenario",
    "Push",
    "Condition",
    "SuiteConfig",
    "Draws",
    "Job",
    "TuneJob",
    "Trace",
    "ControllerRuns",
    "JobResult",
    "TuneResult",
    "Evaluation",
    "CONTROLLERS",
    "MAIN_CONTROLLERS",
    "EXTRA_CONTROLLERS",
    "SCENARIOS",
    "METRICS",
    "PUSH_FORCE",
    "conditions",
    "push_condition",
    "draw_runs",
    "run_job",
    "tune_bandwidth",
    "run_jobs",
    "build_jobs",
    "evaluate",
    "summarise",
    "results_dict",
    "write_report",
]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
Vec3T = tuple[float, float, float]
INF = math.inf

# --------------------------------------------------------------------------- specifications


@dataclass(frozen=True)
class ControllerSpec:
    """One controller of the comparison.

    Attributes:
        key: short identifier (tables, JSON).
        label: name in the report.
        kind: ``"core"`` (the Rust controller, ``Params.paper(case).replace(**overrides)``),
            ``"pid"`` or ``"ct"`` (:mod:`omrctl.baselines`).
        overrides: ``Params.replace`` arguments of a core variant.  ``u_max`` is the
            condition's unless overridden.
        use_eta: computed torque only: cancel the true h (True) or not.
        about: one line for the report.
    """

    key: str
    label: str
    kind: Literal["core", "pid", "ct"]
    overrides: tuple[tuple[str, Any], ...] = ()
    use_eta: bool = True
    about: str = ""

    def core_params(self, case: int, seed: int, u_max: float) -> Params:
        """The core parameters of this variant for one run."""
        kw: dict[str, Any] = dict(self.overrides)
        kw.setdefault("u_max", u_max)
        return Params.paper(case, seed=seed).replace(**kw)


_CONSTANT_BASIS = (("fls_position_centres", (0.0,) * 5), ("fls_velocity_centres", (0.0,) * 3))

CONTROLLERS: dict[str, ControllerSpec] = {
    c.key: c
    for c in (
        ControllerSpec("shipped", "omrctl (shipped)", "core",
                       about="the default discrete realisation: implicit adaptation, b_max = 8, "
                       "u_max = 12 V, boundary layer 0.05 (docs/derivation.md)"),
        ControllerSpec("literal", "literal paper", "core",
                       (("realisation", "forward_euler"), ("u_max", INF), ("b_max", INF),
                        ("boundary_layer", 0.0), ("recovery", False)),
                       about="forward Euler, no voltage limit, the paper's SMC gain, sign "
                       "function, no recovery guard (derivation.md §6)"),
        ControllerSpec("no_composite", "γ₂ = 0 (Lyapunov only)", "core", (("gamma_2", 0.0),),
                       about="the plain Lyapunov update, the paper's own comparison"),
        ControllerSpec("no_pp", "no prescribed perf.", "core",
                       (("prescribed_performance", False),),
                       about="plain sliding surface s = ė + λ_s e (G = I), no funnel"),
        ControllerSpec("no_switch", "no switch (u_a only)", "core",
                       (("smooth_switch", False), ("recovery", False)),
                       about="ϱ ≡ 1: u = u_a = −B̂⁻¹v alone (recovery off: it would set ϱ = 0)"),
        ControllerSpec("no_fuzzy", "constant basis", "core", _CONSTANT_BASIS,
                       about="all membership centres at 0, so Y_b is constant and η̂ is an "
                       "adaptive bias (no function approximation)"),
        ControllerSpec("pid", "PID (world frame)", "pid",
                       about="per-axis PID + reference acceleration feed-forward through the "
                       "nominal model, tuned as below, anti-windup"),
        ControllerSpec("ct", "computed torque (true model)", "ct",
                       about="u = B⁻¹(ξ̈_d − K_d ė − K_p e − η) with each run's true B and η"),
        ControllerSpec("ct_no_eta", "computed torque, h unknown", "ct", use_eta=False,
                       about="as above with h left out (friction still cancelled)"),
    )
}
"""Every controller the suite knows, by key."""

MAIN_CONTROLLERS = ("shipped", "literal", "no_composite", "no_pp", "no_switch", "pid", "ct")
"""The comparison set of every job."""

EXTRA_CONTROLLERS = ("no_fuzzy", "ct_no_eta")
"""Added in the undisturbed conditions, for claim (iv)."""


@dataclass(frozen=True)
class Scenario:
    """A reference trajectory with the funnel (15) of one of the paper's cases."""

    key: str
    label: str
    case: int
    reference: Reference

    @property
    def funnel(self) -> Funnel:
        """The funnel of the scenario's case."""
        return Funnel.of(Params.paper(self.case))


SCENARIOS: dict[str, Scenario] = {
    s.key: s
    for s in (
        Scenario("circle1", "Case 1 circle", 1, Circle()),
        Scenario("circle2", "Case 2 circle", 2, Circle()),
        Scenario("figure8", "figure-eight", 1, FigureEight(a=0.5, omega=0.4)),
        Scenario("line", "line + heading change", 1,
                 LineWithHeading(speed=0.2, heading_end=math.pi / 2, t_turn=4.0, turn_duration=4.0)),
    )
}
"""Section 4's circle in both cases (ρ_∞ = 0.05 / 0.02), a figure-eight (lemniscate of
Gerono, 0.5 m, 0.4 rad/s, fixed heading) and a 0.2 m/s straight line with a 90° heading
change between 4 s and 8 s (quintic, C²); the last two use Case 1's funnel."""


@dataclass(frozen=True)
class Push:
    """An external force pulse ``force`` on [start, start + width) (a push)."""

    force: Vec3T
    start: float
    width: float = 0.2

    def at(self, t: float) -> FloatArray:
        """d(t), shape (3,)."""
        on = self.start <= t < self.start + self.width
        return np.asarray(self.force if on else (0.0, 0.0, 0.0), dtype=np.float64)


@dataclass(frozen=True)
class Condition:
    """How the plant and the measurements differ from the ideal.

    Attributes:
        key, label: identifiers.
        spread: plant constants m, J, a_i, b_i times U[1 - spread, 1 + spread].
        push: force pulse, or None.
        u_max: every controller's voltage limit [V] (the literal variant has none).
        supply: the plant clips each wheel voltage to ±supply [V] (inf: no clip).
        sigma_xi, sigma_xi_dot: white measurement noise on ξ and ξ̇ (per axis).
        delay: measurement delay in samples.
        extras: also run :data:`EXTRA_CONTROLLERS`.
    """

    key: str
    label: str
    spread: float = 0.3
    push: Push | None = None
    u_max: float = 12.0
    supply: float = INF
    sigma_xi: Vec3T = (0.0, 0.0, 0.0)
    sigma_xi_dot: Vec3T = (0.0, 0.0, 0.0)
    delay: int = 0
    extras: bool = False

    @property
    def undisturbed(self) -> bool:
        """No push, noise, delay or extra limit: a nominal Monte Carlo condition."""
        return (self.push is None and self.delay == 0 and self.u_max == 12.0
                and self.supply == INF and not any(self.sigma_xi) and not any(self.sigma_xi_dot))


PUSH_FORCE = 150.0
"""The push of the "push" condition: 150 N along x_p for 0.2 s at half time (30 N s, 3 m/s
on the nominal 10 kg robot).  On the exact plant the shipped controller stays inside the
Case 1 funnel up to 140 N and leaves it from 150 N on; the push sweep
(``SuiteConfig.push_forces``) shows the whole range."""

PUSH_WIDTH = 0.2
"""Duration of every push [s]."""

NOISE_XI: Vec3T = (1e-3, 1e-3, 2e-3)
"""Pose noise: 1 mm, 1 mm, 2 mrad (one standard deviation)."""

NOISE_XI_DOT: Vec3T = (1e-2, 1e-2, 2e-2)
"""Velocity noise: 10 mm/s, 10 mm/s, 20 mrad/s."""


def push_condition(force: float, duration: float, key: str | None = None) -> Condition:
    """±30 % plant and a push of ``force`` N along x_p at half time."""
    return Condition(key or f"push{force:g}", f"±30 % + {force:g} N push",
                     push=Push((force, 0.0, 0.0), 0.5 * duration, PUSH_WIDTH))


def conditions(duration: float) -> dict[str, Condition]:
    """The conditions of a suite whose runs last ``duration`` s (the push is at half time)."""
    return {
        c.key: c
        for c in (
            Condition("exact", "exact plant", spread=0.0, extras=True),
            Condition("mc", "±30 % plant", extras=True),
            push_condition(PUSH_FORCE, duration, key="push"),
            Condition("sat6", "±30 % + 6 V supply", u_max=6.0, supply=6.0),
            Condition("noise", "±30 % + sensor noise", sigma_xi=NOISE_XI, sigma_xi_dot=NOISE_XI_DOT),
            Condition("delay", "±30 % + 1-sample delay", delay=1),
        )
    }


@dataclass(frozen=True)
class SuiteConfig:
    """Sizes of a suite run (:meth:`full` or :meth:`quick`)."""

    name: str
    n_runs: int
    duration: float
    rate_hz: float
    scenarios: tuple[str, ...]
    disturbed_scenarios: tuple[str, ...]
    sweep_rates: tuple[float, ...]
    sweep_runs: int
    sweep_scenarios: tuple[str, ...]
    push_forces: tuple[float, ...]
    push_runs: int
    tune_omegas: tuple[float, ...]
    seed: int = 2023
    tail_window: float = 5.0
    max_sat_share: float = 0.05
    knee: float = 0.05

    @classmethod
    def full(cls) -> SuiteConfig:
        """200 runs of 20 s per job, every scenario under every condition; 50 runs per rate
        and per push force on the circles."""
        return cls(
            name="full",
            n_runs=200,
            duration=20.0,
            rate_hz=1000.0,
            scenarios=tuple(SCENARIOS),
            disturbed_scenarios=tuple(SCENARIOS),
            sweep_rates=(100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0, 10000.0),
            sweep_runs=50,
            sweep_scenarios=("circle1", "circle2"),
            push_forces=(50.0, 100.0, 130.0, 150.0, 200.0, 300.0),
            push_runs=50,
            tune_omegas=tuple(float(w) for w in np.geomspace(0.5, 128.0, 25)),
        )

    @classmethod
    def quick(cls) -> SuiteConfig:
        """The pipeline check: 20 runs of 6 s, disturbances on the Case 1 circle only,
        two rates and two push forces of 4 runs."""
        return cls(
            name="quick",
            n_runs=20,
            duration=6.0,
            rate_hz=1000.0,
            scenarios=tuple(SCENARIOS),
            disturbed_scenarios=("circle1",),
            sweep_rates=(200.0, 2000.0),
            sweep_runs=4,
            sweep_scenarios=("circle1",),
            push_forces=(100.0, 300.0),
            push_runs=4,
            tune_omegas=tuple(float(w) for w in np.geomspace(0.5, 128.0, 9)),
            tail_window=2.0,
        )


# --------------------------------------------------------------------------- draws


@dataclass(frozen=True)
class Draws:
    """The Monte Carlo draws of n runs (see the module docstring)."""

    xi0: FloatArray
    seeds: tuple[int, ...]
    plants: tuple[PlantParams, ...]


def draw_runs(scenario: Scenario, n: int, seed: int, spread: float, margin: float = 0.95) -> Draws:
    """Initial poses (strictly inside the funnel), estimate seeds and plant constants of
    runs 0..n-1.  Run i's draws depend only on (seed, i), the reference's start and
    ``spread``."""
    r0 = np.asarray(scenario.reference(0.0)[0], dtype=np.float64)
    rho0 = np.asarray(scenario.funnel.rho_0)
    xi0 = np.empty((n, 3))
    for i in range(n):
        rng = np.random.default_rng([seed, 0, i])
        while True:
            x = rng.uniform(0.0, 0.2, 3)
            if np.all(np.abs(x - r0) < margin * rho0):
                break
        xi0[i] = x
    plants = tuple(
        PlantParams().perturbed(np.random.default_rng([seed, 2, i]), spread=spread)
        if spread > 0.0 else PlantParams()
        for i in range(n)
    )
    return Draws(xi0, tuple(seed * 10000 + i for i in range(n)), plants)


# --------------------------------------------------------------------------- batch loop


class _BankOut(Protocol):
    @property
    def u(self) -> FloatArray: ...
    @property
    def switch(self) -> FloatArray: ...
    @property
    def det(self) -> FloatArray: ...
    @property
    def saturated(self) -> BoolArray: ...
    @property
    def ok(self) -> BoolArray: ...
    @property
    def error(self) -> list[str | None]: ...


class _StepBank(Protocol):
    def step(
        self,
        t: float,
        xi: npt.ArrayLike,
        xi_dot: npt.ArrayLike,
        xi_d: npt.ArrayLike,
        xi_d_dot: npt.ArrayLike,
        xi_d_ddot: npt.ArrayLike,
    ) -> _BankOut: ...


@dataclass
class Trace:
    """Decimated signals of one run: t (m,), true e (m, 3), rho (m, 3), u (m, 3),
    switch (m,)."""

    t: FloatArray
    e: FloatArray
    rho: FloatArray
    u: FloatArray
    switch: FloatArray


METRICS = (
    "completed", "success", "max_ratio", "tail_max_e", "iae", "rms", "max_u", "energy",
    "chatter", "tail_chatter", "switch_share", "sat_share", "min_det", "left_funnel",
    "recovery", "fail_time",
)
"""Per-run metric names (booleans as 0/1); see the module docstring."""


@dataclass
class _Batch:
    metrics: dict[str, FloatArray]
    errors: list[str | None]
    traces: dict[int, Trace]


class _Noise:
    """White measurement noise, one draw per run index shared by every controller."""

    def __init__(self, sigma: FloatArray, n_runs: int, n_groups: int, seed: Sequence[int]) -> None:
        self.sigma = sigma
        self.n_runs = n_runs
        self.n_groups = n_groups
        self.rng = np.random.default_rng(list(seed))

    def __call__(self, xi: FloatArray, xi_dot: FloatArray) -> tuple[FloatArray, FloatArray]:
        d = np.tile(self.rng.standard_normal((self.n_runs, 6)) * self.sigma, (self.n_groups, 1))
        return xi + d[:, :3], xi_dot + d[:, 3:]


def _run_batch(
    blocks: Sequence[tuple[_StepBank, slice]],
    plant: PlantBank,
    reference: Reference,
    funnel: Funnel,
    xi0: FloatArray,
    *,
    rate_hz: float,
    duration: float,
    tail_window: float,
    supply: float = INF,
    noise: _Noise | None = None,
    delay: int = 0,
    push_start: float = INF,
    trace_rows: Sequence[int] = (),
    trace_hz: float = 500.0,
    tick: Callable[[int], None] | None = None,
) -> _Batch:
    """Steps N rows (the blocks' slices partition 0..N-1) against ``plant`` for
    ``duration`` s at ``rate_hz``, with the loop of :func:`omrctl.simulate.simulate`,
    and accumulates the per-run metrics."""
    n_rows = int(plant.n or 0)
    dt = 1.0 / rate_hz
    n = int(round(duration * rate_hz))
    ts_last = n * dt
    plant.reset(xi0, 0.0, 0.0)
    every = max(1, int(round(rate_hz / trace_hz)))
    stride = max(1, n // 200)
    tr_rows = list(trace_rows)
    tr_t: list[float] = []
    tr_e: list[FloatArray] = []
    tr_rho: list[FloatArray] = []
    tr_u: list[FloatArray] = []
    tr_q: list[FloatArray] = []

    alive = np.ones(n_rows, dtype=np.bool_)
    errors: list[str | None] = [None] * n_rows
    fail_time = np.full(n_rows, np.nan)
    max_ratio = np.zeros(n_rows)
    held = np.ones(n_rows, dtype=np.bool_)
    tail_max = np.zeros(n_rows)
    iae = np.zeros(n_rows)
    sq = np.zeros(n_rows)
    count = np.zeros(n_rows)
    max_u = np.zeros(n_rows)
    energy = np.zeros(n_rows)
    tv = np.zeros((n_rows, 3))
    tail_tv = np.zeros((n_rows, 3))
    q_time = np.zeros(n_rows)
    sat_time = np.zeros(n_rows)
    min_det = np.full(n_rows, INF)
    left = np.zeros(n_rows, dtype=np.bool_)
    last_out = np.full(n_rows, np.nan)
    prev_abs_e = np.zeros((n_rows, 3))
    prev_u = np.zeros((n_rows, 3))
    tail_k0 = -1

    u = np.zeros((n_rows, 3))
    q = np.zeros(n_rows)
    det = np.zeros(n_rows)
    sat = np.zeros(n_rows, dtype=np.bool_)
    ok = np.ones(n_rows, dtype=np.bool_)
    line: DelayLine[tuple[FloatArray, FloatArray]] | None = DelayLine(delay) if delay > 0 else None

    with np.errstate(all="ignore"):
        for k in range(n + 1):
            t = k * dt
            xi, xid = plant.xi, plant.xi_dot
            xm, xdm = noise(xi, xid) if noise is not None else (xi, xid)
            if line is not None:
                xm, xdm = line.push((xm.copy(), xdm.copy()))
            r, rd, rdd = (np.broadcast_to(np.asarray(v, dtype=np.float64), (n_rows, 3))
                          for v in reference(t))
            for bank, sl in blocks:
                out = bank.step(t, xm[sl], xdm[sl], r[sl], rd[sl], rdd[sl])
                u[sl] = out.u
                q[sl] = out.switch
                det[sl] = out.det
                sat[sl] = out.saturated
                ok[sl] = out.ok
                if not out.ok.all():
                    for j in np.flatnonzero(~out.ok & alive[sl]).tolist():
                        errors[sl.start + j] = out.error[j]
            if supply < INF:
                sat |= (np.abs(u) > supply).any(axis=1)
                u = np.clip(u, -supply, supply)
            bad = alive & ~(ok & np.isfinite(u).all(axis=1))
            if bad.any():
                for j in np.flatnonzero(bad).tolist():
                    errors[j] = errors[j] or "voltage not finite"
                fail_time[bad] = t
                alive &= ~bad
            if not alive.all():
                # a dead row is parked on the reference with u = 0 (below), so it adds
                # nothing to the sums and maxima from here on
                dead = ~alive
                u[dead] = 0.0
                q[dead] = 0.0
                sat[dead] = False
                det[dead] = np.nan

            # metrics of sample k
            e = xi - r
            abs_e = np.abs(e)
            rho = funnel.rho(t)
            np.maximum(max_ratio, (abs_e / rho).max(axis=1), out=max_ratio)
            outside = (abs_e >= rho).any(axis=1)
            held &= ~outside
            np.maximum(max_u, np.abs(u).max(axis=1), out=max_u)
            np.fmin(min_det, np.abs(det), out=min_det)
            count += alive
            sq += (e * e).sum(axis=1)
            if k > 0:
                iae += (abs_e + prev_abs_e).sum(axis=1) * (0.5 * dt)
                du = np.abs(u - prev_u)
                tv += du
                if tail_k0 >= 0:
                    tail_tv += du
            if t >= ts_last - tail_window:
                if tail_k0 < 0:
                    tail_k0 = k
                np.maximum(tail_max, abs_e.max(axis=1), out=tail_max)
            if t >= push_start:
                left |= outside
                last_out[outside] = t
            if k < n:
                energy += (u * u).sum(axis=1) * dt
                q_time[q > 0.5] += dt
                sat_time[sat] += dt
            prev_abs_e = abs_e
            prev_u = u.copy()
            if tr_rows and k % every == 0:
                gone = ~alive[tr_rows]  # a failed run's trace ends at the failure
                tr_t.append(t)
                tr_e.append(np.where(gone[:, None], np.nan, e[tr_rows]))
                tr_rho.append(rho.copy())
                tr_u.append(np.where(gone[:, None], np.nan, u[tr_rows]))
                tr_q.append(np.where(gone, np.nan, q[tr_rows]))
            if k == n:
                break

            plant.advance(u, dt)
            fin = np.isfinite(plant.xi).all(axis=1) & np.isfinite(plant.xi_dot).all(axis=1)
            badp = alive & ~fin
            if badp.any():
                for j in np.flatnonzero(badp).tolist():
                    errors[j] = "plant state not finite (diverged)"
                fail_time[badp] = t + dt
                alive &= ~badp
            if not alive.all():
                # park dead rows on the reference so that they stay finite
                r1 = np.asarray(reference(t + dt)[0], dtype=np.float64)
                plant.xi = np.where(alive[:, None], plant.xi, r1)
                plant.xi_dot = np.where(alive[:, None], plant.xi_dot, 0.0)
            if tick is not None and (k + 1) % stride == 0:
                tick(stride)
    if tick is not None:
        tick(n + 1 - (n // stride) * stride)

    tail_span = ts_last - tail_k0 * dt
    recovery = np.where(left, last_out + dt - push_start, 0.0)
    recovery = np.where(left & (last_out >= ts_last), INF, recovery)
    metrics: dict[str, FloatArray] = {
        "completed": alive.astype(np.float64),
        "success": (alive & held).astype(np.float64),
        "max_ratio": max_ratio,
        "tail_max_e": tail_max,
        "iae": iae,
        "rms": np.sqrt(sq / np.maximum(count, 1.0)),
        "max_u": max_u,
        "energy": energy,
        "chatter": tv.max(axis=1) / ts_last,
        "tail_chatter": tail_tv.max(axis=1) / tail_span if tail_span > 0 else np.zeros(n_rows),
        "switch_share": q_time / ts_last,
        "sat_share": sat_time / ts_last,
        "min_det": np.where(np.isinf(min_det), np.nan, min_det),
        "left_funnel": left.astype(np.float64),
        "recovery": recovery if push_start < INF else np.full(n_rows, np.nan),
        "fail_time": fail_time,
    }
    traces = {
        row: Trace(
            t=np.asarray(tr_t),
            e=np.asarray([s[i] for s in tr_e]),
            rho=np.asarray(tr_rho),
            u=np.asarray([s[i] for s in tr_u]),
            switch=np.asarray([s[i] for s in tr_q]),
        )
        for i, row in enumerate(tr_rows)
    }
    return _Batch(metrics, errors, traces)


# --------------------------------------------------------------------------- jobs


def _cost(n_steps: int, n_rows: int, rate_hz: float) -> float:
    """Rough wall-time model of a batch [µs]: the controllers' step plus the plant's RK4
    steps (at most 1 ms each)."""
    substeps = max(1, math.ceil(1000.0 / rate_hz - 1e-9))
    return n_steps * (2.5 * n_rows + 150.0 + substeps * (1.0 * n_rows + 80.0))


@dataclass(frozen=True)
class Job:
    """One batch: a scenario under a condition at a rate, every controller times every run.

    ``group`` is ``"main"`` (the Monte Carlo at the nominal rate), ``"sweep"`` (the rate
    sweep) or ``"push"`` (the push-force sweep).
    ``pid_omega`` and ``ct_omega`` are the tuned bandwidths of the baselines; ``trace``
    keeps run 0's signals of every controller (for the plots).
    """

    group: Literal["main", "sweep", "push"]
    scenario: str
    condition: Condition
    controllers: tuple[str, ...]
    n_runs: int
    rate_hz: float
    duration: float
    seed: int
    tail_window: float
    pid_omega: float
    ct_omega: float
    trace: bool = False

    @property
    def n_steps(self) -> int:
        """Control steps of every run."""
        return int(round(self.duration * self.rate_hz)) + 1

    @property
    def cost(self) -> float:
        """Estimated wall time [µs] (for scheduling and the progress bar)."""
        return _cost(self.n_steps, len(self.controllers) * self.n_runs, self.rate_hz)

    @property
    def title(self) -> str:
        """For messages."""
        return f"{self.scenario}/{self.condition.key}@{self.rate_hz:g}Hz"


@dataclass
class ControllerRuns:
    """The runs of one controller in one job: per-run ``metrics`` (:data:`METRICS`), the
    rejection message of each failed run (None if it completed), and the trace of run 0."""

    key: str
    metrics: dict[str, FloatArray]
    errors: list[str | None]
    trace: Trace | None


@dataclass
class JobResult:
    """A job's results by controller key, and its wall time [s]."""

    job: Job
    runs: dict[str, ControllerRuns]
    wall_time: float


def run_job(job: Job, tick: Callable[[int], None] | None = None) -> JobResult:
    """Runs one job in this process; ``tick(k)`` is called as k more steps are done."""
    t0 = time.perf_counter()
    sc = SCENARIOS[job.scenario]
    cond = job.condition
    n = job.n_runs
    draws = draw_runs(sc, n, job.seed, cond.spread)
    specs = [CONTROLLERS[k] for k in job.controllers]
    ordered = [s for s in specs if s.kind == "core"] + [s for s in specs if s.kind != "core"]
    offset = {s.key: i * n for i, s in enumerate(ordered)}
    funnel = sc.funnel
    blocks: list[tuple[_StepBank, slice]] = []
    core = [s for s in ordered if s.kind == "core"]
    if core:
        params = [s.core_params(sc.case, seed, cond.u_max) for s in core for seed in draws.seeds]
        blocks.append((ControllerBank(params), slice(0, len(params))))
    for s in ordered[len(core):]:
        sl = slice(offset[s.key], offset[s.key] + n)
        bank: _StepBank
        if s.kind == "pid":
            bank = PIDBank(PIDGains.from_bandwidth(job.pid_omega), n, funnel=funnel, u_max=cond.u_max)
        else:
            bank = ComputedTorqueBank(PDGains.from_bandwidth(job.ct_omega), RobotModel.of(draws.plants),
                                      use_eta=s.use_eta, funnel=funnel, u_max=cond.u_max)
        blocks.append((bank, sl))
    push = cond.push
    plant = PlantBank(list(draws.plants) * len(ordered), disturbance=push.at if push else None)
    sigma = np.asarray(cond.sigma_xi + cond.sigma_xi_dot, dtype=np.float64)
    noise = _Noise(sigma, n, len(ordered), (job.seed, 3)) if sigma.any() else None
    batch = _run_batch(
        blocks, plant, sc.reference, funnel, np.tile(draws.xi0, (len(ordered), 1)),
        rate_hz=job.rate_hz, duration=job.duration, tail_window=job.tail_window,
        supply=cond.supply, noise=noise, delay=cond.delay,
        push_start=push.start if push else INF,
        trace_rows=[offset[s.key] for s in ordered] if job.trace else (),
        tick=tick,
    )
    runs = {}
    for s in specs:
        sl = slice(offset[s.key], offset[s.key] + n)
        runs[s.key] = ControllerRuns(
            key=s.key,
            metrics={k: v[sl].copy() for k, v in batch.metrics.items()},
            errors=batch.errors[sl],
            trace=batch.traces.get(offset[s.key]),
        )
    return JobResult(job, runs, time.perf_counter() - t0)


# --------------------------------------------------------------------------- tuning

TUNE_XI0: Vec3T = (0.1, 0.1, 0.1)
"""Initial pose of the tuning run (the reproduction's, docs/derivation.md §7)."""


@dataclass(frozen=True)
class TuneJob:
    """The bandwidth grid of one baseline on the nominal Case 1 circle."""

    kind: Literal["pid", "ct"]
    omegas: tuple[float, ...]
    rate_hz: float
    duration: float
    tail_window: float
    max_sat_share: float
    knee: float

    @property
    def n_steps(self) -> int:
        """Control steps of the run."""
        return int(round(self.duration * self.rate_hz)) + 1

    @property
    def cost(self) -> float:
        """Estimated wall time [µs]."""
        return _cost(self.n_steps, len(self.omegas), self.rate_hz)

    @property
    def title(self) -> str:
        """For messages."""
        return f"tune {self.kind}"


@dataclass
class TuneResult:
    """One baseline's tuning grid: per omega the IAE (summed over axes), the share of
    time at the voltage limit, whether it completed and held the funnel; the chosen
    omega and the rule that chose it."""

    kind: str
    omegas: list[float]
    iae: list[float]
    sat_share: list[float]
    completed: list[bool]
    success: list[bool]
    chosen: float
    rule: str


def tune_bandwidth(job: TuneJob, tick: Callable[[int], None] | None = None) -> TuneResult:
    """Picks a baseline's bandwidth omega: one run per grid point on the nominal Case 1
    circle (exact plant, ``xi(0) = TUNE_XI0``, 12 V); among the runs that complete with
    the voltage limit active at most ``max_sat_share`` of the time, the smallest omega
    whose IAE is within ``knee`` of the best one (the knee of the curve: more bandwidth
    buys less than that)."""
    sc = SCENARIOS["circle1"]
    n = len(job.omegas)
    funnel = sc.funnel
    bank: _StepBank
    if job.kind == "pid":
        bank = PIDBank([PIDGains.from_bandwidth(w) for w in job.omegas], n, funnel=funnel)
    else:
        bank = ComputedTorqueBank([PDGains.from_bandwidth(w) for w in job.omegas],
                                  RobotModel.of(PlantParams(), n), funnel=funnel)
    plant = PlantBank(PlantParams(), n=n)
    batch = _run_batch([(bank, slice(0, n))], plant, sc.reference, funnel, np.tile(TUNE_XI0, (n, 1)),
                       rate_hz=job.rate_hz, duration=job.duration, tail_window=job.tail_window,
                       tick=tick)
    m = batch.metrics
    iae = m["iae"]
    feasible = (m["completed"] > 0.5) & (m["sat_share"] <= job.max_sat_share) & np.isfinite(iae)
    if not feasible.any():
        raise RuntimeError(f"tuning {job.kind}: no feasible bandwidth in the grid")
    best = float(iae[feasible].min())
    good = np.flatnonzero(feasible & (iae <= (1.0 + job.knee) * best))
    chosen = float(job.omegas[int(good[0])])
    rule = (f"smallest ω with IAE within {100 * job.knee:g} % of the best among runs with the "
            f"limit active ≤ {100 * job.max_sat_share:g} % of the time")
    return TuneResult(job.kind, list(job.omegas), [float(x) for x in iae],
                      [float(x) for x in m["sat_share"]], [bool(x) for x in m["completed"] > 0.5],
                      [bool(x) for x in m["success"] > 0.5], chosen, rule)


# --------------------------------------------------------------------------- parallel runner

_QUEUE: Any = None


def _init_worker(q: Any) -> None:
    global _QUEUE
    _QUEUE = q


def _worker(index: int, job: Job | TuneJob) -> JobResult | TuneResult:
    q = _QUEUE

    def tick(k: int) -> None:
        q.put((index, k))

    if isinstance(job, TuneJob):
        return tune_bandwidth(job, tick)
    return run_job(job, tick)


def run_jobs(
    jobs: Sequence[Job | TuneJob],
    *,
    workers: int = 1,
    progress: bool | None = None,
    label: str = "evaluate",
) -> list[JobResult | TuneResult]:
    """Runs ``jobs`` on ``workers`` processes (1: in this process), longest first, with a
    progress bar on stderr; returns the results in the order of ``jobs``."""
    weights = [j.cost / j.n_steps for j in jobs]
    total = sum(j.cost for j in jobs)
    bar = Progress(max(1, int(total)), enabled=progress, label=label, min_seconds=1.0)
    done = 0.0

    def advance(index: int, k: int) -> None:
        nonlocal done
        done += k * weights[index]
        if done >= bar.next_check:
            bar.update(int(done))

    results: list[JobResult | TuneResult | None] = [None] * len(jobs)
    order = sorted(range(len(jobs)), key=lambda i: -jobs[i].cost)
    if workers <= 1:
        for i in order:
            job = jobs[i]
            tick = functools.partial(advance, i)
            results[i] = tune_bandwidth(job, tick) if isinstance(job, TuneJob) else run_job(job, tick)
    else:
        ctx = mp.get_context()
        q = ctx.Queue()
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                 initializer=_init_worker, initargs=(q,)) as ex:
            pending: dict[Future[JobResult | TuneResult], int] = {
                ex.submit(_worker, i, jobs[i]): i for i in order
            }
            while pending:
                finished, _ = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
                while not q.empty():
                    advance(*q.get())
                for f in finished:
                    results[pending.pop(f)] = f.result()
            while not q.empty():
                advance(*q.get())
    bar.close()
    return [r for r in results if r is not None]


# --------------------------------------------------------------------------- the suite


@dataclass
class Evaluation:
    """Everything one suite run measured."""

    config: SuiteConfig
    tuning: dict[str, TuneResult]
    results: list[JobResult]
    wall_time: float
    workers: int
    started: str = ""
    meta: dict[str, str] = field(default_factory=dict)

    def main(self, scenario: str, condition: str) -> JobResult | None:
        """The 1 kHz Monte Carlo job of a scenario and condition, if it ran."""
        for r in self.results:
            if r.job.group == "main" and r.job.scenario == scenario and r.job.condition.key == condition:
                return r
        return None

    def sweep(self, scenario: str) -> list[JobResult]:
        """The rate-sweep jobs of a scenario, by increasing rate."""
        out = [r for r in self.results if r.job.group == "sweep" and r.job.scenario == scenario]
        return sorted(out, key=lambda r: r.job.rate_hz)

    def pushes(self) -> list[JobResult]:
        """The push-sweep jobs, by increasing force."""
        out = [r for r in self.results if r.job.group == "push"]
        return sorted(out, key=lambda r: _push_force(r.job))


def build_jobs(config: SuiteConfig, pid_omega: float, ct_omega: float) -> list[Job]:
    """The suite's jobs: every scenario in the undisturbed conditions, the disturbed
    conditions on ``config.disturbed_scenarios``, the rate sweep and the push sweep (on
    the Case 1 circle)."""
    conds = conditions(config.duration)

    def job(group: Literal["main", "sweep", "push"], scenario: str, cond: Condition,
            controllers: tuple[str, ...], n_runs: int, rate_hz: float, trace: bool) -> Job:
        return Job(group, scenario, cond, controllers, n_runs, rate_hz, config.duration, config.seed,
                   config.tail_window, pid_omega, ct_omega, trace)

    jobs = []
    for sc in config.scenarios:
        for cond in conds.values():
            if not cond.undisturbed and sc not in config.disturbed_scenarios:
                continue
            ctrls = MAIN_CONTROLLERS + (EXTRA_CONTROLLERS if cond.extras else ())
            traced = sc == "circle1" and cond.key in ("exact", "push")  # plotted
            jobs.append(job("main", sc, cond, ctrls, config.n_runs, config.rate_hz, traced))
    for sc in config.sweep_scenarios:
        for rate in config.sweep_rates:
            jobs.append(job("sweep", sc, conds["mc"], MAIN_CONTROLLERS, config.sweep_runs, rate, False))
    for force in config.push_forces:
        jobs.append(job("push", "circle1", push_condition(force, config.duration), MAIN_CONTROLLERS,
                        config.push_runs, config.rate_hz, True))
    return jobs


def _push_force(job: Job) -> float:
    push = job.condition.push
    return float(np.linalg.norm(push.force)) if push is not None else 0.0


def _git_commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             timeout=5, cwd=Path(__file__).resolve().parent)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() or "unknown"


def evaluate(config: SuiteConfig, *, workers: int | None = None, progress: bool | None = None) -> Evaluation:
    """Tunes the baselines, then runs every job of ``config``."""
    nw = workers if workers is not None else (os.cpu_count() or 1)
    t0 = time.perf_counter()
    started = time.strftime("%Y-%m-%d %H:%M:%S %Z")
    tune_jobs = [TuneJob(kind, config.tune_omegas, config.rate_hz, config.duration, config.tail_window,
                         config.max_sat_share, config.knee) for kind in ("pid", "ct")]
    tuned = run_jobs(tune_jobs, workers=min(nw, 2), progress=progress, label="tune    ")
    tuning = {t.kind: t for t in tuned if isinstance(t, TuneResult)}
    jobs = build_jobs(config, tuning["pid"].chosen, tuning["ct"].chosen)
    results = [r for r in run_jobs(jobs, workers=nw, progress=progress) if isinstance(r, JobResult)]
    meta = {
        "omrctl": __version__,
        "commit": _git_commit(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs",
        "processor": platform.processor() or platform.machine(),
    }
    return Evaluation(config, tuning, results, time.perf_counter() - t0, nw, started, meta)


# --------------------------------------------------------------------------- summaries

SUMMARY_METRICS = (
    "max_ratio", "tail_max_e", "iae", "rms", "max_u", "energy", "chatter", "tail_chatter",
    "switch_share", "sat_share", "min_det",
)
"""Metrics summarised over the completed runs (median, quartiles, extremes)."""


def _stats(v: FloatArray) -> dict[str, float] | None:
    v = v[~np.isnan(v)]
    if v.size == 0:
        return None
    q1, med, q3 = np.percentile(v, [25.0, 50.0, 75.0])
    return {"median": float(med), "q1": float(q1), "q3": float(q3), "min": float(v.min()),
            "max": float(v.max())}


def summarise(cr: ControllerRuns) -> dict[str, Any]:
    """Counts (runs, completed, success, left the funnel after the push, re-entered), the
    failure messages with their counts, and :func:`_stats` of every summary metric over
    the completed runs (the re-entry time over the runs that re-entered)."""
    m = cr.metrics
    comp = m["completed"] > 0.5
    left = comp & (m["left_funnel"] > 0.5)
    back = left & np.isfinite(m["recovery"])
    out: dict[str, Any] = {
        "runs": int(comp.size),
        "completed": int(comp.sum()),
        "success": int((m["success"] > 0.5).sum()),
        "left_funnel": int(left.sum()),
        "re_entered": int(back.sum()),
        "errors": dict(Counter(e for e in cr.errors if e)),
    }
    for name in SUMMARY_METRICS:
        out[name] = _stats(m[name][comp])
    out["recovery"] = _stats(m["recovery"][back])
    return out


def _paired(a: ControllerRuns, b: ControllerRuns, metric: str) -> FloatArray:
    """Per-run ratio metric(a) / metric(b) over the runs both completed."""
    both = (a.metrics["completed"] > 0.5) & (b.metrics["completed"] > 0.5)
    with np.errstate(divide="ignore", invalid="ignore"):
        r: FloatArray = a.metrics[metric][both] / b.metrics[metric][both]
    return r[np.isfinite(r)]


# --------------------------------------------------------------------------- formatting


def _fmt(x: float | None, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if math.isinf(x):
        return "∞"
    if x == 0.0:
        return "0"
    a = abs(x)
    if a >= 10.0**5 or a < 10.0**-3:
        return f"{x:.{digits - 1}e}"
    return f"{x:.{digits}g}"


def _pct(k: int, n: int) -> str:
    return "—" if n == 0 else f"{100.0 * k / n:.0f} %"


def _med(s: dict[str, Any], name: str) -> float | None:
    st = s.get(name)
    return None if st is None else float(st["median"])


def _worst(s: dict[str, Any], name: str) -> float | None:
    st = s.get(name)
    return None if st is None else float(st["max"])


def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    def esc(c: str) -> str:
        return c.replace("|", "\\|")

    lines = ["| " + " | ".join(esc(h) for h in header) + " |",
             "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(esc(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _label(key: str) -> str:
    return CONTROLLERS[key].label


def _job_table(jr: JobResult) -> str:
    push = jr.job.condition.push is not None
    header = ["controller", "success", "failed", "max |e|/ρ median (worst)", "tail max |e|",
              "IAE", "RMS |e|", "max |u| [V]", "energy [V²s]", "chatter [V/s]", "tail chatter [V/s]",
              "ϱ > 0.5", "at limit"]
    if push:
        header += ["left funnel", "re-entered", "re-entry [s] median (worst)"]
    rows = []
    for key, cr in jr.runs.items():
        s = summarise(cr)
        n = s["runs"]
        core = CONTROLLERS[key].kind == "core"
        row = [
            _label(key), _pct(s["success"], n), str(n - s["completed"]),
            f"{_fmt(_med(s, 'max_ratio'))} ({_fmt(_worst(s, 'max_ratio'))})",
            _fmt(_med(s, "tail_max_e")), _fmt(_med(s, "iae")), _fmt(_med(s, "rms")),
            _fmt(_med(s, "max_u")), _fmt(_med(s, "energy")), _fmt(_med(s, "chatter")),
            _fmt(_med(s, "tail_chatter")),
            _fmt(_med(s, "switch_share"), 2) if core else "—", _fmt(_med(s, "sat_share"), 2),
        ]
        if push:
            row += [str(s["left_funnel"]), str(s["re_entered"]),
                    f"{_fmt(_med(s, 'recovery'))} ({_fmt(_worst(s, 'recovery'))})"]
        rows.append(row)
    return _md_table(header, rows)


def _success_matrix(ev: Evaluation, scenario: str) -> str:
    conds = conditions(ev.config.duration)
    cols = [c for c in conds.values() if ev.main(scenario, c.key) is not None]
    keys = MAIN_CONTROLLERS + EXTRA_CONTROLLERS
    rows = []
    for key in keys:
        row = [_label(key)]
        for c in cols:
            jr = ev.main(scenario, c.key)
            if jr is None or key not in jr.runs:
                row.append("")
                continue
            s = summarise(jr.runs[key])
            cell = _pct(s["success"], s["runs"])
            failed = s["runs"] - s["completed"]
            row.append(cell + (f" ({failed} failed)" if failed else ""))
        rows.append(row)
    return _md_table(["controller"] + [c.label for c in cols], rows)


def _sweep_tables(ev: Evaluation, scenario: str) -> str:
    jobs = ev.sweep(scenario)
    if not jobs:
        return ""
    rates = [f"{j.job.rate_hz:g} Hz" for j in jobs]
    succ, tail = [], []
    for key in MAIN_CONTROLLERS:
        srow, trow = [_label(key)], [_label(key)]
        for j in jobs:
            s = summarise(j.runs[key])
            failed = s["runs"] - s["completed"]
            srow.append(_pct(s["success"], s["runs"]) + (f" ({failed} failed)" if failed else ""))
            trow.append(_fmt(_med(s, "tail_max_e")))
        succ.append(srow)
        tail.append(trow)
    return ("Success rate (funnel held throughout):\n\n" + _md_table(["controller"] + rates, succ)
            + "\n\nMedian tail max |e| over the completed runs:\n\n" + _md_table(["controller"] + rates, tail))


def _push_tables(ev: Evaluation) -> str:
    jobs = ev.pushes()
    if not jobs:
        return ""
    forces = [f"{_push_force(j.job):g} N" for j in jobs]
    rows = []
    for key in MAIN_CONTROLLERS:
        row = [_label(key)]
        for j in jobs:
            s = summarise(j.runs[key])
            n = s["runs"]
            failed = n - s["completed"]
            cell = f"{_pct(s['success'], n)} held"
            if s["left_funnel"]:
                cell += f"; {s['re_entered']}/{s['left_funnel']} back"
                if s["recovery"] is not None:
                    cell += f" in {_fmt(s['recovery']['median'], 2)} s"
            if failed:
                cell += f"; {failed} failed"
            row.append(cell)
        rows.append(row)
    return _md_table(["controller"] + forces, rows)


def _failure_table(ev: Evaluation) -> str:
    counts: dict[tuple[str, str], int] = {}
    for jr in ev.results:
        for key, cr in jr.runs.items():
            for e in cr.errors:
                if e:
                    counts[(key, e)] = counts.get((key, e), 0) + 1
    if not counts:
        return "No run failed."
    rows = [[_label(k), msg, str(n)] for (k, msg), n in sorted(counts.items())]
    return _md_table(["controller", "failure", "runs"], rows)


# --------------------------------------------------------------------------- plots

_COLOURS = {
    "shipped": "C0", "literal": "C7", "no_composite": "C1", "no_pp": "C2", "no_switch": "C3",
    "no_fuzzy": "C9", "pid": "C4", "ct": "C5", "ct_no_eta": "C6",
}


_MARKERS = {
    "shipped": "o", "literal": "x", "no_composite": "s", "no_pp": "^", "no_switch": "v",
    "no_fuzzy": "D", "pid": "P", "ct": "*", "ct_no_eta": "h",
}


def _style(key: str) -> dict[str, Any]:
    """Colour, marker and dash of a controller's curve (dashed for the ablations, so that
    curves lying on top of the shipped one stay visible)."""
    dashed = key not in ("shipped", "pid", "ct")
    return {"color": _COLOURS[key], "marker": _MARKERS[key], "ms": 4, "mfc": "none",
            "ls": "--" if dashed else "-", "lw": 1.2, "label": key}


def _figure(width: float, height: float) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Any, path: Path, dpi: int) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


def _plot_boxplots(ev: Evaluation, path: Path, condition: str, dpi: int) -> Path | None:
    """max |e|/ρ and IAE over the Monte Carlo runs, one column per scenario."""
    scen = [s for s in ev.config.scenarios if ev.main(s, condition) is not None]
    if not scen:
        return None
    fig = _figure(4.2 * len(scen), 7.5)
    axes = fig.subplots(2, len(scen), squeeze=False)
    for j, sc in enumerate(scen):
        jr = ev.main(sc, condition)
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
            for patch, key in zip(bp["boxes"], keys):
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
    fig.suptitle(f"Monte Carlo, {conditions(ev.config.duration)[condition].label} "
                 f"(completed runs; label: key, completed/runs)")
    return _save(fig, path, dpi)


def _plot_success(ev: Evaluation, path: Path, dpi: int) -> Path:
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
    return _save(fig, path, dpi)


def _plot_rate_sweep(ev: Evaluation, path: Path, dpi: int) -> Path | None:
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
                st = _stats(j.runs[key].metrics["tail_max_e"][j.runs[key].metrics["completed"] > 0.5])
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
    return _save(fig, path, dpi)


def _plot_push_sweep(ev: Evaluation, path: Path, dpi: int) -> Path | None:
    """Success rate against push force, and run 0's max |e_i|/ρ_i around each push."""
    jobs = ev.pushes()
    if not jobs:
        return None
    forces = np.array([_push_force(j.job) for j in jobs])
    shown = ("shipped", "no_composite", "pid", "ct")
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
    for ax, key in zip(flat, shown):
        for c, j in zip(cmap, jobs):
            tr = j.runs[key].trace
            if tr is None or tr.t.size == 0:
                continue
            w = (tr.t >= t_push - 0.5) & (tr.t <= t_push + 3.0)
            ratio = (np.abs(tr.e[w]) / tr.rho[w]).max(axis=1)
            ax.plot(tr.t[w] - t_push, ratio, color=c, lw=1.0, label=f"{_push_force(j.job):g} N")
        ax.axhline(1.0, color="k", ls="--", lw=0.8)
        ax.set_yscale("log")
        ax.set_ylim(1e-2, 1e3)
        ax.set_title(f"{_label(key)}: run 0")
        ax.set_xlabel("time after push onset [s]")
        ax.set_ylabel("max_i |e_i|/ρ_i")
        ax.grid(True, alpha=0.3)
    flat[0].legend(fontsize=7)
    axes[1][2].set_visible(False)
    return _save(fig, path, dpi)


def _plot_traces(ev: Evaluation, path: Path, scenario: str, condition: str, dpi: int,
                 window: tuple[float, float] | None = None) -> Path | None:
    """Run 0 of every controller: e_1(t) and ±ρ_1(t), one panel per controller, with the
    switch ϱ(t) (grey, right axis) for the core variants."""
    jr = ev.main(scenario, condition)
    if jr is None:
        return None
    keys = [k for k in jr.runs if jr.runs[k].trace is not None]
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
        lim = 1.3 * float(tr.rho[w, 0].max())
        ax.set_ylim(-lim, lim)
        if CONTROLLERS[key].kind == "core":
            twin = ax.twinx()
            twin.plot(tr.t[w], tr.switch[w], color="0.5", lw=0.8)
            twin.set_ylim(-0.05, 1.05)
            twin.tick_params(labelsize=7, colors="0.4")
        failed = jr.runs[key].metrics["completed"][0] < 0.5
        ax.set_title(_label(key) + (" (failed)" if failed else ""), fontsize=9)
        ax.grid(True, alpha=0.3)
    for idx in range(len(keys), nrow * ncol):
        axes[idx // ncol][idx % ncol].set_visible(False)
    for idx in range(max(0, len(keys) - ncol), len(keys)):  # the lowest panel of each column
        axes[idx // ncol][idx % ncol].tick_params(labelbottom=True)
        axes[idx // ncol][idx % ncol].set_xlabel("t [s]")
    fig.suptitle(f"{SCENARIOS[scenario].label}, {jr.job.condition.label}, run 0: "
                 "x-error $e_1$, the funnel ±ρ₁ (clipped to the plot) and ϱ (grey, right axis)")
    return _save(fig, path, dpi)


def _plot_tuning(ev: Evaluation, path: Path, dpi: int) -> Path:
    """The baselines' tuning curves, IAE against bandwidth, the chosen points marked."""
    fig = _figure(7.0, 4.0)
    ax = fig.add_subplot(1, 1, 1)
    for kind, key in (("pid", "pid"), ("ct", "ct")):
        t = ev.tuning[kind]
        w = np.asarray(t.omegas)
        iae = np.asarray(t.iae)
        feas = np.asarray(t.completed) & (np.asarray(t.sat_share) <= ev.config.max_sat_share)
        ax.plot(w, iae, "-", color=_COLOURS[key], lw=1.0, label=_label(key))
        ax.plot(w[feas], iae[feas], "o", color=_COLOURS[key], ms=3)
        ax.plot(w[~feas], iae[~feas], "x", color=_COLOURS[key], ms=5)
        ci = int(np.argmin(np.abs(w - t.chosen)))
        ax.plot([t.chosen], [iae[ci]], "*", color="k", ms=12)
        ax.annotate(f"ω = {t.chosen:.3g}", (t.chosen, iae[ci]), textcoords="offset points",
                    xytext=(5, 8), fontsize=8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("bandwidth ω [rad/s]")
    ax.set_ylabel("IAE, Case 1 circle, exact plant")
    ax.set_title("Baseline tuning (x: limit active too long; ★ chosen)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path, dpi)


# --------------------------------------------------------------------------- claims


def _main_jobs(ev: Evaluation, undisturbed: bool | None = None) -> list[JobResult]:
    return [r for r in ev.results if r.job.group == "main"
            and (undisturbed is None or r.job.condition.undisturbed == undisturbed)]


def _pooled(jobs: Sequence[JobResult], key: str) -> tuple[int, int, int]:
    """(success, completed, runs) of a controller summed over jobs."""
    s = c = n = 0
    for jr in jobs:
        if key in jr.runs:
            m = jr.runs[key].metrics
            s += int((m["success"] > 0.5).sum())
            c += int((m["completed"] > 0.5).sum())
            n += int(m["completed"].size)
    return s, c, n


def _pooled_metric(jobs: Sequence[JobResult], key: str, metric: str) -> FloatArray:
    vals = [jr.runs[key].metrics[metric][jr.runs[key].metrics["completed"] > 0.5]
            for jr in jobs if key in jr.runs]
    return np.concatenate(vals) if vals else np.array([])


def _pooled_ratio(jobs: Sequence[JobResult], a: str, b: str, metric: str) -> FloatArray:
    vals = [_paired(jr.runs[a], jr.runs[b], metric) for jr in jobs if a in jr.runs and b in jr.runs]
    return np.concatenate(vals) if vals else np.array([])


def _median(v: FloatArray) -> float:
    return float(np.median(v)) if v.size else math.nan


def _r(x: float) -> str:
    """A ratio: three decimals near 1, three significant digits otherwise."""
    if math.isnan(x):
        return "—"
    return f"{x:.3f}" if 0.1 <= abs(x) < 10.0 else _fmt(x)


def _tie_split(r: FloatArray, tol: float = 1e-6) -> tuple[float, float, float]:
    """Shares of paired ratios a/b above, within and below 1 ± tol (in %)."""
    if r.size == 0:
        return math.nan, math.nan, math.nan
    up = float(np.mean(r > 1.0 + tol))
    down = float(np.mean(r < 1.0 - tol))
    return 100.0 * up, 100.0 * (1.0 - up - down), 100.0 * down


def _success_gaps(ev: Evaluation, a: str, b: str, points: float = 5.0) -> tuple[list[str], list[str]]:
    """Jobs (main and sweep) where controller a held the funnel at least ``points``
    percentage points more often than b, and the reverse, as 'job: a % vs b %'."""
    fav_a, fav_b = [], []
    for jr in ev.results:
        if a not in jr.runs or b not in jr.runs or jr.job.group == "push":
            continue
        sa = 100.0 * float(jr.runs[a].metrics["success"].mean())
        sb = 100.0 * float(jr.runs[b].metrics["success"].mean())
        where = f"{SCENARIOS[jr.job.scenario].label}, {jr.job.condition.label}"
        if jr.job.group == "sweep":
            where += f", {jr.job.rate_hz:g} Hz"
        cell = f"{where}: {sa:.0f} % vs {sb:.0f} %"
        if sa >= sb + points:
            fav_a.append(cell)
        elif sb >= sa + points:
            fav_b.append(cell)
    return fav_a, fav_b


def _claims(ev: Evaluation) -> str:
    und = _main_jobs(ev, undisturbed=True)
    dis = _main_jobs(ev, undisturbed=False)
    every = _main_jobs(ev)
    out: list[str] = []
    conds = conditions(ev.config.duration)
    tw = ev.config.tail_window

    # (i) ------------------------------------------------------------------
    s, _, n = _pooled(und, "shipped")
    worst = _pooled_metric(und, "shipped", "max_ratio")
    per_sc = []
    for sc in ev.config.scenarios:
        jobs = [jr for jr in und if jr.job.scenario == sc]
        tail = _median(_pooled_metric(jobs, "shipped", "tail_max_e"))
        rho_inf = float(min(SCENARIOS[sc].funnel.rho_inf))
        per_sc.append(f"{SCENARIOS[sc].label} {_fmt(tail)} (ρ∞ = {rho_inf:g})")
    r_pid = _median(_pooled_ratio(und, "shipped", "pid", "iae"))
    r_ct = _median(_pooled_ratio(und, "shipped", "ct", "iae"))
    r_pid_tail = _median(_pooled_ratio(und, "shipped", "pid", "tail_max_e"))
    r_energy = _median(_pooled_ratio(und, "pid", "shipped", "energy"))
    verdict = ("**Supported for the funnel**" if s == n and n > 0 else
               f"**Not supported**: the funnel was lost in {n - s} of {n} undisturbed runs")
    dist = []
    for key in ("push", "sat6", "noise", "delay"):
        jobs = [jr for jr in dis if jr.job.condition.key == key]
        if jobs:
            ds, dc, dn = _pooled(jobs, "shipped")
            dist.append(f"{conds[key].label} {_pct(ds, dn)}" + (f" ({dn - dc} failed)" if dn - dc else ""))
    text = (f"**(i) Accurate tracking inside the prescribed funnel.** {verdict}. The shipped controller "
            f"held the funnel in {s} of {n} undisturbed Monte Carlo runs (exact and ±30 % plant, all "
            f"scenarios). The worst max |e|/ρ was {_fmt(float(worst.max()) if worst.size else math.nan)}, "
            "and it is set by the start (|e(0)| < 0.95 ρ₀). Median tail error (last "
            f"{tw:g} s): " + "; ".join(per_sc) + ". ")
    if not math.isnan(r_pid):
        if r_pid > 1.05:
            text += ("**As tracking, it is far behind the baselines.** Paired run for "
                     f"run, its IAE is a median {_r(r_pid)}× the tuned PID's and {_r(r_ct)}× computed "
                     f"torque's, and its tail error {_r(r_pid_tail)}× the PID's. With the paper's gains "
                     "(λ_s = k_s = 1) the error converges in seconds (traces below), where the baselines "
                     f"take about half a second. In return it spends less: the PID's control energy is "
                     f"{_r(r_energy)}× its own. ")
        else:
            text += (f"Against the baselines its IAE is a median {_r(r_pid)}× the tuned PID's and "
                     f"{_r(r_ct)}× computed torque's. ")
    if dist:
        text += "Funnel held under disturbances (all scenarios pooled): " + "; ".join(dist) + "."
    out.append(text)

    # (ii) -----------------------------------------------------------------
    r_iae = _pooled_ratio(every, "no_composite", "shipped", "iae")
    r_tail = _pooled_ratio(every, "no_composite", "shipped", "tail_max_e")
    sh = _pooled(every, "shipped")
    nc = _pooled(every, "no_composite")
    mi, mt = _median(r_iae), _median(r_tail)
    fav_sh, fav_nc = _success_gaps(ev, "shipped", "no_composite")
    if math.isnan(mi):
        verdict = "**Not measured**"
    elif mi > 1.05 or mt > 1.05:
        verdict = "**Supported**"
    elif mi < 0.95 or mt < 0.95:
        verdict = "**Contradicted**"
    elif fav_sh and fav_nc:
        verdict = ("**Not supported as stated**: tracking is the same, and the funnel is held more often "
                   "with the composite update in some conditions and less often in others")
    elif fav_sh:
        verdict = ("**Partly supported**: tracking is the same, but the composite update holds the funnel "
                   "more often where the two differ")
    elif fav_nc:
        verdict = ("**Not supported**: tracking is the same, and where the funnel is lost, the composite "
                   "update loses it more often")
    else:
        verdict = "**Not supported: no measurable difference**"
    up, tie, down = _tie_split(r_iae)
    share = _median(_pooled_metric(und, "shipped", "switch_share"))
    noise_jobs = [jr for jr in dis if jr.job.condition.key == "noise"]
    noisy = ""
    if noise_jobs:
        q_sh = _median(_pooled_metric(noise_jobs, "shipped", "switch_share"))
        q_nc = _median(_pooled_metric(noise_jobs, "no_composite", "switch_share"))
        noisy = (" Under sensor noise the two differ in who is in charge: ϱ > 0.5 for a median "
                 f"{_fmt(q_sh, 2)} of the time with the composite update and {_fmt(q_nc, 2)} with γ₂ = 0. "
                 "The composite term, fed by the noisy prediction error, is what lifts det B̂ past w, "
                 "and the hand-over to u_a that follows is not always safe.")
    gaps = ""
    if fav_sh:
        gaps += " The composite update held it more often in " + "; ".join(fav_sh) + "."
    if fav_nc:
        gaps += " γ₂ = 0 held it more often in " + "; ".join(fav_nc) + "."
    out.append(
        f"**(ii) The composite (SPM) update tracks better than the plain Lyapunov update.** {verdict}. "
        f"Over the {r_iae.size} nominal-rate Monte Carlo runs that both variants completed, the ratio "
        f"IAE(γ₂ = 0) / IAE(shipped) has median {_r(mi)}, and the tail-error ratio has median {_r(mt)}. "
        f"The composite update gave the lower IAE in {_fmt(up, 3)} % of the pairs and the higher in "
        f"{_fmt(down, 3)} %; {_fmt(tie, 3)} % were equal to 10⁻⁶. Overall, the funnel was held by shipped "
        f"in {_pct(sh[0], sh[2])} and by γ₂ = 0 in {_pct(nc[0], nc[2])} of the runs. Job by job, "
        "counting differences of 5 points or more." + (gaps or " There were none.") + " Why tracking is "
        "the same: the "
        "update law only changes u through the adaptive share ϱ·u_a, and ϱ > 0.5 for a median "
        f"{_fmt(share, 2)} of the time in the undisturbed runs. Where the estimates are not used, how "
        "they are updated cannot matter." + noisy)

    # (iii) ----------------------------------------------------------------
    ns = _pooled(every, "no_switch")
    nsu = _pooled(und, "no_switch")
    shu = _pooled(und, "shipped")
    det_ns = _median(_pooled_metric(und, "no_switch", "min_det"))
    shares = []
    for sc in ev.config.scenarios:
        jobs = [jr for jr in und if jr.job.scenario == sc]
        shares.append(f"{SCENARIOS[sc].label} {_fmt(_median(_pooled_metric(jobs, 'shipped', 'switch_share')), 2)}")
    errs = Counter(e for jr in every if "no_switch" in jr.runs for e in jr.runs["no_switch"].errors if e)
    chat_ns = _median(_pooled_metric(und, "no_switch", "chatter"))
    chat_sh = _median(_pooled_metric(und, "shipped", "chatter"))
    tail_ns = _median(_pooled_metric(und, "no_switch", "tail_max_e"))
    tail_sh = _median(_pooled_metric(und, "shipped", "tail_max_e"))
    if nsu[2] and nsu[0] < shu[0]:
        verdict = "**Supported**"
    elif nsu[2]:
        verdict = "**Not supported**"
    else:
        verdict = "**Not measured**"
    text = (
        f"**(iii) The smooth switch avoids the control singularity.** {verdict}. Without it (u = u_a), "
        f"the undisturbed runs held the funnel in {_pct(nsu[0], nsu[2])} of cases, against "
        f"{_pct(shu[0], shu[2])} with it; over all conditions, {_pct(ns[0], ns[2])}. {ns[2] - ns[1]} runs "
        "failed outright" + (f" ({', '.join(f'{v}× “{k}”' for k, v in errs.items())})" if errs else "")
        + ". No run hit det B̂ = 0 exactly, so none was rejected at the singularity itself. The damage "
        "is done next to it: the smallest |det B̂| of a run without the switch has median "
        f"{_fmt(det_ns)}, so B̂⁻¹ is huge and its direction arbitrary. The voltage limit then decides u, "
        f"and the chattering index rises from {_fmt(chat_sh)} to {_fmt(chat_ns)} V/s (medians). The "
        "switch avoids this by handing the loop to the sliding-mode term. The median share of time with "
        "ϱ > 0.5 was: " + "; ".join(shares) + ". ")
    if share < 0.5:
        text += ("So in the undisturbed runs the shipped controller is mostly the sliding-mode "
                 "controller. The paper describes the adaptive law leading first and then handing over; "
                 "that order is not what happens. ")
    text += ("The price shows in the runs where u_a alone survives: its median tail error is "
             f"{_fmt(tail_ns)}, against {_fmt(tail_sh)} for the shipped controller. When the adaptive "
             "law works it tracks far better, and the switch keeps it out of the loop.")
    out.append(text)

    # (iv) -----------------------------------------------------------------
    r_fz = _median(_pooled_ratio(und, "no_fuzzy", "shipped", "iae"))
    r_fz_tail = _median(_pooled_ratio(und, "no_fuzzy", "shipped", "tail_max_e"))
    tail_ct = _median(_pooled_metric(und, "ct", "tail_max_e"))
    tail_ct_no = _median(_pooled_metric(und, "ct_no_eta", "tail_max_e"))
    r_eta = _median(_pooled_ratio(und, "ct_no_eta", "ct", "iae"))
    fz = _pooled(und, "no_fuzzy")
    if math.isnan(r_fz):
        verdict = "**Not measured**"
    elif 0.95 <= r_fz <= 1.05 and 0.95 <= r_fz_tail <= 1.05:
        verdict = "**True by construction, but the fuzzy part buys nothing measurable here**"
    elif r_fz > 1.05 or r_fz_tail > 1.05:
        verdict = "**Supported: the fuzzy approximation does measurable work**"
    else:
        verdict = "**Not supported: a constant basis tracks better**"
    out.append(
        f"**(iv) Fuzzy approximation removes the need for a regressor.** {verdict}. By construction, the "
        "controller needs no regressor for η. Two things can be measured: what the fuzzy part "
        "contributes, and how far the regressor-free design is from one that knows the model. With a "
        "constant basis (all membership centres at 0, so η̂ is only an adaptive bias), the paired ratio "
        f"IAE(constant) / IAE(fuzzy) has median {_r(r_fz)}, and the tail-error ratio {_r(r_fz_tail)}. The "
        f"constant basis held the funnel in {_pct(fz[0], fz[2])} of the runs. The unknown term h matters "
        f"little on these trajectories. Computed torque that ignores h has {_r(r_eta)}× the IAE of computed torque "
        f"with the true h, and a median tail error of {_fmt(tail_ct_no)} against {_fmt(tail_ct)}, both far "
        f"inside ρ∞. The regressor-free shipped controller has {_r(r_ct)}× the IAE of computed torque with "
        "the true model. The gap comes from its gains and its sliding-mode branch, not from the missing "
        "regressor.")
    return "\n\n".join(out)


def _back_times(cr: ControllerRuns) -> FloatArray:
    """Re-entry times of the completed runs that left the funnel and came back."""
    m = cr.metrics
    ok = (m["completed"] > 0.5) & (m["left_funnel"] > 0.5) & np.isfinite(m["recovery"])
    out: FloatArray = m["recovery"][ok]
    return out


def _breaks(ev: Evaluation) -> str:
    """Where the shipped controller stops holding the funnel, from the sweeps and the
    disturbed conditions."""
    lines = []
    for sc in ev.config.sweep_scenarios:
        jobs = ev.sweep(sc)
        if not jobs:
            continue
        fails = [f"{j.job.rate_hz:g} Hz ({_pct(int(j.runs['shipped'].metrics['success'].sum()), j.job.n_runs)} held)"
                 for j in jobs if j.runs["shipped"].metrics["success"].mean() < 1.0]
        lo, hi = jobs[0], jobs[-1]

        def tail(j: JobResult, key: str) -> str:
            return _fmt(_med(summarise(j.runs[key]), "tail_max_e"))

        lines.append(
            f"- **Control rate**, {SCENARIOS[sc].label}: "
            + ("held the funnel in every run at every rate tested. " if not fails
               else "funnel lost in some runs at " + ", ".join(fails) + ". ")
            + f"The median tail error goes from {tail(lo, 'shipped')} at {lo.job.rate_hz:g} Hz to "
            f"{tail(hi, 'shipped')} at {hi.job.rate_hz:g} Hz (the PID's: {tail(lo, 'pid')} to "
            f"{tail(hi, 'pid')}).")
    pushes = ev.pushes()
    if pushes:
        held = [_push_force(j.job) for j in pushes if j.runs["shipped"].metrics["success"].mean() >= 1.0]
        sm = [summarise(j.runs["shipped"]) for j in pushes]
        pm = [summarise(j.runs["pid"]) for j in pushes]
        left, back = sum(x["left_funnel"] for x in sm), sum(x["re_entered"] for x in sm)
        failed = sum(x["runs"] - x["completed"] for x in sm)
        t_sh = _median(np.concatenate([_back_times(j.runs["shipped"]) for j in pushes]))
        t_pid = _median(np.concatenate([_back_times(j.runs["pid"]) for j in pushes]))
        lines.append(
            "- **Pushes** (Case 1 circle, ±30 % plant): "
            + (f"every run held the funnel up to {_fmt(max(held))} N. " if held else "")
            + f"Over all push forces, {left} completed runs left the funnel and {back} of them came back "
            f"inside (median re-entry {_fmt(t_sh)} s after the push began); {failed} more failed outright. "
            f"The PID came back in {sum(x['re_entered'] for x in pm)} of the "
            f"{sum(x['left_funnel'] for x in pm)} runs in which it left (median {_fmt(t_pid)} s). Coming back "
            "is the work of the recovery guard (docs/derivation.md, D8); the literal and no-switch variants "
            "run without it.")
    noise = [jr for jr in _main_jobs(ev, undisturbed=False) if jr.job.condition.key == "noise"]
    if noise:
        q_noise = _median(_pooled_metric(noise, "shipped", "switch_share"))
        q_mc = _median(_pooled_metric([jr for jr in _main_jobs(ev, True) if jr.job.condition.key == "mc"],
                                      "shipped", "switch_share"))
        ch_noise = _median(_pooled_metric(noise, "shipped", "tail_chatter"))
        ch_mc = _median(_pooled_metric([jr for jr in _main_jobs(ev, True) if jr.job.condition.key == "mc"],
                                       "shipped", "tail_chatter"))
        who = (f"changes who is in charge: the share of time with ϱ > 0.5 goes from {_fmt(q_mc, 2)} "
               f"(±30 % plant) to {_fmt(q_noise, 2)}, as the noisy s drives ϑ̂_a until det B̂ clears w"
               if q_noise > q_mc + 0.1 else
               f"leaves ϱ alone (share with ϱ > 0.5: {_fmt(q_mc, 2)} without, {_fmt(q_noise, 2)} with noise)")
        lines.append(f"- **Sensor noise** {who}. The tail chattering index goes from {_fmt(ch_mc)} to "
                     f"{_fmt(ch_noise)} V/s (medians).")
    for key, label in (("push", "150 N push (every scenario)"), ("sat6", "6 V supply"),
                       ("noise", "sensor noise"), ("delay", "one-sample delay")):
        jobs = [jr for jr in _main_jobs(ev, undisturbed=False) if jr.job.condition.key == key]
        if jobs:
            s, _, n = _pooled(jobs, "shipped")
            p = _pooled(jobs, "pid")
            q = _pooled(jobs, "ct")
            worst = [f"{SCENARIOS[jr.job.scenario].label} {_pct(int(jr.runs['shipped'].metrics['success'].sum()), jr.job.n_runs)}"
                     for jr in jobs]
            lines.append(f"- **{label}**: funnel held by shipped {_pct(s, n)} ({'; '.join(worst)}), PID "
                         f"{_pct(p[0], p[2])}, computed torque {_pct(q[0], q[2])}.")
    return "\n".join(lines)


# --------------------------------------------------------------------------- report


def _json_safe(x: Any) -> Any:
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {str(k): _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    return x


def results_dict(ev: Evaluation) -> dict[str, Any]:
    """The suite's configuration, tuning and per-job summaries, JSON-ready (non-finite
    numbers become None)."""
    jobs = []
    for jr in ev.results:
        j = jr.job
        jobs.append({
            "group": j.group, "scenario": j.scenario, "condition": j.condition.key,
            "condition_spec": asdict(j.condition), "rate_hz": j.rate_hz, "runs": j.n_runs,
            "duration_s": j.duration, "wall_time_s": jr.wall_time,
            "controllers": {k: summarise(cr) for k, cr in jr.runs.items()},
        })
    out: dict[str, Any] = _json_safe({
        "command": "omrctl evaluate" + (" --quick" if ev.config.name == "quick" else ""),
        "started": ev.started,
        "wall_time_s": ev.wall_time,
        "workers": ev.workers,
        "meta": ev.meta,
        "config": asdict(ev.config),
        "controllers": {k: asdict(c) for k, c in CONTROLLERS.items()},
        "tuning": {k: asdict(t) for k, t in ev.tuning.items()},
        "jobs": jobs,
    })
    return out


def write_report(ev: Evaluation, out: str | Path, *, dpi: int = 110) -> list[Path]:
    """Writes the Markdown report ``out``, its plots and ``results.json`` in
    ``<out's directory>/evaluation/``; returns every path written."""
    md = Path(out)
    md.parent.mkdir(parents=True, exist_ok=True)
    fig_dir = md.parent / "evaluation"
    fig_dir.mkdir(parents=True, exist_ok=True)
    cfg = ev.config
    conds = conditions(cfg.duration)
    written: list[Path] = []

    def img(p: Path | None, alt: str) -> str:
        if p is None:
            return ""
        written.append(p)
        return f"![{alt}](evaluation/{p.name})\n"

    json_path = fig_dir / "results.json"
    json_path.write_text(json.dumps(results_dict(ev), indent=1, allow_nan=False) + "\n")
    written.append(json_path)

    cmd = "omrctl evaluate" + (" --quick" if cfg.name == "quick" else "")
    n_jobs = len(ev.results)
    total_runs = sum(len(jr.runs) * jr.job.n_runs for jr in ev.results)
    parts = [
        "# Evaluation: omrctl against baselines and ablations\n",
        f"Generated by `{cmd}` ({cfg.name} configuration) on {ev.started}: {n_jobs} jobs, "
        f"{total_runs} closed-loop runs, wall time {format_seconds(ev.wall_time)} on {ev.workers} worker "
        f"processes ({ev.meta.get('machine', '?')}; omrctl {ev.meta.get('omrctl', '?')}, commit "
        f"{ev.meta.get('commit', '?')}, Python {ev.meta.get('python', '?')}, numpy "
        f"{ev.meta.get('numpy', '?')}). The runs are deterministic; the numbers are in "
        "[`evaluation/results.json`](evaluation/results.json). This file is generated: change "
        "`python/omrctl/evaluate.py`, not the text.\n",
        "## The paper's claims, measured\n",
        _claims(ev) + "\n",
        "### Where the shipped controller breaks\n",
        _breaks(ev) + "\n",
        "## Setup\n",
        "### Controllers\n",
        "All controllers drive the same plant through the same step interface "
        "(`step(t, ξ, ξ̇, ξ_d, ξ̇_d, ξ̈_d)`), at the same rate, from the same draws. The core's "
        "variants are `Params.paper(case, seed=…).replace(…)` of the shipped parameters.\n",
        _md_table(["key", "controller", "what it is", "overrides"],
                  [[c.key, c.label, c.about,
                    ", ".join(f"{k}={v if not isinstance(v, tuple) else 'zeros'}" for k, v in c.overrides)
                    or ("use_eta=False" if not c.use_eta else "—")]
                   for c in CONTROLLERS.values()]) + "\n",
        "The extra two (`no_fuzzy`, `ct_no_eta`) run in the undisturbed conditions only, for claim (iv).\n",
        "### Scenarios\n",
        _md_table(["key", "scenario", "funnel", "reference"],
                  [[s.key, s.label, f"Case {s.case}: ρ₀ = 0.5, ρ∞ = {min(s.funnel.rho_inf):g}, "
                    f"α₀ = {min(s.funnel.alpha_0):g}", f"`{s.reference!r}`"] for s in SCENARIOS.values()
                   if s.key in cfg.scenarios]) + "\n",
        f"Each run lasts {cfg.duration:g} s at {cfg.rate_hz:g} Hz (the rate sweep aside), with the plant "
        "integrated by RK4 in steps of at most 1 ms under a zero-order hold.\n",
        "### Conditions\n",
        _md_table(["key", "condition", "details"],
                  [[c.key, c.label, _condition_details(c)] for c in conds.values()]) + "\n",
        "The undisturbed conditions (`exact`, `mc`) run on every scenario; the disturbed ones on "
        + ", ".join(SCENARIOS[s].label for s in cfg.disturbed_scenarios) + ". "
        "In `sat6` every controller's own limit is 6 V, and the plant clips each wheel at ±6 V "
        "(that only affects the literal variant, which has no limit).\n",
        "### Monte Carlo\n",
        f"{cfg.n_runs} runs per job (rate sweep {cfg.sweep_runs}, push sweep {cfg.push_runs}). Run i uses, "
        "for every controller and condition, the same draws:\n\n"
        "- initial pose ξ(0) ~ U[0, 0.2]³ (the paper's \"initials are randomly generated within [0, 0.2]\"), "
        "redrawn until |e_i(0)| < 0.95 ρ₀ on every axis: on the circle ξ₁(0) = 0 would put e₁(0) = −0.5 on "
        "the funnel wall (ERRATA 8), so ξ₁(0) ∈ [0.025, 0.2]; ξ̇(0) = 0;\n"
        "- initial estimates ϑ̂_a(0), ϑ̂_b(0) ~ U[0, 0.2) from `Params.paper(case, seed=seed·10000 + i)`;\n"
        "- plant constants m, J, a₁…a₃, b₁…b₃ each times an independent U[0.7, 1.3] factor "
        "(`PlantParams.perturbed`; r and l exact, as the controller's regressor Y_a uses l), except in `exact`.\n"
        f"- measurement noise (in `noise`) is drawn per run and shared by the controllers. Seed {cfg.seed}.\n",
        "### Metrics\n",
        "From the true error e = ξ − ξ_d against the scenario's funnel ρ(t), whatever the controller is told "
        "(the `no_pp` variant and the baselines do not use it). **success**: finite and |e_i| < ρ_i at every "
        "sample on every axis. **max |e|/ρ**: over samples and axes. **tail max |e|**: last "
        f"{cfg.tail_window:g} s, max over axes (m or rad). **IAE**: ∫|e_i| dt summed over the three axes. "
        "**RMS |e|**: root mean square of the error vector's norm. **max |u|**: over wheels and samples. "
        "**energy**: ∫|u|² dt. **chatter**: total variation of u_i per second, max over wheels (whole run, "
        "and tail). **ϱ > 0.5**: share of time the adaptive law is in charge (core variants). **at limit**: "
        "share of time the voltage limit acts. **re-entry**: time from push onset until the error is back "
        "inside the funnel for good. Tables give medians over the completed runs; **failed** counts runs "
        "whose step was rejected (`StepError`) or whose voltage or plant state stopped being finite. A "
        "failed run is not a success.\n",
        "### Baseline tuning\n",
        _tuning_text(ev) + "\n",
        img(_plot_tuning(ev, fig_dir / "tuning.png", dpi), "tuning curves"),
        "## Results\n",
        "### Success rates\n",
        img(_plot_success(ev, fig_dir / "success.png", dpi), "success-rate heat maps"),
    ]
    for sc in cfg.scenarios:
        parts.append(f"**{SCENARIOS[sc].label}**\n\n" + _success_matrix(ev, sc) + "\n")
    parts.append("### Undisturbed Monte Carlo\n")
    parts.append(img(_plot_boxplots(ev, fig_dir / "mc_boxplots.png", "mc", dpi), "box plots, ±30 % plant"))
    parts.append(img(_plot_boxplots(ev, fig_dir / "exact_boxplots.png", "exact", dpi), "box plots, exact plant"))
    for sc in cfg.scenarios:
        for ck in ("exact", "mc"):
            jr = ev.main(sc, ck)
            if jr is not None:
                parts.append(f"**{SCENARIOS[sc].label}, {conds[ck].label}** ({jr.job.n_runs} runs)\n\n"
                             + _job_table(jr) + "\n")
    parts.append(img(_plot_traces(ev, fig_dir / "traces_circle1.png", "circle1", "exact", dpi),
                     "run 0 traces, Case 1 circle"))
    parts.append("### Disturbances\n")
    for sc in cfg.disturbed_scenarios:
        for ck in ("push", "sat6", "noise", "delay"):
            jr = ev.main(sc, ck)
            if jr is not None:
                parts.append(f"**{SCENARIOS[sc].label}, {conds[ck].label}** ({jr.job.n_runs} runs)\n\n"
                             + _job_table(jr) + "\n")
    parts.append("### Push recovery\n")
    push_cond = conds["push"].push
    assert push_cond is not None
    parts.append(
        f"A force pulse along x_p for {PUSH_WIDTH:g} s at t = {push_cond.start:g} s on the Case 1 circle "
        f"(±30 % plant, {cfg.push_runs} runs per force). Cells: share of runs that held the funnel; of those "
        "that left it, how many came back and the median re-entry time.\n\n" + _push_tables(ev) + "\n")
    parts.append(img(_plot_push_sweep(ev, fig_dir / "push_sweep.png", dpi), "push sweep"))
    parts.append(img(_plot_traces(ev, fig_dir / "push_traces.png", "circle1", "push", dpi,
                                  window=(push_cond.start - 0.5, push_cond.start + 3.0)),
                     "push-recovery traces"))
    parts.append("### Control-rate sweep\n")
    parts.append(f"±30 % plant, {cfg.sweep_runs} runs per rate, same draws at every rate.\n")
    for sc in cfg.sweep_scenarios:
        t = _sweep_tables(ev, sc)
        if t:
            parts.append(f"**{SCENARIOS[sc].label}**\n\n{t}\n")
    parts.append(img(_plot_rate_sweep(ev, fig_dir / "rate_sweep.png", dpi), "error against control rate"))
    parts.append("### Failures\n")
    parts.append(_failure_table(ev) + "\n")
    parts.append("## Reproduce\n")
    parts.append("```\npip install -e '.[test]'\nomrctl evaluate            # this report (docs/EVALUATION.md)\n"
                 "omrctl evaluate --quick --out /tmp/eval/EVALUATION.md   # the < 2 min pipeline check\n```\n")
    md.write_text("\n".join(p for p in parts if p))
    written.insert(0, md)
    return written


def _condition_details(c: Condition) -> str:
    bits = ["exact plant" if c.spread == 0.0 else f"m, J, a_i, b_i × U[{1 - c.spread:g}, {1 + c.spread:g}]"]
    if c.push is not None:
        bits.append(f"push {_fmt(float(np.linalg.norm(c.push.force)))} N along x_p on "
                    f"[{c.push.start:g}, {c.push.start + c.push.width:g}) s")
    if c.u_max != 12.0:
        bits.append(f"controller limit {c.u_max:g} V")
    if c.supply != INF:
        bits.append(f"plant clips each wheel at ±{c.supply:g} V")
    if any(c.sigma_xi) or any(c.sigma_xi_dot):
        bits.append(f"white noise σ_ξ = {c.sigma_xi} (m, m, rad), σ_ξ̇ = {c.sigma_xi_dot} (m/s, m/s, rad/s)")
    if c.delay:
        bits.append(f"the controller sees the measurement of {c.delay} sample(s) before")
    return "; ".join(bits)


def _tuning_text(ev: Evaluation) -> str:
    pid, ct = ev.tuning["pid"], ev.tuning["ct"]
    return (
        "The baselines get their gains from one bandwidth ω each (PID: triple pole at −ω per axis, "
        "K_p = 3ω², K_i = ω³, K_d = 3ω; computed torque: double pole, K_p = ω², K_d = 2ω; see "
        "`omrctl.baselines`). ω is chosen once, on the nominal Case 1 circle (exact plant, ξ(0) = (0.1, 0.1, "
        f"0.1), {ev.config.rate_hz:g} Hz, 12 V), from a grid of {len(pid.omegas)} values in "
        f"[{min(pid.omegas):g}, {max(pid.omegas):g}] rad/s: the {pid.rule}. The result is frozen for every "
        f"scenario, condition and rate. **PID: ω = {pid.chosen:.3g} rad/s; computed torque: ω = "
        f"{ct.chosen:.3g} rad/s.** The PID maps its wanted acceleration a to voltages through the nominal "
        "robot, u_i = (r f_i + b_i ω_i)/a_i with f = H⁻ᵀ M a (H⁻¹ from (7)); it integrates only while the "
        "voltage limit did not act on the previous step (anti-windup). Computed torque uses each run's true "
        "m, J, a_i, b_i and h."
    )
