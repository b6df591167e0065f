"""The estimator in the closed loop on MuJoCo (the recommended preset at 1 kHz, 2048
counts/rev, gyro sigma 0.005 rad/s bias 0.01 rad/s, pose fixes 50 Hz, 2 mm/2 mrad, 20 ms
old), through the raw sensor models, and each mechanism's ablation: both sides asserted."""

from __future__ import annotations

from functools import cache
from typing import Any

import pytest

pytest.importorskip("mujoco")

from omrctl.studies.estimation_study import run

SECONDS = 10.0
STALL = ("stall", 5.0, 6.0)


@cache
def _run(sensing: str, event: tuple[str, float, float] | None = None, **changes: Any) -> dict[str, Any]:
    return run(1, sensing, SECONDS, event=event, **changes)


def test_with_fixes_the_funnel_is_held_and_the_pose_tracks() -> None:
    r = _run("fixes")
    assert r["held"]
    assert max(abs(x) for x in r["pose_err_end"][:2]) < 0.005
    assert abs(r["bias_end"] - 0.01) < 0.002
    assert r["fixes"][0] > 0.9 * sum(r["fixes"])


def test_model_predictor_ablation() -> None:
    on, off = _run("fixes"), _run("fixes", model_predictor=False)
    assert on["held"] and max(on["tail_max_e"][:2]) < 0.01
    assert not off["held"] and max(off["tail_max_e"][:2]) > 10 * max(on["tail_max_e"][:2])


def test_gyro_ablation() -> None:
    on, off = _run("none"), _run("none", use_gyro=False)
    assert abs(on["pose_err_end"][2]) < 0.02
    assert abs(off["pose_err_end"][2]) > 5 * abs(on["pose_err_end"][2])


def test_a_stalled_wheel_is_flagged_within_20_ms() -> None:
    # On MuJoCo the braked wheel is flagged at once, but leaving it out does not keep the
    # velocity estimate (docs/estimator.md §7): the detector's ablation is asserted on
    # synthetic streams (crates/omrctl-core/tests/estimator.rs), not here.
    on = _run("fixes", STALL)
    assert on["flag_delay_ms"] is not None and on["flag_delay_ms"] <= 20.0
    assert on["flagged_share_before"] < 0.05


def test_latency_compensation_ablation() -> None:
    on, off = _run("fixes"), _run("fixes", latency_compensation=False)
    e_on = max(abs(x) for x in on["tail_max_e"][:2])
    e_off = max(abs(x) for x in off["tail_max_e"][:2])
    assert e_on < 0.004
    assert e_off > 1.5 * e_on


def test_output_lag_ablation() -> None:
    on, off = _run("fixes"), _run("fixes", output_tau=0.0)
    assert on["tail_chatter"] < 0.75 * off["tail_chatter"]
    assert max(on["tail_max_e"][:2]) < 0.75 * max(off["tail_max_e"][:2])


def test_the_traction_limit_keeps_the_dead_reckoning_inside_the_funnel() -> None:
    """Without pose fixes, the preset without a traction limit spins its wheels at the
    start and the dead reckoning drifts out of the funnel; with the floor's μ in the model
    the limit prevents the spin and the same estimator holds it (docs/estimator.md §7.7)."""
    on, off = _run("none", grip=True), _run("none")
    assert on["held"] and max(abs(x) for x in on["tail_max_e"][:2]) < 0.005
    assert not off["held"] and max(abs(x) for x in off["tail_max_e"][:2]) > 0.05
