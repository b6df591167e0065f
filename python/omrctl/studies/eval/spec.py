"""What the evaluation compares: controllers, scenarios, conditions and suite sizes.

Every controller (:data:`CONTROLLERS`) drives the same plant through the same step
interface: the core's :class:`omrctl.ControllerBank` for the adaptive controller and its
ablations, :mod:`omrctl.loop.baselines` for PID and computed torque.  A core row names a
parameter preset (:data:`PRESETS`, ``"paper"`` by default) and its overrides, so a new
preset is one entry there and one :class:`ControllerSpec`.  A condition says how the
plant and the measurements differ from the ideal: parameter spread, a push, a supply
limit, noise, delay, and (the ``"plant"`` group) unmodelled dynamics
(:class:`omrctl.world.plant.PlantOptions`) on a plant engine (:data:`ENGINES` in
:mod:`omrctl.studies.eval.jobs`; the paper's model (11) by default).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Literal

import numpy as np

from ..._omrctl import Params, RobotModel
from ...core.defaults import RATE_HZ, RUN_SECONDS, TAIL_WINDOW
from ...core.funnel import Funnel
from ...core.presets import PRESETS
from ...core.robots import size_axis
from ...world.references import Circle, FigureEight, LineWithHeading, Reference
from .conditions import (
    FLOOR_MUS,
    GRIP_OVERESTIMATE,
    INF,
    NOISE_XI,
    NOISE_XI_DOT,
    PUSH_FORCE,
    PUSH_WIDTH,
    SLOPE,
    Condition,
    Push,
    conditions,
    mujoco_conditions,
    plant_conditions,
    push_condition,
    sensing_conditions,
    traction_conditions,
)
from .sensing import EVENTS

__all__ = [
    "PRESETS",
    "ControllerSpec",
    "CONTROLLERS",
    "MAIN_CONTROLLERS",
    "EXTRA_CONTROLLERS",
    "MUJOCO_CONTROLLERS",
    "LOW_RATE_CONTROLLERS",
    "Scenario",
    "SCENARIOS",
    "Push",
    "Condition",
    "PUSH_FORCE",
    "PUSH_WIDTH",
    "NOISE_XI",
    "NOISE_XI_DOT",
    "push_condition",
    "conditions",
    "plant_conditions",
    "mujoco_conditions",
    "FLOOR_MUS",
    "GRIP_OVERESTIMATE",
    "SLOPE",
    "traction_conditions",
    "SuiteConfig",
    "SENSING_CONTROLLERS",
    "GROUPS",
    "sensing_conditions",
]


@dataclass(frozen=True)
class ControllerSpec:
    """One controller of the comparison.

    Attributes:
        key: short identifier (tables, JSON).
        label: name in the report.
        kind: ``"core"`` (the Rust controller, ``PRESETS[preset](case, seed, None).replace(
            **overrides)``), ``"pid"`` or ``"ct"`` (:mod:`omrctl.loop.baselines`).
        overrides: ``Params.replace`` arguments of a core variant.  ``u_max`` is the
            condition's unless overridden.
        use_eta: computed torque only: cancel the true h (True) or not.
        about: one line for the report.
        preset: the core parameter preset (a key of :data:`PRESETS`).
    """

    key: str
    label: str
    kind: Literal["core", "pid", "ct"]
    overrides: tuple[tuple[str, Any], ...] = ()
    use_eta: bool = True
    about: str = ""
    preset: str = "paper"

    def core_params(self, case: int, seed: int, u_max: float, model: RobotModel | None = None) -> Params:
        """The core parameters of this variant for one run (``model``: the robot the
        recommended preset is derived from; None: Section 4's)."""
        try:
            preset = PRESETS[self.preset]
        except KeyError:
            raise KeyError(
                f"ControllerSpec {self.key!r}: unknown preset {self.preset!r} (known: {', '.join(PRESETS)})"
            ) from None
        kw: dict[str, Any] = dict(self.overrides)
        kw.setdefault("u_max", u_max)
        return preset(case, seed, model).replace(**kw)


_CONSTANT_BASIS = (("fls_position_centres", (0.0,) * 5), ("fls_velocity_centres", (0.0,) * 3))

_NO_ADAPTATION = (("gamma_1", 1e-6),)
"""γ₁ = 10⁻⁶: the estimates stay at their start (the core's test
``recommended_preset_needs_its_adaptation`` turns the adaptation off the same way)."""

CONTROLLERS: dict[str, ControllerSpec] = {
    c.key: c
    for c in (
        ControllerSpec(
            "paper",
            "paper preset",
            "core",
            about="Params.paper: the paper's gains and random start ϑ̂(0) ~ U[0, 0.2), in the default "
            "discrete realisation: implicit adaptation, b_max = 8, u_max = 12 V, boundary layer 0.05 "
            "(docs/derivation.md)",
        ),
        ControllerSpec(
            "recommended",
            "recommended preset",
            "core",
            about="Params.recommended with Section 4's robot as the nominal model: estimates start at "
            "its prior, leak toward it, projected onto a box, known damping in η̂, λ_s = k_s = 20.16 "
            "(docs/derivation.md §9)",
            preset="recommended",
        ),
        ControllerSpec(
            "literal",
            "literal paper",
            "core",
            (
                ("realisation", "forward_euler"),
                ("u_max", INF),
                ("b_max", INF),
                ("boundary_layer", 0.0),
                ("recovery", False),
            ),
            about="forward Euler, no voltage limit, the paper's SMC gain, sign "
            "function, no recovery guard (derivation.md §6)",
        ),
        ControllerSpec(
            "no_composite",
            "γ₂ = 0 (Lyapunov only)",
            "core",
            (("gamma_2", 0.0),),
            about="the plain Lyapunov update, the paper's own comparison",
        ),
        ControllerSpec(
            "no_pp",
            "no prescribed perf.",
            "core",
            (("prescribed_performance", False),),
            about="plain sliding surface s = ė + λ_s e (G = I), no funnel",
        ),
        ControllerSpec(
            "no_switch",
            "no switch (u_a only)",
            "core",
            (("smooth_switch", False), ("recovery", False)),
            about="ϱ ≡ 1: u = u_a = −B̂⁻¹v alone (recovery off: it would set ϱ = 0)",
        ),
        ControllerSpec(
            "no_fuzzy",
            "constant basis",
            "core",
            _CONSTANT_BASIS,
            about="all membership centres at 0, so Y_b is constant and η̂ is an "
            "adaptive bias (no function approximation)",
        ),
        ControllerSpec(
            "rec_no_adapt",
            "recommended, adaptation off",
            "core",
            _NO_ADAPTATION,
            about="the recommended preset with γ₁ = 10⁻⁶: ϑ̂_a, ϑ̂_b stay at the prior, η̂ is the "
            "prior's damping term alone",
            preset="recommended",
        ),
        ControllerSpec(
            "rec_no_composite",
            "recommended, γ₂ = 0",
            "core",
            (("gamma_2", 0.0),),
            about="the recommended preset with the plain Lyapunov update (claim (ii))",
            preset="recommended",
        ),
        ControllerSpec(
            "rec_no_fuzzy",
            "recommended, constant basis",
            "core",
            _CONSTANT_BASIS,
            about="the recommended preset with all membership centres at 0: the FLS part of η̂ is an adaptive bias",
            preset="recommended",
        ),
        ControllerSpec(
            "pid",
            "PID (world frame)",
            "pid",
            about="per-axis PID + reference acceleration feed-forward through the "
            "nominal model, tuned as below, anti-windup",
        ),
        ControllerSpec(
            "ct",
            "computed torque (true model)",
            "ct",
            about="u = B⁻¹(ξ̈_d − K_d ė − K_p e − η) with each run's true B and η",
        ),
        ControllerSpec(
            "ct_no_eta",
            "computed torque, h unknown",
            "ct",
            use_eta=False,
            about="as above with h left out (friction still cancelled)",
        ),
    )
}
"""Every controller the suite knows, by key."""

MAIN_CONTROLLERS = ("paper", "recommended", "literal", "no_composite", "no_pp", "no_switch", "pid", "ct")
"""The comparison set of every job (the ablations but ``literal`` are of the paper preset)."""

EXTRA_CONTROLLERS = ("no_fuzzy", "rec_no_adapt", "rec_no_composite", "rec_no_fuzzy", "ct_no_eta")
"""Added in the undisturbed conditions, for claim (iv), and on the harder plants."""

MUJOCO_CONTROLLERS = ("paper", "recommended", "pid", "ct")
"""The controllers of the MuJoCo jobs (the ``"mujoco"`` group)."""

LOW_RATE_CONTROLLERS = ("paper", "recommended", "pid")
"""The controllers of the 200 Hz Monte Carlo on every scenario (the ``"lowrate"`` group)."""

SENSING_CONTROLLERS = MUJOCO_CONTROLLERS
"""The controllers of the sensing axis (the ``"sensing"`` group)."""

GROUPS = ("main", "sweep", "push", "plant", "lowrate", "mujoco", "sensing", "traction", "size")
"""The groups of jobs, in the order they are built (``SuiteConfig.groups``, ``--only``)."""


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
        Scenario(
            "line",
            "line + heading change",
            1,
            LineWithHeading(speed=0.2, heading_end=math.pi / 2, t_turn=4.0, turn_duration=4.0),
        ),
    )
}
"""Section 4's circle in both cases (ρ_∞ = 0.05 / 0.02), a figure-eight (lemniscate of
Gerono, 0.5 m, 0.4 rad/s, fixed heading) and a 0.2 m/s straight line with a 90° heading
change between 4 s and 8 s (quintic, C²); the last two use Case 1's funnel."""


@dataclass(frozen=True)
class SuiteConfig:
    """Sizes of a suite run (:meth:`full` or :meth:`quick`).

    The traction axis (group ``"traction"``, :mod:`omrctl.studies.eval.traction`) runs
    ``traction_conditions`` on ``traction_scenarios``, ``traction_runs`` runs of
    ``traction_duration`` s each; the robot-size axis (group ``"size"``) the robots
    ``size_robots`` on ``size_scenarios`` on the engines ``size_engines``: plant (11) with
    ``n_runs`` runs of ``duration`` s, MuJoCo with ``size_mujoco_runs`` of
    ``traction_duration`` s."""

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
    plant_scenarios: tuple[str, ...] = ()
    plant_conditions: tuple[str, ...] = ()
    low_rate: float = 200.0
    mujoco_scenarios: tuple[str, ...] = ()
    mujoco_conditions: tuple[str, ...] = ()
    mujoco_runs: int = 8
    mujoco_duration: float = 10.0
    seed: int = 2023
    tail_window: float = TAIL_WINDOW
    max_sat_share: float = 0.05
    knee: float = 0.05
    traction_scenarios: tuple[str, ...] = ()
    traction_conditions: tuple[str, ...] = ()
    traction_runs: int = 8
    traction_duration: float = 10.0
    size_scenarios: tuple[str, ...] = ()
    size_robots: tuple[str, ...] = ()
    size_engines: tuple[str, ...] = ("model", "mujoco")
    size_mujoco_runs: int = 4
    sensing_scenarios: tuple[str, ...] = ()
    sensing_events: tuple[str, ...] = ()
    groups: tuple[str, ...] = ()

    def wants(self, group: str) -> bool:
        """Whether the jobs of ``group`` are part of this suite (``groups`` empty: all)."""
        return not self.groups or group in self.groups

    def only(self, names: str) -> SuiteConfig:
        """The same suite restricted to the comma-separated groups ``names`` (of
        :data:`GROUPS`); ValueError names an unknown one and the known ones."""
        wanted = tuple(g.strip() for g in names.split(",") if g.strip())
        if not wanted:
            raise ValueError(f"no group named in {names!r} (known: {', '.join(GROUPS)})")
        unknown = [g for g in wanted if g not in GROUPS]
        if unknown:
            raise ValueError(f"unknown group {', '.join(map(repr, unknown))} (known: {', '.join(GROUPS)})")
        return replace(self, groups=tuple(g for g in GROUPS if g in wanted))

    @classmethod
    def full(cls) -> SuiteConfig:
        """200 runs of 20 s per job, every scenario under every condition and on every
        harder plant, and at 200 Hz; 50 runs per rate and per push force on the circles;
        8 runs of 10 s per MuJoCo condition on the circles; the sensing axis on every
        scenario, its slip events on the Case 1 circle (MuJoCo's runs and duration)."""
        return cls(
            name="full",
            n_runs=200,
            duration=RUN_SECONDS,
            rate_hz=RATE_HZ,
            scenarios=tuple(SCENARIOS),
            disturbed_scenarios=tuple(SCENARIOS),
            sweep_rates=(100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0, 10000.0),
            sweep_runs=50,
            sweep_scenarios=("circle1", "circle2"),
            push_forces=(50.0, 100.0, 130.0, 150.0, 200.0, 300.0),
            push_runs=50,
            tune_omegas=tuple(float(w) for w in np.geomspace(0.5, 128.0, 25)),
            plant_scenarios=tuple(SCENARIOS),
            plant_conditions=tuple(plant_conditions()),
            mujoco_scenarios=("circle1", "circle2"),
            mujoco_conditions=("mj_base", "mj_mu08", "mj_mu05", "mj_lag", "mj_gear", "mj_enc"),
            traction_scenarios=tuple(SCENARIOS),
            traction_conditions=tuple(traction_conditions()),
            size_scenarios=("circle1", "circle2"),
            size_robots=tuple(size_axis()),
            sensing_scenarios=tuple(SCENARIOS),
            sensing_events=EVENTS,
        )

    def with_runs(self, n: int) -> SuiteConfig:
        """The same suite with ``n`` Monte Carlo runs per main, 200 Hz and harder-plant
        job and ``max(4, n // 4)`` per rate and push sweep job (the full suite's ratio);
        the MuJoCo and sensing jobs keep their own count (:meth:`with_mujoco_runs`)."""
        if n < 1:
            raise ValueError(f"runs must be >= 1, got {n}")
        return replace(self, n_runs=n, sweep_runs=max(4, n // 4), push_runs=max(4, n // 4))

    def with_mujoco_runs(self, n: int) -> SuiteConfig:
        """The same suite with ``n`` runs per MuJoCo and sensing job."""
        if n < 1:
            raise ValueError(f"MuJoCo runs must be >= 1, got {n}")
        return replace(self, mujoco_runs=n)

    @classmethod
    def quick(cls) -> SuiteConfig:
        """The pipeline check: 20 runs of 6 s, disturbances and the harder plant (all
        options together) on the Case 1 circle only, two rates and two push forces of 4
        runs, and 2 MuJoCo runs of 3 s on the Case 1 circle."""
        return replace(
            cls.full(),
            name="quick",
            n_runs=20,
            duration=6.0,
            disturbed_scenarios=("circle1",),
            sweep_rates=(200.0, 2000.0),
            sweep_runs=4,
            sweep_scenarios=("circle1",),
            push_forces=(100.0, 300.0),
            push_runs=4,
            tune_omegas=tuple(float(w) for w in np.geomspace(0.5, 128.0, 9)),
            plant_scenarios=("circle1",),
            plant_conditions=("harder",),
            mujoco_scenarios=("circle1",),
            mujoco_conditions=("mj_base",),
            mujoco_runs=2,
            mujoco_duration=3.0,
            tail_window=2.0,
            traction_scenarios=("circle2",),
            traction_conditions=("tr_mu0.5_lag0_fr0", "tr_over_mu0.5"),
            traction_runs=1,
            traction_duration=2.0,
            size_scenarios=("circle1",),
            size_robots=("2.5 kg, unequal",),
            size_mujoco_runs=1,
            sensing_scenarios=("circle1",),
            sensing_events=("stall",),
        )
