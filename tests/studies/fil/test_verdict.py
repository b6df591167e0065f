"""The verdict of a firmware-in-the-loop run, each part with its ablation: the watchdog
(a loop without one fails the stall verdict), the wire checks, the funnel, the replay
and the recording of ``omrctl fil``."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import omrctl.world.mujoco  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

pytest.importorskip("mujoco", minversion="4", reason="mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')")

from omrctl.app.fil_cli import main
from omrctl.studies.fil.driver import FilConfig, FilTrace
from omrctl.studies.fil.faults import Fate, FaultPlan
from omrctl.studies.fil.verdict import Gap, gaps, judge
from tests.studies.fil.conftest import STALL, run


def test_gaps_find_the_first_all_zero_period() -> None:
    valid = np.ones(200, dtype=bool)
    valid[100:170] = False  # last valid frame at 99
    duty = np.full((200, 3), 100, dtype=np.int64)
    duty[149:170] = 0  # zero from 50 periods after it
    (g,) = gaps(valid, duty)
    assert g == Gap(100, 169, 149) and g.watchdog_ok()
    duty[149] = (0, 1, 0)  # one period late
    (late,) = gaps(valid, duty)
    assert late.zero_at == 150 and not late.watchdog_ok()
    duty[150:170] = 7  # never zero
    assert gaps(valid, duty)[0].zero_at is None and not gaps(valid, duty)[0].watchdog_ok()


def test_short_gaps_and_a_gap_before_the_first_frame_are_not_judged() -> None:
    valid = np.ones(300, dtype=bool)
    valid[:80] = False  # no frame yet: nothing to count from
    valid[150:170] = False  # 20 periods: the watchdog need not act
    duty = np.full((300, 3), 5, dtype=np.int64)
    (g,) = gaps(valid, duty)
    assert g.first == 150 and g.length == 20 and g.watchdog_ok()


def test_the_watchdog_zeroes_the_outputs_within_50_ms_of_a_stall(stalled: FilTrace) -> None:
    v = judge(stalled, STALL.params(), periods=STALL.periods)
    assert stalled.completed and v.watchdog_ok and v.gaps_checked == 1
    assert np.all(stalled.duty[849:1000] == 0) and np.any(stalled.duty[848] != 0)
    assert int(stalled.wd_trips[-1]) == 1
    assert np.any(stalled.duty[1000:] != 0)  # and the loop resumes after it


def test_ablation_a_loop_without_watchdog_fails_the_stall_verdict() -> None:
    trace = run(STALL, watchdog=False)
    v = judge(trace, STALL.params(), periods=STALL.periods)
    assert trace.completed and not v.watchdog_ok and not v.passed
    assert any("gap at periods 800..999" in n for n in v.notes)


def test_drops_and_corruption_are_survived_and_counted() -> None:
    cfg = FilConfig(duration=1.5, faults=FaultPlan(drop=0.01, corrupt=0.02, seed=4))
    trace = run(cfg)
    v = judge(trace, cfg.params(), periods=cfg.periods)
    assert v.passed and v.funnel_held
    corrupted = int(np.sum(trace.fate == int(Fate.CORRUPTED)))
    assert corrupted > 10 and int(trace.frame_errors[-1]) >= corrupted
    assert int(np.sum(trace.fate == int(Fate.DROPPED))) > 3


def test_the_wire_check_catches_an_out_of_range_duty_and_a_nan(stalled: FilTrace) -> None:
    p = STALL.params()
    assert judge(stalled, p, periods=STALL.periods).wire_ok
    duty = stalled.duty.copy()
    duty[500, 1] = -32768
    assert not judge(replace(stalled, duty=duty), p, periods=STALL.periods).wire_ok
    ratio = stalled.xi_ratio.copy()
    ratio[400] = np.nan
    assert not judge(replace(stalled, xi_ratio=ratio), p, periods=STALL.periods).wire_ok


def test_the_funnel_verdict_reads_the_true_pose(stalled: FilTrace) -> None:
    p = STALL.params()
    assert judge(stalled, p, periods=STALL.periods).max_ratio < 1.0
    xi = stalled.xi.copy()
    xi[1200, 0] += 0.5  # 0.5 m off at t = 1.2 s, beyond any rho
    v = judge(replace(stalled, xi=xi), p, periods=STALL.periods)
    assert not v.funnel_held and v.max_ratio > 1.0


def test_omrctl_fil_records_like_simulate(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("OMRCTL_FIL_REPLAY", raising=False)  # the loopback is not the firmware
    out = tmp_path / "run"
    argv = ["--target", "loopback", "--duration", "0.6", "--stall", "0.3:0.1", "--out", str(out), "--no-progress"]
    assert main(argv) == 0
    names = {p.name for p in out.iterdir()}
    assert {"metrics.json", "result.npz", "errors.png", "control.png", "trajectory.png", "link.png"} <= names
    assert {"run.gif", "wire.bin"} <= names
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["verdict"]["passed"] and doc["verdict"]["watchdog_gaps_checked"] == 1
    assert doc["sensor_frames"]["stalled"] == 100 and doc["periods"] == 601
    assert doc["stalls"][0]["zero_after_last_valid_ms"] == 50.0


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["--reset", "1.0:hot"], "--reset: the kind must be warm or cold"),
        (["--stall", "soon"], "--stall: expected START[:LENGTH]"),
        (["--target", "device", "--device-bin", ""], "--target device needs --device-bin"),
        (["--target", "qemu", "--firmware", ""], "--target qemu needs --firmware"),
        (["--target", "loopback", "--drop", "2"], "drop must lie in [0, 1]"),
        (["--target", "loopback", "--duration", "-1"], "duration must be positive"),
    ],
)
def test_bad_options_are_refused_with_a_clear_message(
    argv: list[str], says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    try:
        status = main([*argv, "--out", str(tmp_path)])
    except SystemExit as exc:  # argparse's own refusals
        status = int(exc.code or 0)
    assert status == 2
    assert says in capsys.readouterr().err
