"""One closed-loop run with the user's own parameters: ``omrctl simulate``.

:func:`run` builds the controller from a :class:`~omrctl.core.params_io.ParamsFile` (a preset,
a case, the robot and the overrides; a parameter file or a preset), the plant from the
same file's robot -- the paper's model (11) (:class:`omrctl.world.plant.Plant`, with Section 4's
h) or MuJoCo (:class:`omrctl.world.mujoco.MujocoPlant`, the ``mujoco`` extra) -- and runs
:func:`omrctl.simulate` on Section 4's circle from the paper's start ξ(0) = (0.1, 0.1, 0.1).
:func:`write_outputs` writes into one directory:

* ``metrics.json`` -- the run's settings and its figures of merit (:mod:`omrctl.loop.metrics`):
  funnel held (14), tail max |e_i|, IAE, control energy, chattering index, the share of
  time with ϱ > 0.5, and the full :class:`omrctl.loop.metrics.Metrics`;
* ``params.toml`` -- every parameter the run used (a file ``--params`` reads back);
* ``result.npz`` -- the recorded run (:meth:`omrctl.loop.SimResult.to_npz`; ``omrctl animate``
  reads it);
* ``errors.png`` (e_i against ±ρ_i), ``control.png`` (u_i), ``switch.png`` (ϱ),
  ``trajectory.png`` (:mod:`omrctl.view.plots`, the ``plot`` extra);
* ``log.csv`` -- the run as a robot log (docs/log-format.md): the voltages, the raw
  encoder counters, gyro and pose fixes (:func:`omrctl.loop.log.raw_sample`), the reference and
  the controller's outputs (:func:`run_logged`);
* ``run.gif`` -- the top-view animation (:func:`omrctl.view.animate.animate`), unless skipped.

With ``play`` set, the run is open loop: the voltages of a profile or log
(``omrctl identify plan``) played from rest at the origin for the profile's length (at
most ``duration``), and the log has no reference or controller outputs.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from .._omrctl import Controller
from ..core.defaults import PAPER_XI0, RATE_HZ, RUN_SECONDS
from ..core.params_io import ParamsFile, write_params
from ..loop import SimResult, simulate
from ..loop.log import Log, Playback, RawTap, SensorSpec, log_of_run, read_profile, write_log
from ..world.plant import Plant, PlantParams

__all__ = ["PLANTS", "RunSettings", "make_plant", "run", "run_logged", "run_report", "write_outputs"]

PlantKind = Literal["model", "mujoco"]

PLANTS: tuple[PlantKind, ...] = ("model", "mujoco")
"""The plants a run can drive: the paper's model (11) or the MuJoCo physics engine."""


@dataclass(frozen=True)
class RunSettings:
    """What one run is: the parameters, the plant, the control rate [Hz] and the
    simulated time [s]."""

    params: ParamsFile
    plant: PlantKind = "model"
    rate_hz: float = RATE_HZ
    duration: float = RUN_SECONDS
    play: str | None = None

    def __post_init__(self) -> None:
        if self.plant not in PLANTS:
            raise ValueError(f"plant must be one of {', '.join(PLANTS)}, got {self.plant!r}")
        for name in ("rate_hz", "duration"):
            value = getattr(self, name)
            if not (value > 0.0 and value < float("inf")):
                raise ValueError(f"{name} must be positive and finite, got {value!r}")

    @property
    def label(self) -> str:
        where = "MuJoCo" if self.plant == "mujoco" else "plant (11)"
        if self.play is not None:
            return f"open-loop playback of {self.play}, {self.rate_hz:g} Hz on {where}"
        return f"{self.params.preset} preset, Case {self.params.case}, {self.rate_hz:g} Hz on {where}"


def make_plant(kind: PlantKind, robot: PlantParams) -> Any:
    """The plant ``kind`` of the robot ``robot``: ``Plant(robot)`` (model (11) with
    Section 4's h) or one MuJoCo robot (raises ImportError naming the ``mujoco`` extra
    if MuJoCo is not installed)."""
    if kind == "model":
        return Plant(robot)
    from ..world.mujoco import require_mujoco

    require_mujoco()
    from ..world.mujoco.plant import MujocoPlant

    return MujocoPlant(robot).single()


def run(settings: RunSettings, *, progress: bool | None = None) -> SimResult:
    """Runs the closed loop of ``settings`` on Section 4's circle from the paper's start."""
    robot = PlantParams.of(settings.params.model)
    return simulate(
        Controller(settings.params.params),
        plant=make_plant(settings.plant, robot),
        xi0=PAPER_XI0,
        duration=settings.duration,
        rate_hz=settings.rate_hz,
        progress=progress,
        label=settings.label,
    )


def run_logged(
    settings: RunSettings, *, progress: bool | None = None, sensors: SensorSpec | None = None, seed: int = 0
) -> tuple[SimResult, Log]:
    """Runs ``settings`` (closed loop, or with ``play`` the profile's voltages) with a
    :class:`omrctl.loop.log.RawTap` as the sensor hook; returns the run and its log."""
    robot = PlantParams.of(settings.params.model)
    tap = RawTap(sensors or SensorSpec(), settings.rate_hz, seed=seed)
    controller: Any = Controller(settings.params.params)
    duration, xi0 = settings.duration, PAPER_XI0
    if settings.play is not None:
        t, u, _ = read_profile(settings.play)
        controller = Playback(t - t[0], u)
        duration, xi0 = min(settings.duration, controller.end - 1.0 / settings.rate_hz), (0.0, 0.0, 0.0)
    result = simulate(
        controller,
        plant=make_plant(settings.plant, robot),
        xi0=xi0,
        duration=duration,
        rate_hz=settings.rate_hz,
        progress=progress,
        label=settings.label,
        sensor=tap,
    )
    log = log_of_run(tap, result, closed_loop=settings.play is None, source="omrctl simulate", plant=settings.plant)
    return result, log


def run_report(settings: RunSettings, result: SimResult) -> dict[str, Any]:
    """The content of ``metrics.json``: the settings, the headline figures and the full
    metrics (non-finite numbers as null)."""
    m = result.metrics.to_dict()
    ok = bool(result.completed and result.metrics.finite)
    pf = settings.params
    return {
        "command": "omrctl simulate",
        "preset": pf.preset,
        "case": pf.case,
        "seed": pf.seed,
        "params_file": str(pf.path) if pf.path is not None else None,
        "overrides": list(pf.overrides),
        "plant": settings.plant,
        "rate_hz": settings.rate_hz,
        "duration_s": settings.duration,
        "completed": bool(result.completed),
        "error": result.error,
        "funnel_held": ok and bool(result.metrics.funnel_held),
        "max_ratio": m["max_ratio"],
        "tail_max_abs_e": m["tail_max_abs_e"],
        "tail_window_s": m["tail_window"],
        "iae": m["iae"],
        "control_energy": m["control_energy"],
        "chattering_index": m["chattering_index"],
        "switch_share": m["switch_share"],
        "switch_threshold": m["switch_threshold"],
        "max_abs_u": m["max_abs_u"],
        "wall_time_s": result.wall_time,
        "metrics": m,
    }


def write_outputs(
    settings: RunSettings,
    result: SimResult,
    out: str | Path,
    *,
    animation: bool = True,
    dpi: int = 110,
    progress: bool | None = None,
    log: Log | None = None,
) -> list[Path]:
    """Writes the files of the module docstring into ``out`` (``log.csv`` if ``log`` is
    given); returns their paths (the figures and the animation need the ``plot`` extra)."""
    from ..view import plots
    from ..view.animate import animate

    d = Path(out)
    d.mkdir(parents=True, exist_ok=True)
    report = run_report(settings, result)
    (d / "metrics.json").write_text(json.dumps(report, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    paths = [d / "metrics.json", write_params(d / "params.toml", settings.params), result.to_npz(d / "result.npz")]
    if log is not None:
        paths.append(write_log(d / "log.csv", log))
    title = settings.label
    paths += [
        plots.plot_errors(result, d / "errors.png", title=f"Tracking errors and funnel: {title}", dpi=dpi),
        plots.plot_control(result, d / "control.png", title=f"Control effort: {title}", dpi=dpi),
        plots.plot_switch(result, d / "switch.png", title=rf"Switching signal $\varrho$: {title}", dpi=dpi),
        plots.plot_trajectory(result, d / "trajectory.png", title=f"Trajectory: {title}", dpi=dpi),
    ]
    if animation:
        robot = PlantParams.of(settings.params.model)
        paths.append(animate(result, d / "run.gif", robot=robot, title=title, progress=progress))
    return paths
