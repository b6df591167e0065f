"""The evaluation's units of work: a job steps every controller times every Monte Carlo
run of one scenario and condition as one batch on :func:`omrctl.loop.run`.

Per-run figures (:data:`METRICS`) are the streaming ones of
:class:`omrctl.loop.metrics.MetricsAccumulator`, from the *true* error ``e = xi - xi_d``
against the funnel rho(t) of the scenario's case, whatever the controller is told.  A run
*fails* (counted, its message kept) when a step is rejected (``StepError``) or the
voltage or plant state stops being finite; its row is then parked on the reference.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ..._omrctl import ControllerBank
from ...core._typing import FloatArray
from ...core.defaults import PAPER_XI0
from ...core.funnel import Funnel
from ...loop import Accumulate, Delayed, Noisy, Recorder, RowNoise, Sensor, SupplyLimit, run
from ...loop.baselines import ComputedTorqueBank, PDGains, PIDBank, PIDGains, RobotModel
from ...loop.metrics import RUN_SUMMARIES, MetricsAccumulator
from ...world.plant import PlantBank, PlantOptions, PlantParams
from ...world.references import Reference
from ...world.sensors import EncoderOdometry, WheelEncoders
from .conditions import INF
from .draws import draw_runs
from .sensing import install as install_sensing
from .spec import (
    CONTROLLERS,
    EXTRA_CONTROLLERS,
    LOW_RATE_CONTROLLERS,
    MAIN_CONTROLLERS,
    MUJOCO_CONTROLLERS,
    SCENARIOS,
    SENSING_CONTROLLERS,
    Condition,
    SuiteConfig,
    conditions,
    mujoco_conditions,
    plant_conditions,
    push_condition,
    sensing_conditions,
)
from .traction import traction_jobs

__all__ = [
    "ENGINES",
    "METRICS",
    "Trace",
    "Batch",
    "run_batch",
    "Job",
    "TuneJob",
    "ControllerRuns",
    "JobResult",
    "TuneResult",
    "run_job",
    "tune_bandwidth",
    "build_jobs",
    "TUNE_XI0",
    "mujoco_available",
]

Engine = Callable[[Sequence[PlantParams], Any, Any], Any]


def _mujoco_engine(plants: Sequence[PlantParams], options: Any, disturbance: Any) -> Any:
    from ...world.mujoco.model import ModelOptions
    from ...world.mujoco.plant import MujocoPlant  # imports mujoco: only when a MuJoCo job runs

    return MujocoPlant(list(plants), options=options or ModelOptions(), disturbance=disturbance, track_slip=True)


ENGINES: dict[str, Engine] = {
    "model": lambda plants, options, disturbance: PlantBank(
        list(plants), disturbance=disturbance, options=options or PlantOptions()
    ),
    "mujoco": _mujoco_engine,
}
"""Plant engines by name: ``engine(params per row, options, disturbance) -> plant`` of
that many rows (:class:`omrctl.loop.PlantLike`), ``options`` being the condition's
:attr:`~omrctl.studies.eval.spec.Condition.engine_options`.  ``"model"`` is the paper's (11)
integrated by RK4 (:class:`omrctl.world.plant.PlantBank`, options
:class:`~omrctl.world.plant.PlantOptions`); ``"mujoco"`` the MuJoCo robot
(:class:`omrctl.world.mujoco.MujocoPlant`, options :class:`omrctl.world.mujoco.ModelOptions`; needs
the ``mujoco`` extra)."""


def mujoco_available() -> bool:
    """Whether the ``mujoco`` package (>= 4) imports: the MuJoCo jobs need it."""
    from ...world.mujoco import require_mujoco

    try:
        require_mujoco()
    except ImportError:
        return False
    return True


METRICS = (
    "completed", "success", *(m for m in RUN_SUMMARIES if m != "held"), "fail_time", "max_slip", "max_slip_late",
    "slip_time",
)  # fmt: skip
"""Per-run metric names (booleans as 0/1): ``completed`` and ``success`` (completed and
inside the funnel at every sample) and ``fail_time`` from the loop, ``max_slip`` the
largest wheel slip speed [m/s] of the run (MuJoCo: rim speed against the wheel centre's
speed along its rolling direction, ``MujocoPlant.slip``; NaN on plants without slip),
``max_slip_late`` the same after the first second and ``slip_time`` the time with some
wheel slipping by more than 10 % of its rim speed [s] (``MujocoPlant.max_slip_late``,
``MujocoPlant.slip_time``; NaN without slip), the others from
:meth:`omrctl.loop.metrics.MetricsAccumulator.summary`."""


@dataclass
class Trace:
    """Decimated signals of one run: t (m,), true e (m, 3), rho (m, 3), u (m, 3),
    switch (m,); NaN after the run failed."""

    t: FloatArray
    e: FloatArray
    rho: FloatArray
    u: FloatArray
    switch: FloatArray


@dataclass
class Batch:
    """Per-row metrics (:data:`METRICS`), failure messages and the traced rows."""

    metrics: dict[str, FloatArray]
    errors: list[str | None]
    traces: dict[int, Trace]


def _traces(rec: Recorder, rows: Sequence[int], funnel: Funnel) -> dict[int, Trace]:
    a = rec.arrays()
    gone = ~a["alive"]  # a failed run's trace ends at the failure
    e = np.where(gone[:, :, None], np.nan, a["xi"] - a["ref"][:, 0][:, None, :])
    u = np.where(gone[:, :, None], np.nan, a["u_plant"])
    q = np.where(gone, np.nan, a["switch"])
    rho = funnel.rho(a["t"])
    return {row: Trace(t=a["t"], e=e[:, i], rho=rho, u=u[:, i], switch=q[:, i]) for i, row in enumerate(rows)}


def run_batch(
    blocks: Sequence[tuple[Any, slice]],
    plant: Any,
    reference: Reference,
    funnel: Funnel,
    xi0: FloatArray,
    *,
    rate_hz: float,
    duration: float,
    tail_window: float,
    sensor: Sensor | None = None,
    supply: float = INF,
    event_time: float = INF,
    trace_rows: Sequence[int] = (),
    trace_hz: float = 500.0,
    tick: Callable[[int], None] | None = None,
) -> Batch:
    """Steps the rows of ``plant`` (the blocks' slices partition them) from ``xi0`` for
    ``duration`` s at ``rate_hz`` and returns the per-run metrics."""
    n_rows = int(plant.n)
    dt = 1.0 / rate_hz
    t_end = round(duration * rate_hz) * dt
    acc = MetricsAccumulator(n_rows, t_end=t_end, tail_window=tail_window, event_time=event_time, period=dt)
    observers: list[Any] = [Accumulate(acc, funnel.rho)]
    rec = None
    if trace_rows:
        rec = Recorder(
            ("t", "xi", "ref", "u_plant", "switch", "alive"), rows=trace_rows, every=max(1, round(rate_hz / trace_hz))
        )
        observers.append(rec)
    with np.errstate(all="ignore"):  # a diverging run overflows before it is parked
        loop = run(
            list(blocks),
            plant,
            reference,
            rate_hz=rate_hz,
            duration=duration,
            xi0=xi0,
            xi_dot0=0.0,
            sensor=sensor,
            actuator=SupplyLimit(supply) if supply < INF else None,
            observers=observers,
            tick=tick,
        )
    s = acc.summary()
    held = s.pop("held") > 0.5
    slips = {k: getattr(plant, k, None) for k in ("max_slip", "max_slip_late", "slip_time")}
    metrics = {
        "completed": loop.alive.astype(np.float64),
        "success": (loop.alive & held).astype(np.float64),
        **s,
        "fail_time": loop.fail_time.copy(),
        **{
            k: np.full(n_rows, np.nan) if v is None else np.asarray(v, dtype=np.float64).copy()
            for k, v in slips.items()
        },
    }
    return Batch(
        {k: metrics[k] for k in METRICS}, list(loop.errors), _traces(rec, trace_rows, funnel) if rec is not None else {}
    )


def _cost(n_steps: int, n_rows: int, rate_hz: float, engine: str = "model") -> float:
    """Rough wall-time model of a batch [µs]: the controllers' step plus the plant's RK4
    steps (at most 1 ms each), or MuJoCo's (about 150 µs per row and 0.5 ms step)."""
    if engine == "mujoco":
        substeps = max(1, math.ceil(2000.0 / rate_hz - 1e-9))
        return n_steps * (2.5 * n_rows + 150.0 + substeps * 150.0 * n_rows)
    substeps = max(1, math.ceil(1000.0 / rate_hz - 1e-9))
    return n_steps * (2.5 * n_rows + 150.0 + substeps * (1.0 * n_rows + 80.0))


Group = Literal["main", "sweep", "push", "plant", "lowrate", "mujoco", "sensing", "traction", "size"]


@dataclass(frozen=True)
class Job:
    """One batch: a scenario under a condition at a rate, every controller times every run.

    ``group`` is ``"main"`` (the Monte Carlo at the nominal rate), ``"sweep"`` (the rate
    sweep), ``"push"`` (the push-force sweep), ``"plant"`` (the harder plants),
    ``"lowrate"`` (the ±30 % Monte Carlo at 200 Hz on every scenario), ``"mujoco"``
    (the MuJoCo robot), ``"sensing"`` (what the controller is told on MuJoCo,
    :mod:`omrctl.studies.eval.sensing`), ``"traction"`` or ``"size"``
    (:mod:`omrctl.studies.eval.traction`).
    ``pid_omega`` and ``ct_omega`` are the tuned bandwidths of the baselines; ``trace``
    keeps run 0's signals of every controller (for the plots).
    """

    group: Group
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
        return round(self.duration * self.rate_hz) + 1

    @property
    def cost(self) -> float:
        """Estimated wall time [µs] (for scheduling and the progress bar)."""
        return _cost(self.n_steps, len(self.controllers) * self.n_runs, self.rate_hz, self.condition.engine)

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


def _sensor(cond: Condition, n_runs: int, groups: int, seed: int) -> Sensor | None:
    """The measurement chain of a condition: the encoders' ξ̇ or noise (one draw per run,
    shared by the controllers), then the delay."""
    sigma = cond.sigma_xi + cond.sigma_xi_dot
    sensor: Sensor | None = Noisy(RowNoise(sigma, n_runs, groups, (seed, 3))) if any(sigma) else None
    if cond.encoders:
        if sensor is not None:
            raise ValueError(f"condition {cond.key!r}: encoders and sensor noise do not combine")
        sensor = EncoderOdometry(encoders=WheelEncoders(8192), position="true")
    if cond.delay > 0:
        sensor = Delayed(cond.delay) if sensor is None else Delayed(cond.delay, sensor)
    return sensor


def run_job(job: Job, tick: Callable[[int], None] | None = None) -> JobResult:
    """Runs one job in this process; ``tick(k)`` is called as k more steps are done."""
    t0 = time.perf_counter()
    sc = SCENARIOS[job.scenario]
    cond = job.condition
    n = job.n_runs
    draws = draw_runs(sc, n, job.seed, cond.spread, base=cond.plant_base())
    specs = [CONTROLLERS[k] for k in job.controllers]
    ordered = [s for s in specs if s.kind == "core"] + [s for s in specs if s.kind != "core"]
    offset = {s.key: i * n for i, s in enumerate(ordered)}
    funnel = sc.funnel
    blocks: list[tuple[Any, slice]] = []
    core = [s for s in ordered if s.kind == "core"]
    if core:
        model = cond.controller_model()
        params = [s.core_params(sc.case, seed, cond.u_max, model) for s in core for seed in draws.seeds]
        blocks.append((ControllerBank(params), slice(0, len(params))))
    for s in ordered[len(core) :]:
        sl = slice(offset[s.key], offset[s.key] + n)
        if s.kind == "pid":
            bank: Any = PIDBank(PIDGains.from_bandwidth(job.pid_omega), n, funnel=funnel, u_max=cond.u_max)
        else:
            bank = ComputedTorqueBank(
                PDGains.from_bandwidth(job.ct_omega),
                RobotModel.of(draws.plants),
                use_eta=s.use_eta,
                funnel=funnel,
                u_max=cond.u_max,
            )
        blocks.append((bank, sl))
    push = cond.push
    plant = ENGINES[cond.engine](list(draws.plants) * len(ordered), cond.engine_options, push.at if push else None)
    sensor = _sensor(cond, n, len(ordered), job.seed)
    watched = None
    if cond.sensing is not None:
        plant, watched = install_sensing(cond.sensing, plant, n, len(ordered), job.seed, job.rate_hz)
        sensor = watched
    batch = run_batch(
        blocks,
        plant,
        sc.reference,
        funnel,
        np.tile(draws.xi0, (len(ordered), 1)),
        rate_hz=job.rate_hz,
        duration=job.duration,
        tail_window=job.tail_window,
        sensor=sensor,
        supply=cond.supply,
        event_time=push.start if push else INF,
        trace_rows=[offset[s.key] for s in ordered] if job.trace else (),
        tick=tick,
    )
    if watched is not None:  # the sensing figures, and why an estimator row failed
        batch.metrics.update(watched.metrics())
        for i, e in enumerate(getattr(watched.inner, "errors", ())):
            if e is not None and batch.errors[i] is not None:
                batch.errors[i] = e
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


TUNE_XI0: tuple[float, float, float] = PAPER_XI0
"""Initial pose of the tuning run (the reproduction's, :data:`omrctl.core.defaults.PAPER_XI0`)."""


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
        return round(self.duration * self.rate_hz) + 1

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
    bank: Any
    if job.kind == "pid":
        bank = PIDBank([PIDGains.from_bandwidth(w) for w in job.omegas], n, funnel=funnel)
    else:
        bank = ComputedTorqueBank(
            [PDGains.from_bandwidth(w) for w in job.omegas], RobotModel.of(PlantParams(), n), funnel=funnel
        )
    plant = ENGINES["model"]([PlantParams()] * n, None, None)
    batch = run_batch(
        [(bank, slice(0, n))],
        plant,
        sc.reference,
        funnel,
        np.tile(TUNE_XI0, (n, 1)),
        rate_hz=job.rate_hz,
        duration=job.duration,
        tail_window=job.tail_window,
        tick=tick,
    )
    m = batch.metrics
    iae = m["iae"]
    feasible = (m["completed"] > 0.5) & (m["sat_share"] <= job.max_sat_share) & np.isfinite(iae)
    if not feasible.any():
        raise RuntimeError(f"tuning {job.kind}: no feasible bandwidth in the grid")
    best = float(np.min(iae[feasible]))
    good = np.flatnonzero(feasible & (iae <= (1.0 + job.knee) * best))
    chosen = float(job.omegas[int(good[0])])
    rule = (
        f"smallest ω with IAE within {100 * job.knee:g} % of the best among runs with the "
        f"limit active ≤ {100 * job.max_sat_share:g} % of the time"
    )
    return TuneResult(
        job.kind,
        list(job.omegas),
        [float(x) for x in iae],
        [float(x) for x in m["sat_share"]],
        [bool(x) for x in m["completed"] > 0.5],
        [bool(x) for x in m["success"] > 0.5],
        chosen,
        rule,
    )


def build_jobs(config: SuiteConfig, pid_omega: float, ct_omega: float, *, mujoco: bool | None = None) -> list[Job]:
    """The suite's jobs: every scenario in the undisturbed conditions, the disturbed
    conditions on ``config.disturbed_scenarios``, the rate sweep and the push sweep (on
    the Case 1 circle), the harder plants on ``config.plant_scenarios``, the ±30 %
    Monte Carlo at ``config.low_rate`` on every scenario, the MuJoCo conditions on
    ``config.mujoco_scenarios`` and the sensing axis on ``config.sensing_scenarios`` (its
    slip events on the first of them) if ``mujoco`` (default: if it imports), and the
    traction and robot-size axes (:func:`omrctl.studies.eval.traction.traction_jobs`); only
    the groups ``config`` wants (:meth:`SuiteConfig.wants`)."""
    conds = conditions(config.duration)

    def job(
        group: Group,
        scenario: str,
        cond: Condition,
        controllers: tuple[str, ...],
        n_runs: int,
        rate_hz: float,
        trace: bool = False,
        duration: float = config.duration,
    ) -> Job:
        tail = min(config.tail_window, 0.5 * duration)
        return Job(
            group, scenario, cond, controllers, n_runs, rate_hz, duration, config.seed, tail, pid_omega, ct_omega, trace
        )

    every = MAIN_CONTROLLERS + EXTRA_CONTROLLERS
    jobs = []
    for sc in config.scenarios:
        for cond in conds.values():
            if not cond.undisturbed and sc not in config.disturbed_scenarios:
                continue
            traced = sc == "circle1" and cond.key in ("exact", "push")  # plotted
            ctrls = every if cond.extras else MAIN_CONTROLLERS
            jobs.append(job("main", sc, cond, ctrls, config.n_runs, config.rate_hz, traced))
    for sc in config.sweep_scenarios:
        for rate in config.sweep_rates:
            jobs.append(job("sweep", sc, conds["mc"], MAIN_CONTROLLERS, config.sweep_runs, rate))
    for force in config.push_forces:
        push = push_condition(force, config.duration)
        jobs.append(job("push", "circle1", push, MAIN_CONTROLLERS, config.push_runs, config.rate_hz, True))
    harder = plant_conditions()
    for sc in config.plant_scenarios:
        for key in config.plant_conditions:
            jobs.append(job("plant", sc, harder[key], every, config.n_runs, config.rate_hz))
    for sc in config.scenarios:
        jobs.append(job("lowrate", sc, conds["mc"], LOW_RATE_CONTROLLERS, config.n_runs, config.low_rate))
    use_mujoco = mujoco if mujoco is not None else mujoco_available()
    if use_mujoco:
        mj = mujoco_conditions()
        for sc in config.mujoco_scenarios:
            for key in config.mujoco_conditions:
                jobs.append(
                    job("mujoco", sc, mj[key], MUJOCO_CONTROLLERS, config.mujoco_runs, config.rate_hz,
                        duration=config.mujoco_duration)
                )  # fmt: skip
    if use_mujoco and config.sensing_scenarios:
        sn = sensing_conditions(config.mujoco_duration)
        for sc in config.sensing_scenarios:
            for key in sn:
                event = sn[key].sensing
                if (
                    event is not None
                    and event.event
                    and (sc != config.sensing_scenarios[0] or event.event not in config.sensing_events)
                ):
                    continue
                jobs.append(
                    job("sensing", sc, sn[key], SENSING_CONTROLLERS, config.mujoco_runs, config.rate_hz,
                        duration=config.mujoco_duration)
                )  # fmt: skip
    jobs += traction_jobs(config, job, mujoco=use_mujoco)
    return [j for j in jobs if config.wants(j.group)]
