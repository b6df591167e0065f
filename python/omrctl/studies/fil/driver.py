"""The lockstep driver: MuJoCo and the firmware, one frame each way per control period.

Each period k (t = k / rate): MuJoCo's state -> the sensor models (encoder counters,
rate gyro, optional pose fixes) -> a SENSOR frame with the reference at t (through the
fault injector), an extra 0x00 and a TICK -> one ACTUATOR frame back (or a timeout, which
ends the run with a verdict) -> the voltages ``duty_i u_max / 32767`` held on MuJoCo for
one period.  Every byte written and read goes to the wire log when one is given.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from ... import _omrctl
from ...core.defaults import PAPER_XI0, RATE_HZ, RUN_SECONDS
from ...core.progress import Progress
from ...world.references import Circle, Reference
from ...world.sensors import EncoderCounts, PoseFixes, RateGyro
from .codec import (
    LINK_VERSION,
    TRAJ_CIRCLE,
    ActuatorFrame,
    CommandFrame,
    FrameReader,
    HelloFrame,
    SensorFrame,
    SensorTrajFrame,
    TickFrame,
    encode,
)
from .faults import Fate, FaultPlan, Injector
from .link import Link
from .wire import Record, WireLog

__all__ = ["FilConfig", "FilTrace", "robot_model", "run_lockstep"]


def robot_model() -> _omrctl.RobotModel:
    """The MuJoCo robot of the run: Section 4's robot with the default model's floor mu."""
    from ...world.mujoco.model import floor_mu

    paper = _omrctl.RobotModel.paper()
    return paper.replace(mu=floor_mu(paper))


@dataclass(frozen=True)
class FilConfig:
    """What one run is.

    Attributes:
        case: the paper case of the recommended preset (1 or 2).
        duration: robot time [s]; the run has ``round(duration * rate_hz) + 1`` periods.
        rate_hz: control rate [Hz].
        xi0: start pose.
        counts_per_rev: encoder counts per wheel revolution.
        gyro_sigma, gyro_bias: the rate gyro's white noise [rad/s] and bias [rad/s].
        fix_rate_hz: pose fixes per second (0: none); the fixes have no latency.
        fix_sigma: the fixes' noise (x, y, theta) [m, m, rad].
        seed: seed of the sensor noise (the faults have their own, in ``faults``).
        timeout: wall seconds to wait for one frame from the firmware.
        faults: the faults to inject.
        onboard_reference: send Section 4's circle as a trajectory choice (SENSOR_TRAJ,
            the firmware computes it) rather than explicitly (SENSOR): 31 bytes fewer a
            period. Only for the default ``Circle()`` at 1 kHz; False is the ablation.
    """

    case: int = 1
    duration: float = RUN_SECONDS
    rate_hz: float = RATE_HZ
    xi0: tuple[float, float, float] = PAPER_XI0
    counts_per_rev: int = 2048
    gyro_sigma: float = 0.005
    gyro_bias: float = 0.01
    fix_rate_hz: float = 50.0
    fix_sigma: tuple[float, float, float] = (0.002, 0.002, 0.002)
    seed: int = 0
    timeout: float = 2.0
    faults: FaultPlan = field(default_factory=FaultPlan)
    onboard_reference: bool = True

    def __post_init__(self) -> None:
        if self.case not in (1, 2):
            raise ValueError(f"case must be 1 or 2, got {self.case!r}")
        for name in ("duration", "rate_hz", "timeout"):
            v = getattr(self, name)
            if not (v > 0.0 and math.isfinite(v)):
                raise ValueError(f"{name} must be positive and finite, got {v!r}")
        if not (self.fix_rate_hz >= 0.0 and math.isfinite(self.fix_rate_hz)):
            raise ValueError(f"fix_rate_hz must be >= 0 and finite, got {self.fix_rate_hz!r}")

    @property
    def periods(self) -> int:
        return round(self.duration * self.rate_hz) + 1

    def params(self) -> _omrctl.Params:
        """The controller's parameters: the recommended preset of the case for the robot."""
        return _omrctl.Params.recommended(self.case, robot_model())


IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]


@dataclass
class FilTrace:
    """One run, period by period (arrays of ``periods`` rows; a run that ended early is
    cut at the last answered period).  ``xi, xi_dot`` are MuJoCo's true state at the
    start of each period, ``u`` the voltages applied over it."""

    t: FloatArray
    xi: FloatArray
    xi_dot: FloatArray
    xi_d: FloatArray
    xi_d_dot: FloatArray
    xi_d_ddot: FloatArray
    duty: IntArray
    u: FloatArray
    status: IntArray
    xi_ratio: FloatArray
    seq_echo: IntArray
    frame_errors: IntArray
    wd_trips: IntArray
    fate: IntArray
    hellos: list[tuple[int, HelloFrame]] = field(default_factory=list)
    resets: list[tuple[int, str]] = field(default_factory=list)
    completed: bool = True
    error: str | None = None
    wall_time: float = 0.0
    host_frame_errors: int = 0
    link: str = ""

    @property
    def valid(self) -> npt.NDArray[np.bool_]:
        """Periods whose SENSOR frame went out intact."""
        out: npt.NDArray[np.bool_] = self.fate == int(Fate.SENT)
        return out


class _Receiver:
    """Frames from the firmware, with a deadline per frame; logs every byte read."""

    def __init__(self, link: Link, wire: WireLog | None) -> None:
        self.link, self.wire = link, wire
        self.reader = FrameReader()
        self.queue: list[Any] = []

    def next_actuator(self, timeout: float) -> ActuatorFrame | None:
        f = self._next(ActuatorFrame, timeout)
        return f if isinstance(f, ActuatorFrame) else None

    def next_hello(self, timeout: float) -> HelloFrame | None:
        f = self._next(HelloFrame, timeout)
        return f if isinstance(f, HelloFrame) else None

    def _next(self, kind: type[Any], timeout: float) -> Any:
        deadline = time.monotonic() + timeout
        while True:
            for i, f in enumerate(self.queue):
                if isinstance(f, kind):
                    del self.queue[i]
                    return f
            left = deadline - time.monotonic()
            if left <= 0.0:
                return None
            data = self.link.read(left)
            if data:
                if self.wire is not None:
                    self.wire.write(Record.FROM_FIRMWARE, data)
                self.queue += [frame for frame, _ in self.reader.feed(data)]


def _empty(n: int) -> dict[str, Any]:
    f3 = ("xi", "xi_dot", "xi_d", "xi_d_dot", "xi_d_ddot", "u")
    out: dict[str, Any] = {k: np.full((n, 3), np.nan) for k in f3}
    out["duty"] = np.zeros((n, 3), dtype=np.int64)
    out["xi_ratio"] = np.full(n, np.nan)
    for k in ("status", "seq_echo", "frame_errors", "wd_trips", "fate"):
        out[k] = np.zeros(n, dtype=np.int64)
    return out


class _Sensors:
    def __init__(self, cfg: FilConfig) -> None:
        self.enc = EncoderCounts(cfg.counts_per_rev)
        self.gyro = RateGyro(cfg.gyro_sigma, cfg.gyro_bias, seed=cfg.seed + 1)
        self.fixes = (
            PoseFixes(cfg.fix_rate_hz, 0.0, cfg.fix_sigma, seed=cfg.seed + 2) if cfg.fix_rate_hz > 0.0 else None
        )

    def frame(self, seq: int, k: int, t: float, plant: Any, ref: Reference | None) -> SensorFrame | SensorTrajFrame:
        """Period ``k``'s SENSOR frame with ``ref`` at ``t``, or with ``ref`` None the
        SENSOR_TRAJ frame of the circle computed on board at period ``k``."""
        counts = self.enc.read(t, plant)
        gyro = self.gyro.read(plant)
        fix = self.fixes.read(t, plant) if self.fixes is not None else None
        pose = None if fix is None else (float(fix[0][0]), float(fix[0][1]), float(fix[0][2]))
        if ref is None:
            return SensorTrajFrame(seq, counts, gyro, pose, TRAJ_CIRCLE, k)
        q, dq, ddq = ref(t)
        return SensorFrame(seq, counts, gyro, pose, q, dq, ddq)


def run_lockstep(
    link: Link,
    config: FilConfig,
    *,
    wire: WireLog | None = None,
    reference: Reference = Circle(),
    progress: bool | None = None,
) -> FilTrace:
    """Runs ``config`` through ``link`` on MuJoCo; returns the trace (never hangs: a
    missing frame ends the run with ``completed`` False and the reason in ``error``)."""
    from ...world.mujoco import require_mujoco

    require_mujoco()
    from ...world.mujoco.plant import MujocoPlant

    plant = MujocoPlant(robot_model())
    plant.reset(config.xi0)
    u_max = float(config.params().u_max)
    dt = 1.0 / config.rate_hz
    n = config.periods
    a = _empty(n)
    a["t"] = np.arange(n) * dt
    sensors, inj = _Sensors(config), Injector(config.faults, config.rate_hz)
    rx = _Receiver(link, wire)
    trace_hellos: list[tuple[int, HelloFrame]] = []
    resets: list[tuple[int, str]] = []
    bar = Progress(n, enabled=progress, label="fil")
    # Section 4's circle goes as a trajectory choice (SENSOR_TRAJ) unless the run asks
    # for the explicit reference; any other reference is sent explicitly (SENSOR).
    on_board = config.onboard_reference and reference == Circle() and config.rate_hz == 1000.0
    wall0 = time.perf_counter()
    error = _first_hello(rx, config, trace_hellos)
    k = 0
    while error is None and k < n:
        seq = k & 0xFFFF
        kind = inj.reset_at(k)
        if kind is not None:
            error = _reset(link, rx, wire, kind, config.timeout, k, trace_hellos)
            resets.append((k, kind))
            if error is not None:
                break
        if not (np.isfinite(plant.xi).all() and np.isfinite(plant.xi_dot).all()):
            error = f"MuJoCo's state is not finite at period {k} (t = {k * dt:g} s)"
            break
        frame = sensors.frame(seq, k, float(a["t"][k]), plant, None if on_board else reference)
        raw, fate = inj.apply(k, encode(frame))
        data = raw + b"\x00" + encode(TickFrame(seq))
        link.write(data)
        if wire is not None:
            wire.write(Record.TO_FIRMWARE, data)
        a["xi"][k], a["xi_dot"][k] = plant.xi[0], plant.xi_dot[0]
        a["xi_d"][k], a["xi_d_dot"][k], a["xi_d_ddot"][k] = reference(float(a["t"][k]))
        a["fate"][k] = int(fate)
        act = rx.next_actuator(config.timeout)
        if act is None:
            error = f"no ACTUATOR frame for period {k} (t = {k * dt:g} s) within {config.timeout:g} s"
            break
        _store(a, k, act, u_max)
        plant.advance(a["u"][k], dt)
        k += 1
        if k >= bar.next_check:
            bar.update(k)
    wall = time.perf_counter() - wall0
    bar.close(k)
    cut = {name: v[:k] for name, v in a.items()}
    return FilTrace(
        **cut,
        hellos=trace_hellos,
        resets=resets,
        completed=error is None,
        error=error,
        wall_time=wall,
        host_frame_errors=rx.reader.errors,
        link=link.name,
    )


def _first_hello(rx: _Receiver, config: FilConfig, hellos: list[tuple[int, HelloFrame]]) -> str | None:
    """Waits for the HELLO of the first boot; an error text if none comes or it is not
    this run's case or link version."""
    hello = rx.next_hello(config.timeout)
    if hello is None:
        return f"no HELLO frame from the firmware within {config.timeout:g} s of the start"
    hellos.append((0, hello))
    if hello.case != config.case or hello.version != LINK_VERSION:
        return f"the firmware runs Case {hello.case} (link version {hello.version}); the run is Case {config.case}"
    return None


def _store(a: dict[str, Any], k: int, act: ActuatorFrame, u_max: float) -> None:
    a["duty"][k] = act.duty
    a["u"][k] = act.volts(u_max)
    a["status"][k] = act.status
    a["xi_ratio"][k] = act.xi_ratio
    a["seq_echo"][k] = act.seq_echo
    a["frame_errors"][k] = act.frame_errors
    a["wd_trips"][k] = act.wd_trips


def _reset(
    link: Link,
    rx: _Receiver,
    wire: WireLog | None,
    kind: str,
    timeout: float,
    k: int,
    hellos: list[tuple[int, HelloFrame]],
) -> str | None:
    """A reset before period k, after the ACTUATOR answering the last TICK and before
    anything else is written; returns an error text if the firmware does not say HELLO
    again.

    Before a cold one the host writes the COMMAND that forgets the snapshot and a TICK
    without a SENSOR frame: a period in which the firmware does not step, so takes no
    new snapshot, and whose ACTUATOR (read, logged, not applied to the robot) shows the
    COMMAND was taken in before the reset."""
    if kind == "cold":
        seq = k & 0xFFFF
        data = encode(CommandFrame(seq)) + encode(TickFrame(seq))
        link.write(data)
        if wire is not None:
            wire.write(Record.TO_FIRMWARE, data)
        if rx.next_actuator(timeout) is None:
            return f"no ACTUATOR frame within {timeout:g} s after the COMMAND before the cold reset at period {k}"
    if wire is not None:
        wire.reset()
    link.reset()
    hello = rx.next_hello(timeout)
    if hello is None:
        return f"no HELLO frame within {timeout:g} s of the {kind} reset before period {k}"
    hellos.append((k, hello))
    return None
