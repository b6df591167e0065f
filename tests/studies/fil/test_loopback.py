"""omrctl.studies.fil.loopback: the firmware stand-in, fed frames by hand: the duty's
quantisation, the HELLO of a cold and a warm boot, the watchdog's hold and ramp, and the
ablation switches (no watchdog, a device that goes mute)."""

from __future__ import annotations

import math
from typing import Any

import pytest

import omrctl
from omrctl.studies.fil.codec import (
    DUTY_FULL,
    LINK_VERSION,
    ActuatorFrame,
    CommandFrame,
    FrameReader,
    HelloFrame,
    SensorFrame,
    Status,
    TickFrame,
    encode,
)
from omrctl.studies.fil.driver import robot_model
from omrctl.studies.fil.loopback import LoopbackDevice, LoopbackLink, WatchdogTiming, duty_of
from omrctl.world.references import Circle


def _device(**kwargs: Any) -> LoopbackDevice:
    est = omrctl.EstimatorParams(pose_0=[0.1, 0.1, 0.1])
    return LoopbackDevice(omrctl.Params.paper(1), est, robot_model(), **kwargs)


def _frames(data: bytes) -> list[Any]:
    return [f for f, _ in FrameReader().feed(data)]


def _sensor(k: int) -> bytes:
    q, dq, ddq = Circle()(k / 1000.0)
    return encode(SensorFrame(k + 1, (0, 0, 0), 0.0, None, q, dq, ddq))


def test_the_duty_is_q15_rounded_toward_zero_and_clamped() -> None:
    assert duty_of(6.0, 12.0) == 16383 and duty_of(-6.0, 12.0) == -16383  # 16383.5 toward zero
    assert duty_of(24.0, 12.0) == DUTY_FULL and duty_of(-24.0, 12.0) == -DUTY_FULL
    assert duty_of(math.nan, 12.0) == 0
    assert (duty_of(math.inf, 12.0), duty_of(-math.inf, 12.0)) == (DUTY_FULL, -DUTY_FULL)


def test_a_boot_says_hello_cold_then_warm_unless_the_snapshot_was_forgotten() -> None:
    dev = _device(case=2)
    assert _frames(dev.receive(b"")) == [HelloFrame(0, 0, LINK_VERSION, 0, 2)]
    dev.reset()
    assert _frames(dev.receive(b""))[0].boot == 1 and dev.warm
    dev.receive(encode(CommandFrame(1)))
    dev.reset()
    assert _frames(dev.receive(b""))[0].boot == 0 and not dev.warm
    dev.receive(encode(CommandFrame(2, op=7)))  # an unknown operation counts as a frame error
    assert dev.frame_errors == 1


def test_each_tick_answers_one_actuator_frame_and_the_watchdog_ramps_the_duty_to_zero() -> None:
    """One SENSOR + TICK sets a duty; then TICKs without SENSOR: STALE, the duty held for
    ``hold`` periods, ramped down over ``ramp`` and zero from then on, one trip counted."""
    timing = WatchdogTiming(hold=3, ramp=4)
    for watchdog in (True, False):
        dev = _device(timing=timing, watchdog=watchdog)
        link = LoopbackLink(dev)
        link.read(0.0)  # the HELLO
        link.write(_sensor(0) + encode(TickFrame(0)))
        first = _frames(link.read(0.0))
        assert len(first) == 1 and isinstance(first[0], ActuatorFrame) and first[0].seq_echo == 1
        duty = first[0].duty
        assert any(duty) and not first[0].has(Status.STALE)
        acts = []
        for k in range(1, 10):
            link.write(encode(TickFrame(k)))
            acts += _frames(link.read(0.0))
        assert all(a.has(Status.STALE) for a in acts)
        if not watchdog:  # the ablation: the last duty stays on
            assert all(a.duty == duty for a in acts) and dev.wd_trips == 0
            continue
        assert [a.duty == duty for a in acts[:3]] == [True] * 3
        scales = [1 - k / 4 for k in (1, 2, 3, 4)]
        assert [a.duty for a in acts[3:7]] == [tuple(int(d * s) for d in duty) for s in scales]
        assert [a.duty for a in acts[6:]] == [(0, 0, 0)] * 3
        assert [a.has(Status.HOLD) for a in acts] == [False] * 3 + [True] * 6
        assert [a.has(Status.RAMP) for a in acts] == [False] * 3 + [True] * 3 + [False] * 3
        assert dev.wd_trips == 1 and acts[-1].wd_trips == 1


def test_a_mute_device_stops_answering_after_its_ticks() -> None:
    dev = _device(mute_after=2)
    dev.receive(b"")
    answers = [dev.receive(_sensor(k) + encode(TickFrame(k))) for k in range(4)]
    assert [len(_frames(a)) for a in answers] == [1, 1, 0, 0] and dev.ticks == 4


@pytest.mark.parametrize("case", [1, 2])
def test_the_link_passes_bytes_both_ways_and_a_reset_brings_the_hello(case: int) -> None:
    link = LoopbackLink(_device(case=case))
    assert _frames(link.read(0.0))[0].case == case
    assert link.read(0.0) == b""
    link.reset()
    hello = _frames(link.read(0.0))
    assert isinstance(hello[0], HelloFrame) and hello[0].boot == 1
    link.close()
