"""A firmware stand-in in pure Python, for the tests of the host side: the loop of the
link spec (estimator, controller, watchdog, snapshot) on :class:`omrctl.Estimator` and an
f32 :class:`omrctl.Controller`, behind the same bytes as the firmware.

After a gap longer than the estimator's ``dt_max`` it starts the estimator afresh at its
last pose.  It is a model of the firmware's loop, not the firmware: its actuator frames are not the
firmware's bit for bit (the firmware's estimator runs in f32).  The switches ``watchdog``
and ``mute_after`` exist for ablations (a loop without watchdog; a device that stops
answering).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ... import _omrctl
from ...core.defaults import RATE_HZ
from ...world.references import Circle
from .codec import (
    DUTY_FULL,
    LINK_VERSION,
    OP_FORGET_SNAPSHOT,
    ActuatorFrame,
    CommandFrame,
    FrameReader,
    HelloFrame,
    SensorFrame,
    SensorTrajFrame,
    Status,
    TickFrame,
    encode,
)

__all__ = ["LoopbackDevice", "LoopbackLink", "WatchdogTiming"]


@dataclass(frozen=True)
class WatchdogTiming:
    """Periods without a valid SENSOR frame before the outputs ramp (``hold``) and the
    ramp's length (``ramp``): the outputs are zero ``hold + ramp`` periods after the last
    valid frame."""

    hold: int = 20
    ramp: int = 30


def duty_of(u: float, u_max: float) -> int:
    """Q15 duty of a voltage: round-toward-zero(clamp(u / u_max, -1, 1) * 32767); 0 for NaN."""
    if not math.isfinite(u):
        return 0 if math.isnan(u) else (DUTY_FULL if u > 0 else -DUTY_FULL)
    return int(max(-1.0, min(1.0, u / u_max)) * DUTY_FULL)


class _Loop:
    """The state a reset either keeps (warm: the snapshot in RAM) or loses (cold)."""

    def __init__(self, params: _omrctl.Params, est: _omrctl.EstimatorParams, model: _omrctl.RobotModel) -> None:
        self.controller = _omrctl.Controller(params, dtype="float32")
        self.estimator = _omrctl.Estimator(est, model)
        self.periods = 0
        self.duty = (0, 0, 0)
        self.held_duty = (0, 0, 0)
        self.seq_echo = 0
        self.est_t: float | None = None
        self.est_xi: list[float] | None = None


class LoopbackDevice:
    """The loop of the link spec, fed bytes (:meth:`receive`) and answering bytes.

    Args:
        params: the controller's parameters (run in f32).
        estimator: the estimator's parameters.
        model: the robot model of the estimator's predictor.
        rate_hz: the control rate; firmware time is ``periods / rate_hz``.
        watchdog: with False the outputs stay at the last duty when frames stop (ablation).
        mute_after: stop answering after this many TICKs (ablation: a dead firmware).
        timing: the watchdog's hold and ramp.
        case: the paper case it says in its HELLO.
    """

    def __init__(
        self,
        params: _omrctl.Params,
        estimator: _omrctl.EstimatorParams,
        model: _omrctl.RobotModel,
        *,
        rate_hz: float = RATE_HZ,
        watchdog: bool = True,
        mute_after: int | None = None,
        timing: WatchdogTiming = WatchdogTiming(),
        case: int = 1,
    ) -> None:
        self._args = (params, estimator, model)
        self.case = case
        self.u_max = float(params.u_max)
        self.dt = 1.0 / rate_hz
        self.watchdog = watchdog
        self.mute_after = mute_after
        self.timing = timing
        self.ticks = 0
        self.frame_errors = 0
        self.wd_trips = 0
        self._loop: _Loop | None = None
        self.kept = False
        self._boot(warm=False)

    def _boot(self, *, warm: bool) -> None:
        self._reader = FrameReader()
        self._sensor: SensorFrame | None = None
        self._missed = 0
        self._tripped = False
        self._ratio = 0.0
        self.warm = warm and self.kept and self._loop is not None
        if not self.warm:
            self._loop = _Loop(*self._args)
        self.kept = True
        self._seq = 0
        self._out = bytearray(self._frame_bytes(HelloFrame(0, int(self.warm), LINK_VERSION, 0, self.case)))

    def _frame_bytes(self, frame: ActuatorFrame | HelloFrame) -> bytes:
        self._seq = (self._seq + 1) & 0xFFFF
        return encode(frame)

    def reset(self) -> None:
        """A power-on reset: warm if a snapshot is kept (not forgotten by a COMMAND since
        the last boot), else cold."""
        self._boot(warm=True)

    def receive(self, data: bytes) -> bytes:
        """Feed bytes from the host; returns what the device writes back."""
        for frame, _ in self._reader.feed(data):
            if isinstance(frame, SensorFrame):
                self._sensor = frame
            elif isinstance(frame, SensorTrajFrame):
                self._sensor = _explicit(frame)
            elif isinstance(frame, TickFrame):
                self._tick()
            elif isinstance(frame, CommandFrame):
                if frame.op == OP_FORGET_SNAPSHOT:
                    self.kept = False
                else:
                    self.frame_errors += 1
        out, self._out = bytes(self._out), bytearray()
        return out

    def _tick(self) -> None:
        self.ticks += 1
        lp = self._loop
        assert lp is not None
        status = 1 << Status.WARM if self.warm else 0
        ratio = 0.0
        if self._sensor is not None:
            status |= self._step(lp, self._sensor)
            ratio = self._ratio
            self._missed, self._tripped = 0, False
        else:
            status |= 1 << Status.STALE
            self._missed += 1
            if self.watchdog and self._missed > self.timing.hold:
                if not self._tripped:
                    self._tripped, self.wd_trips = True, self.wd_trips + 1
                    lp.held_duty = lp.duty
                k = min(self._missed - self.timing.hold, self.timing.ramp)
                scale = 1.0 - k / self.timing.ramp
                lp.duty = (int(lp.held_duty[0] * scale), int(lp.held_duty[1] * scale), int(lp.held_duty[2] * scale))
                status |= 1 << Status.HOLD | (1 << Status.RAMP if any(lp.duty) else 0)
        self._sensor = None
        lp.periods += 1
        errors = min(self.frame_errors + self._reader.errors, 0xFFFF)
        frame = ActuatorFrame(self._seq, lp.seq_echo, lp.duty, status, ratio, errors, min(self.wd_trips, 0xFFFF))
        if self.mute_after is None or self.ticks <= self.mute_after:
            self._out += self._frame_bytes(frame)

    def _step(self, lp: _Loop, s: SensorFrame) -> int:
        t = lp.periods * self.dt
        counts = [c & 0xFFFF_FFFF for c in s.enc]
        u = [d * self.u_max / DUTY_FULL for d in lp.duty]
        fix = (list(s.fix), 0.0) if s.fix is not None else None
        status = 0
        if lp.est_t is not None and lp.est_xi is not None and t - lp.est_t > lp.estimator.params.dt_max:
            # a gap longer than the estimator bridges: start it afresh at its last pose
            est0 = lp.estimator.params.replace(pose_0=lp.est_xi)
            lp.estimator = _omrctl.Estimator(est0, self._args[2])
        try:
            est = lp.estimator.update(t, counts, s.gyro, u=u, pose_fix=fix)
        except ValueError:
            self._ratio = 0.0
            return 1 << Status.EST_REJECT
        xi, xi_dot = est.xi, est.xi_dot
        lp.est_t, lp.est_xi = t, [float(v) for v in xi]
        try:
            out = lp.controller.step(t, xi, xi_dot, s.q_d, s.dq_d, s.ddq_d)
        except ValueError:
            self._ratio = 0.0
            return 1 << Status.CTL_REJECT
        lp.duty = (duty_of(out.u[0], self.u_max), duty_of(out.u[1], self.u_max), duty_of(out.u[2], self.u_max))
        lp.seq_echo = s.seq
        e, rho = out.e, out.rho
        self._ratio = max(abs(float(e[i])) / float(rho[i]) for i in range(3))
        if out.traction_limited:
            status |= 1 << Status.TRACTION_LIMITED
        return status


class LoopbackLink:
    """A :class:`~omrctl.studies.fil.link.Link` to a :class:`LoopbackDevice` in this process."""

    name = "loopback"

    def __init__(self, device: LoopbackDevice) -> None:
        self.device = device
        self._pending = bytearray(device.receive(b""))

    def write(self, data: bytes) -> None:
        self._pending += self.device.receive(data)

    def read(self, timeout: float) -> bytes:
        out, self._pending = bytes(self._pending), bytearray()
        return out

    def reset(self) -> None:
        self.device.reset()
        self._pending += self.device.receive(b"")

    def close(self) -> None:
        """Nothing to release."""


def _explicit(f: SensorTrajFrame) -> SensorFrame:
    """The SENSOR frame a SENSOR_TRAJ frame stands for, with the circle in f64 rounded to
    f32 (the firmware computes it in f32: equal within a few ulps, not bit for bit)."""
    q, dq, ddq = Circle()(f.k / 1000.0)
    return SensorFrame(f.seq, f.enc, f.gyro, f.fix, q, dq, ddq)
