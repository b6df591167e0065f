"""The lockstep driver on MuJoCo against the Python model of the firmware's loop (the
loopback): one SENSOR + 0x00 + TICK per period, one ACTUATOR back, the duties applied as
volts, the wire log, resets, and a verdict (never a hang) when the firmware goes quiet."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

import omrctl.world.mujoco

pytest.importorskip("mujoco", minversion="4", reason="mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')")

import omrctl
from omrctl.studies.fil.codec import (
    DUTY_FULL,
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
from omrctl.studies.fil.driver import FilConfig, FilTrace, robot_model, run_lockstep
from omrctl.studies.fil.faults import FaultPlan
from omrctl.studies.fil.loopback import LoopbackDevice, LoopbackLink
from omrctl.studies.fil.verdict import judge
from omrctl.studies.fil.wire import Record, WireLog, read_wire


def loopback(config: FilConfig, **kwargs: object) -> LoopbackLink:
    est = omrctl.EstimatorParams(pose_0=list(config.xi0), counts_per_rev=config.counts_per_rev)
    return LoopbackLink(LoopbackDevice(config.params(), est, robot_model(), **kwargs))  # type: ignore[arg-type]


def run(config: FilConfig, wire: Path | None = None, **kwargs: object) -> FilTrace:
    log = WireLog(wire) if wire is not None else None
    try:
        return run_lockstep(loopback(config, **kwargs), config, wire=log, progress=False)
    finally:
        if log is not None:
            log.close()


def test_a_clean_run_holds_the_funnel_one_frame_each_way_per_period(tmp_path: Path) -> None:
    cfg = FilConfig(case=1, duration=1.5)
    trace = run(cfg, tmp_path / "wire.bin")
    assert trace.completed and trace.t.size == cfg.periods == 1501
    v = judge(trace, cfg.params(), periods=cfg.periods)
    assert v.passed and v.funnel_held and v.max_ratio < 1.0
    # the voltages applied are the duties' Q15 fractions of u_max
    u_max = float(cfg.params().u_max)
    assert np.array_equal(trace.u, trace.duty * u_max / DUTY_FULL)
    assert np.abs(trace.duty).max() > 1000  # the loop did drive the robot
    assert np.array_equal(trace.seq_echo, np.arange(cfg.periods) & 0xFFFF)
    records = read_wire(tmp_path / "wire.bin")
    out = [data for kind, data in records if kind is Record.TO_FIRMWARE]
    assert len(out) == cfg.periods
    for k in (0, 700, 1500):
        frames = [f for f, _ in FrameReader().feed(out[k])]
        assert isinstance(frames[0], SensorTrajFrame) and frames[0].seq == frames[0].k == k
        assert frames[1] == TickFrame(k)
        assert out[k].endswith(b"\x00\x00" + encode(TickFrame(k)))
    back = b"".join(data for kind, data in records if kind is Record.FROM_FIRMWARE)
    got = [f for f, _ in FrameReader().feed(back)]
    assert isinstance(got[0], HelloFrame) and got[0].boot == 0
    assert [type(f) for f in got[1:]] == [ActuatorFrame] * cfg.periods


def test_the_reference_of_each_period_is_the_circle_at_its_time(tmp_path: Path) -> None:
    """Explicit (SENSOR) when asked for or for any other reference; the default circle as
    the trajectory choice with its period (SENSOR_TRAJ), the loopback then steps on it."""
    cfg = FilConfig(duration=0.2, onboard_reference=False)
    run(cfg, tmp_path / "w.bin")
    out = [d for kind, d in read_wire(tmp_path / "w.bin") if kind is Record.TO_FIRMWARE]
    frame = FrameReader().feed(out[150])[0][0]
    assert isinstance(frame, SensorFrame)
    want = omrctl.Circle()(0.15)
    assert np.allclose(frame.q_d, want[0], atol=1e-7) and np.allclose(frame.ddq_d, want[2], atol=1e-7)
    assert frame.fix is None  # 50 Hz fixes: none at period 150
    assert FrameReader().feed(out[160])[0][0].fix is not None  # type: ignore[union-attr]
    log = WireLog(tmp_path / "o.bin")
    run_lockstep(loopback(cfg), cfg, wire=log, reference=omrctl.Circle(radius=0.4), progress=False)
    log.close()
    other = [d for kind, d in read_wire(tmp_path / "o.bin") if kind is Record.TO_FIRMWARE]
    assert isinstance(FrameReader().feed(other[150])[0][0], SensorFrame)
    on_board = FilConfig(duration=0.2)
    trace = run(on_board, tmp_path / "b.bin")
    out = [d for kind, d in read_wire(tmp_path / "b.bin") if kind is Record.TO_FIRMWARE]
    frame = FrameReader().feed(out[150])[0][0]
    assert isinstance(frame, SensorTrajFrame) and (frame.traj, frame.k) == (TRAJ_CIRCLE, 150)
    assert (
        len(FrameReader().feed(out[150])[0][1]) == len(FrameReader().feed(other[150])[0][1]) - 31 - 12
    )  # no fix at 150
    assert trace.completed and np.abs(trace.duty).max() > 0


def test_a_silent_firmware_gives_a_verdict_not_a_hang() -> None:
    cfg = FilConfig(duration=1.0, timeout=0.05)
    t0 = time.perf_counter()
    trace = run(cfg, mute_after=300)
    assert time.perf_counter() - t0 < 30.0
    assert not trace.completed and trace.t.size == 300
    assert trace.error is not None and "period 300" in trace.error
    v = judge(trace, cfg.params(), periods=cfg.periods)
    assert not v.alive and not v.passed


@pytest.mark.parametrize(("kind", "boot"), [("warm", 1), ("cold", 0)])
def test_a_reset_mid_run_is_logged_and_answered_by_a_hello(tmp_path: Path, kind: str, boot: int) -> None:
    cfg = FilConfig(duration=1.0, faults=FaultPlan(resets=((0.5, kind),)))  # type: ignore[arg-type]
    trace = run(cfg, tmp_path / "wire.bin")
    assert trace.completed and trace.resets == [(500, kind)]
    assert [(k, h.boot) for k, h in trace.hellos] == [(0, 0), (500, boot)]
    records = read_wire(tmp_path / "wire.bin")
    at = [i for i, (r, _) in enumerate(records) if r is Record.RESET]
    assert len(at) == 1 and records[at[0]][1] == b"\x00"
    # the reset comes after the ACTUATOR answering the last TICK; a cold one after a
    # COMMAND + TICK without SENSOR, whose answer (a period without step) is not applied
    assert [r for r, _ in records[at[0] - 2 : at[0]]] == [Record.TO_FIRMWARE, Record.FROM_FIRMWARE]
    command = encode(CommandFrame(500, 1)) + encode(TickFrame(500))
    assert (records[at[0] - 2][1] == command) == (kind == "cold")
    assert sum(d == command for r, d in records if r is Record.TO_FIRMWARE) == (kind == "cold")
    assert len([r for r, _ in records if r is Record.TO_FIRMWARE]) == cfg.periods + (kind == "cold")
    warm = trace.status[500:] >> 5 & 1
    assert bool(warm.all()) == (kind == "warm") and not (trace.status[:500] >> 5 & 1).any()


def test_a_firmware_running_another_case_is_refused() -> None:
    cfg = FilConfig(case=1, duration=0.1)
    trace = run(cfg, case=2)
    assert not trace.completed and trace.t.size == 0
    assert trace.error is not None and "runs Case 2" in trace.error
    assert run(cfg, case=1).completed
