"""The traction and robot-size axes of the evaluation (groups ``"traction"`` and ``"size"``).

**Traction** (MuJoCo): the recommended preset at 12 V with the model's grip equal to the
floor's, so that :meth:`omrctl.Params.recommended` derives the traction limit ``f_max`` from
it (Section 4's robot as printed has μ = inf, no limit), and the paper preset on the same
runs, with the robot ±30 % off its model: floor μ ∈ {0.5, 0.8, 1} × motor lag {0, 2 ms} ×
gear friction {0, 0.02 N m} (:func:`omrctl.world.mujoco.model.engine_variants`); a 3° slope
and plant (11)'s default payload (:class:`omrctl.world.plant.Payload`, on the engine through
:meth:`ModelOptions.from_plant`) on each floor; and on each floor the grip overestimated by
25 % in the model (model μ = 1.25 × floor μ).

**Robot size**: each robot of :func:`omrctl.core.robots.size_axis` (equal and unequal
motors) with its own recommended preset, ±20 % off its model, on plant (11) (Section 4's h
scaled to the robot's mass, so it gives the same accelerations) and on MuJoCo (its own
constants and floor, μ = 1).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ...core.robots import size_axis
from ...world.plant import PlantOptions
from .spec import FLOOR_MUS, GRIP_OVERESTIMATE, SLOPE, Condition, SuiteConfig, traction_conditions

__all__ = [
    "FLOOR_MUS",
    "GRIP_OVERESTIMATE",
    "SIZE_CONTROLLERS",
    "SIZE_SPREAD",
    "SLOPE",
    "TRACTION_CONTROLLERS",
    "size_conditions",
    "size_key",
    "traction_conditions",
    "traction_jobs",
]

TRACTION_CONTROLLERS = ("recommended", "paper")
"""The controllers of the traction jobs: the preset under test and the paper preset on the
same runs (the IAE and energy ratios)."""

SIZE_CONTROLLERS = ("recommended", "paper")
"""The controllers of the robot-size jobs."""

SIZE_SPREAD = 0.2
"""The robot-size axis: plant constants m, J, a_i, b_i × U[0.8, 1.2] against the model."""


def size_key(robot: str, engine: str) -> str:
    """The key of the size condition of ``robot`` (a :func:`size_axis` name) on ``engine``."""
    slug = robot.replace(" + ", "+").replace(", ", "_").replace(" ", "")
    return f"size_{slug}_{'mj' if engine == 'mujoco' else 'model'}"


def size_conditions() -> dict[str, Condition]:
    """The robot-size axis's conditions by key: every robot of :func:`size_axis` on plant
    (11) and on MuJoCo (see the module)."""
    from ...world.mujoco.model import ModelOptions

    out = []
    for name, robot in size_axis().items():
        h = PlantOptions(h_scale=float(robot.m) / 10.0)
        out.append(Condition(size_key(name, "model"), f"{name}, plant (11)", spread=SIZE_SPREAD, plant=h, robot=name))
        out.append(
            Condition(
                size_key(name, "mujoco"),
                f"{name}, MuJoCo",
                spread=SIZE_SPREAD,
                engine="mujoco",
                mujoco=ModelOptions(),
                robot=name,
            )
        )
    return {c.key: c for c in out}


def traction_jobs(config: SuiteConfig, job: Callable[..., Any], *, mujoco: bool) -> list[Any]:
    """The traction jobs (MuJoCo only) and the size jobs (MuJoCo's only if ``mujoco``) of
    ``config``, built by ``job(group, scenario, condition, controllers, n_runs, rate_hz,
    duration=...)`` (:func:`omrctl.studies.eval.jobs.build_jobs`'s, which makes
    :class:`omrctl.studies.eval.jobs.Job`; this module does not import that one)."""
    jobs: list[Any] = []
    if mujoco:
        tr = traction_conditions()
        for sc in config.traction_scenarios:
            for key in config.traction_conditions:
                jobs.append(
                    job("traction", sc, tr[key], TRACTION_CONTROLLERS, config.traction_runs, config.rate_hz,
                        duration=config.traction_duration)
                )  # fmt: skip
    sizes = size_conditions()
    for engine in config.size_engines:
        if engine == "mujoco" and not mujoco:
            continue
        kw: dict[str, Any] = (
            {"n_runs": config.size_mujoco_runs, "duration": config.traction_duration}
            if engine == "mujoco"
            else {"n_runs": config.n_runs, "duration": config.duration}
        )
        for sc in config.size_scenarios:
            for robot in config.size_robots:
                cond = sizes[size_key(robot, engine)]
                jobs.append(
                    job("size", sc, cond, SIZE_CONTROLLERS, kw["n_runs"], config.rate_hz, duration=kw["duration"])
                )
    return jobs
