"""The fault injector of the firmware-in-the-loop runs: each fault does what it says,
asserted on the bytes."""

from __future__ import annotations

import pytest

from omrctl.studies.fil.codec import FrameReader, SensorFrame, encode
from omrctl.studies.fil.faults import Fate, FaultPlan, Injector

RATE = 1000.0


def _frame(k: int) -> bytes:
    return encode(SensorFrame(k & 0xFFFF, (k, 2 * k, -k), 0.01 * k, None, (0.5, 0, 0), (0, 0.2, 0), (-0.08, 0, 0)))


def _run(plan: FaultPlan, n: int) -> list[tuple[bytes, bytes, Fate]]:
    inj = Injector(plan, RATE)
    out = []
    for k in range(n):
        raw = _frame(k)
        got, fate = inj.apply(k, raw)
        out.append((raw, got, fate))
    return out


def test_no_faults_sends_every_frame_unchanged() -> None:
    assert all(got == raw and fate is Fate.SENT for raw, got, fate in _run(FaultPlan(), 2000))


def test_one_percent_dropped_writes_nothing_for_about_one_percent() -> None:
    n = 20_000
    rows = _run(FaultPlan(drop=0.01, seed=3), n)
    dropped = [got for _, got, fate in rows if fate is Fate.DROPPED]
    assert all(got == b"" for got in dropped)
    assert all(got == raw for raw, got, fate in rows if fate is Fate.SENT)
    # binomial(20 000, 0.01): mean 200, sd 14; 5 sd either side
    assert 130 <= len(dropped) <= 270


def test_a_corrupted_frame_differs_in_exactly_one_byte_and_is_rejected() -> None:
    rows = _run(FaultPlan(corrupt=0.05, seed=5), 4000)
    hit = [(raw, got) for raw, got, fate in rows if fate is Fate.CORRUPTED]
    assert 120 <= len(hit) <= 280
    for raw, got in hit:
        assert len(got) == len(raw)
        diff = [i for i in range(len(raw)) if raw[i] != got[i]]
        assert len(diff) == 1 and diff[0] < len(raw) - 1  # never the delimiter
        reader = FrameReader()
        assert reader.feed(got) == [] and reader.errors >= 1


def test_a_stall_withholds_every_frame_of_its_window_only() -> None:
    rows = _run(FaultPlan(stalls=((1.0, 0.2),), drop=0.0), 3000)
    stalled = [k for k, (_, got, fate) in enumerate(rows) if fate is Fate.STALLED]
    assert stalled == list(range(1000, 1200))
    assert all(rows[k][1] == b"" for k in stalled)
    assert rows[999][2] is Fate.SENT and rows[1200][2] is Fate.SENT


def test_resets_are_planned_at_their_period() -> None:
    inj = Injector(FaultPlan(resets=((2.0, "warm"), (3.5, "cold"))), RATE)
    planned = {k: inj.reset_at(k) for k in range(5000) if inj.reset_at(k) is not None}
    assert planned == {2000: "warm", 3500: "cold"}


def test_the_seed_fixes_the_faults_and_another_seed_changes_them() -> None:
    plan = FaultPlan(drop=0.02, corrupt=0.02, seed=11)
    a = [got for _, got, _ in _run(plan, 3000)]
    assert a == [got for _, got, _ in _run(plan, 3000)]
    other = FaultPlan(drop=0.02, corrupt=0.02, seed=12)
    assert a != [got for _, got, _ in _run(other, 3000)]


def test_drops_do_not_shift_the_corruption_stream() -> None:
    """Both draws are made every period: turning drops on leaves the corrupted frames
    that were not dropped exactly as they were."""
    only = _run(FaultPlan(corrupt=0.05, seed=2), 3000)
    both = _run(FaultPlan(corrupt=0.05, drop=0.05, seed=2), 3000)
    for (_, g1, f1), (_, g2, f2) in zip(only, both, strict=True):
        if f2 is not Fate.DROPPED:
            assert (g1, f1) == (g2, f2)


def test_a_reset_before_the_first_period_is_refused() -> None:
    with pytest.raises(ValueError, match="resets: the first reset"):
        Injector(FaultPlan(resets=((1e-4, "cold"),)), RATE)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"drop": 1.5}, "drop"),
        ({"corrupt": -0.1}, "corrupt"),
        ({"stalls": ((1.0, 0.0),)}, "stalls"),
        ({"resets": ((1.0, "lukewarm"),)}, "resets"),
    ],
)
def test_a_bad_plan_is_refused_naming_the_field(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ValueError, match=field):
        FaultPlan(**kwargs)  # type: ignore[arg-type]
