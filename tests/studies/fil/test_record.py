"""omrctl.studies.fil.record: the replay tool's verdict, the run as a SimResult and the
report of metrics.json, on the stalled loopback run (tests/studies/fil/conftest.py)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco", minversion="4", reason="mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')")

from omrctl.loop.baselines import Funnel
from omrctl.studies.fil.driver import FilTrace
from omrctl.studies.fil.record import report, run_replay, to_result
from omrctl.studies.fil.verdict import judge
from tests.studies.fil.conftest import STALL


def test_the_replay_verdict_follows_the_tool_s_exit_status(tmp_path: Path, stalled: FilTrace) -> None:
    wire = tmp_path / "wire.bin"
    wire.write_bytes(b"")
    ok = run_replay([sys.executable, "-c", "print('3 frames identical')"], wire)
    bad = run_replay([sys.executable, "-c", "print('frame 2 differs'); raise SystemExit(1)"], wire)
    assert ok == (True, "3 frames identical") and bad == (False, "frame 2 differs")
    p = STALL.params()
    assert judge(stalled, p, periods=STALL.periods, replay=ok).passed
    assert not judge(stalled, p, periods=STALL.periods, replay=bad).passed


def test_a_replay_tool_that_cannot_run_fails_the_replay(tmp_path: Path) -> None:
    ok, line = run_replay(["/nonexistent/fil-replay"], tmp_path / "wire.bin")
    assert not ok and line.startswith("replay tool failed to run:")
    silent = run_replay([sys.executable, "-c", "raise SystemExit(4)"], tmp_path / "wire.bin")
    assert silent == (False, "exit status 4")


def test_the_run_as_a_simresult_has_the_true_state_and_the_funnel(stalled: FilTrace) -> None:
    res = to_result(stalled, STALL, "stalled")
    np.testing.assert_array_equal(res.xi, stalled.xi)
    np.testing.assert_array_equal(res.u, stalled.u)
    np.testing.assert_array_equal(res.e, stalled.xi - stalled.xi_d)
    np.testing.assert_array_equal(res.rho, Funnel.of(STALL.params()).rho(stalled.t))
    assert np.isnan(res.u_a).all() and np.isnan(res.det).all() and (res.switch == 0.0).all()  # not on the link
    assert res.label == "stalled" and res.rate_hz == STALL.rate_hz and res.meta == {"firmware_in_the_loop": "loopback"}
    assert res.metrics.funnel_held and res.n_samples == STALL.periods


def test_the_report_counts_the_frames_and_measures_the_stall(stalled: FilTrace) -> None:
    p = STALL.params()
    verdict = judge(stalled, p, periods=STALL.periods)
    doc = json.loads(json.dumps(report(stalled, STALL, verdict, to_result(stalled, STALL, "x")), allow_nan=False))
    assert (doc["command"], doc["link"], doc["case"], doc["periods"]) == ("omrctl fil", "loopback", 1, 1601)
    assert doc["sensor_frames"]["stalled"] == 200 and sum(doc["sensor_frames"].values()) == 1601
    assert doc["verdict"] == verdict.to_dict() and doc["funnel_held"] is verdict.funnel_held
    [stall] = doc["stalls"]
    assert stall["start_s"] == 0.8 and stall["length_ms"] == 200.0
    assert stall["zero_after_last_valid_ms"] == 50.0  # the watchdog's hold + ramp, 20 + 30 periods
    assert doc["resets"] == [] and doc["hellos"][0]["period"] == 0 and doc["firmware_impl"] == "Rust"
    assert 0.0 < doc["hold_share"] < 200 / 1601
