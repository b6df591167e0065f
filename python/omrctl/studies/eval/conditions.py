"""The evaluation's conditions: how the plant and the measurements differ from the ideal
(:class:`Condition`), and the condition sets of each group of jobs: the main ones
(:func:`conditions`), the harder plants (:func:`plant_conditions`), the MuJoCo robot
(:func:`mujoco_conditions`), the traction axis (:func:`traction_conditions`) and the
sensing axis (:func:`sensing_conditions`).  :mod:`omrctl.studies.eval.spec` re-exports
all of it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..._omrctl import RobotModel
from ...core._typing import FloatArray
from ...core.robots import size_axis
from ...world.plant import Payload, PlantOptions, PlantParams, Slope, WheelFriction
from .sensing import EVENTS, MODES, Sensing, sensing_key

__all__ = [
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
    "sensing_conditions",
]

Vec3T = tuple[float, float, float]

INF = math.inf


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
        plant: unmodelled dynamics of the plant (None: the paper's model (11)).
        engine: the plant engine (a key of :data:`omrctl.studies.eval.jobs.ENGINES`).
        mujoco: the MuJoCo engine's :class:`omrctl.world.mujoco.ModelOptions` (engine
            ``"mujoco"``; None: its defaults).
        encoders: the controller sees ξ̇ from wheel encoders (8192 counts/rev, differenced
            over one sample, :class:`omrctl.world.sensors.EncoderOdometry` with the true pose)
            instead of the true ξ̇.
        robot: the robot (a key of :func:`omrctl.core.robots.size_axis`; None: Section 4's):
            the plant's constants before the spread, and the recommended preset's model.
        model_mu: the grip μ of the recommended preset's model (None: the robot's own; Section
            4's robot has μ = inf, no traction limit).
        sensing: the sensing axis's mode and slip event
            (:class:`omrctl.studies.eval.sensing.Sensing`; engine ``"mujoco"``), or None.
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
    plant: PlantOptions | None = None
    engine: str = "model"
    mujoco: Any = None
    encoders: bool = False
    robot: str | None = None
    model_mu: float | None = None
    sensing: Sensing | None = None

    def controller_model(self) -> RobotModel | None:
        """The model the recommended preset is derived from: the robot with ``model_mu``
        (None when neither is set: the preset's default, Section 4's robot)."""
        if self.robot is None and self.model_mu is None:
            return None
        base = size_axis()[self.robot] if self.robot is not None else RobotModel.paper()
        return base if self.model_mu is None else base.replace(mu=self.model_mu)

    def plant_base(self) -> PlantParams:
        """The plant's constants before the spread: the robot's (Section 4's by default)."""
        if self.robot is None:
            return PlantParams()
        return PlantParams.of(size_axis()[self.robot])

    @property
    def engine_options(self) -> Any:
        """What the engine is given besides the constants: ``mujoco`` on MuJoCo, else
        ``plant``."""
        return self.mujoco if self.engine == "mujoco" else self.plant

    @property
    def undisturbed(self) -> bool:
        """No push, noise, delay or extra limit, on the paper's plant: a nominal Monte
        Carlo condition."""
        return (
            self.push is None
            and self.delay == 0
            and self.u_max == 12.0
            and self.supply == INF
            and not any(self.sigma_xi)
            and not any(self.sigma_xi_dot)
            and self.plant is None
            and self.engine == "model"
            and not self.encoders
            and self.robot is None
            and self.model_mu is None
            and self.sensing is None
        )


PUSH_FORCE = 150.0
"""The push of the "push" condition: 150 N along x_p for 0.2 s at half time (30 N s, 3 m/s
on the nominal 10 kg robot).  On the exact plant the paper preset stays inside the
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
    return Condition(
        key or f"push{force:g}", f"±30 % + {force:g} N push", push=Push((force, 0.0, 0.0), 0.5 * duration, PUSH_WIDTH)
    )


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


def plant_conditions() -> dict[str, Condition]:
    """The harder unknown dynamics (the ``"plant"`` group): ±30 % plant and one option
    of :class:`omrctl.world.plant.PlantOptions` at its default, or all of them together."""
    return {
        c.key: c
        for c in (
            Condition("friction", "±30 % + wheel friction", extras=True, plant=PlantOptions(friction=WheelFriction())),
            Condition("payload", "±30 % + offset payload", extras=True, plant=PlantOptions(payload=Payload())),
            Condition("slope", "±30 % + 5° slope", extras=True, plant=PlantOptions(slope=Slope())),
            Condition("h10", "±30 % + h ×10", extras=True, plant=PlantOptions(h_scale=10.0)),
            Condition("harder", "±30 % + all four", extras=True, plant=PlantOptions.harder()),
        )
    }


def mujoco_conditions() -> dict[str, Condition]:
    """The MuJoCo plant axis (the ``"mujoco"`` group): ±30 % constants on the MuJoCo robot
    (:class:`omrctl.world.mujoco.MujocoPlant`), its defaults (μ = 1, no motor lag, no gear
    friction, true ξ̇) and one change at a time.  The options are built on use, so this
    module does not import MuJoCo."""
    from ...world.mujoco.model import ModelOptions

    def mj(key: str, label: str, options: ModelOptions, encoders: bool = False) -> Condition:
        return Condition(key, label, engine="mujoco", mujoco=options, encoders=encoders)

    return {
        c.key: c
        for c in (
            mj("mj_base", "MuJoCo, μ = 1", ModelOptions()),
            mj("mj_mu08", "MuJoCo, μ = 0.8", ModelOptions(mu=0.8)),
            mj("mj_mu05", "MuJoCo, μ = 0.5", ModelOptions(mu=0.5)),
            mj("mj_lag", "MuJoCo, motor lag 2 ms", ModelOptions(motor_lag=0.002)),
            mj("mj_gear", "MuJoCo, gear friction 0.02 N m", ModelOptions(gear_friction=0.02)),
            mj("mj_enc", "MuJoCo, encoder-derived ξ̇", ModelOptions(), encoders=True),
        )
    }


FLOOR_MUS = (0.5, 0.8, 1.0)
"""The floors of the traction axis."""

GRIP_OVERESTIMATE = 1.25
"""The model's grip against the floor's in the overestimated-grip conditions."""

SLOPE = math.radians(3.0)
"""The slope of the traction axis [rad] (downhill along +x_p)."""


def traction_conditions() -> dict[str, Condition]:
    """The traction axis on MuJoCo (the ``"traction"`` group,
    :mod:`omrctl.studies.eval.traction`) by key: ±30 % constants, the model's grip μ equal to
    the floor's, over every floor of :data:`FLOOR_MUS` × motor lag {0, 2 ms} × gear friction
    {0, 0.02 N m}; a :data:`SLOPE` slope and plant (11)'s default payload on each floor; and
    on each floor the model's grip :data:`GRIP_OVERESTIMATE` × the floor's.  The options are
    built on use; building them does not import MuJoCo."""
    from ...world.mujoco.model import ModelOptions, engine_variants

    def tr(key: str, label: str, options: ModelOptions, model_mu: float) -> Condition:
        return Condition(key, label, engine="mujoco", mujoco=options, model_mu=model_mu)

    out = []
    for options in engine_variants(mu=FLOOR_MUS).values():
        mu = options.mu
        assert mu is not None
        key = f"tr_mu{mu:g}_lag{1e3 * options.motor_lag:g}_fr{options.gear_friction:g}"
        label = f"μ {mu:g}, lag {1e3 * options.motor_lag:g} ms, gear friction {options.gear_friction:g} N m"
        out.append(tr(key, label, options, mu))
    for mu in FLOOR_MUS:
        slope = ModelOptions.from_plant(PlantOptions(slope=Slope(angle=SLOPE)), ModelOptions(mu=mu))
        out.append(tr(f"tr_slope_mu{mu:g}", f"μ {mu:g}, {math.degrees(SLOPE):g}° slope", slope, mu))
        payload = ModelOptions.from_plant(PlantOptions(payload=Payload()), ModelOptions(mu=mu))
        out.append(tr(f"tr_payload_mu{mu:g}", f"μ {mu:g}, {Payload().mass:g} kg payload", payload, mu))
    for mu in FLOOR_MUS:
        over = GRIP_OVERESTIMATE * mu
        out.append(tr(f"tr_over_mu{mu:g}", f"μ {mu:g}, model μ {over:g}", ModelOptions(mu=mu), over))
    return {c.key: c for c in out}


def sensing_conditions(duration: float) -> dict[str, Condition]:
    """The sensing axis (the ``"sensing"`` group) on MuJoCo runs of ``duration`` s: every
    mode of :data:`omrctl.studies.eval.sensing.MODES` without an event, and with each
    slip event of :data:`~omrctl.studies.eval.sensing.EVENTS` at half time; ±30 %
    constants, MuJoCo's defaults otherwise."""
    from ...world.mujoco.model import ModelOptions

    names = {"true": "true state", "fixes": "estimator + fixes", "none": "estimator, no fixes", "odometry": "odometry"}
    events = {"": "", "low_mu": ", low-μ patch", "stall": ", wheel stalled"}
    out = {}
    for event in ("", *EVENTS):
        for mode in MODES:
            key = sensing_key(mode, event)
            sensing = Sensing(mode, event, 0.5 * duration if event else INF)
            out[key] = Condition(
                key, f"MuJoCo, {names[mode]}{events[event]}", engine="mujoco", mujoco=ModelOptions(), sensing=sensing
            )
    return out
