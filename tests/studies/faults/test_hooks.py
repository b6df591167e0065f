"""omrctl.studies.faults.hooks: the faults as closed-loop hooks, each run shortened (the full
runs and their traces are in docs/RELIABILITY.md, "Faults")."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

import omrctl
from omrctl.studies import faults

U_MAX = 12.0


def test_a_warm_restart_from_a_pickled_snapshot_is_bitwise_identical() -> None:
    nominal = faults.run(None, duration=2.5)
    warm = faults.run(faults.Restart(t_f=1.2), duration=2.5)
    assert warm.completed and nominal.completed
    assert faults.identical(warm, nominal)


def test_a_cold_restart_reopens_the_funnel_and_still_tracks() -> None:
    nominal = faults.run(None, duration=4.0)
    cold = faults.run(faults.cold_restart(t_f=2.0), duration=4.0)
    assert not faults.identical(cold, nominal)
    k = round(2.0 * 1000)
    np.testing.assert_array_equal(cold.rho[k], [0.5, 0.5, 0.5])  # ρ_0 again at t_f
    assert nominal.rho[k, 0] < 0.5
    assert (cold.ratio < 1.0).all() and np.abs(cold.u).max() <= U_MAX


def test_tracking_recovers_from_a_wheel_that_stops_for_half_a_second() -> None:
    nominal = faults.run(None, duration=11.0)
    tr = faults.run(faults.WheelStops(t_f=4.0), duration=11.0)
    s = faults.summarise(tr, nominal, U_MAX, tail=3.0)
    assert s["finite"] and s["u_ok"]
    m = (tr.t >= 4.0) & (tr.t < 4.5)
    assert (tr.u_plant[m, 0] == 0.0).all() and (tr.u[m, 0] != 0.0).any()
    assert s["time_outside"] == 0.0  # the funnel holds through the fault
    w = (tr.t >= 4.0) & (tr.t < 5.0)
    disturbed = np.abs(tr.e[w]).max()
    assert disturbed > 2.0 * np.abs(nominal.e[w]).max()  # the fault did disturb tracking
    assert s["tail_e"] <= 1.5 * s["nominal_tail_e"]


def test_the_recovery_guard_brings_a_push_out_of_the_funnel_back() -> None:
    """200 N for 0.2 s leaves the funnel. With the recovery guard (D8 of
    docs/derivation.md) the error re-enters it within 3 s and is back to the nominal
    tail error 6 s after the push (measured: 1.69 s and 1.0x); without it the robot stays
    outside (measured: 7.9 s outside, tail 0.13 m)."""
    nominal = faults.run(None, duration=16.0)
    tr = faults.run(faults.Push(t_f=8.0), duration=16.0)
    s = faults.summarise(tr, nominal, U_MAX, tail=2.0)
    assert s["time_outside"] > 0.0 and s["peak_ratio"] > 1.0  # it did leave the funnel
    assert s["finite"] and s["u_ok"]
    assert s["reenter"] < 3.0
    assert (tr.ratio[tr.t >= 8.0 + s["reenter"]] < 1.0).all()  # inside for good
    assert faults.recovered(tr, s, tail=2.0)

    off = faults.run(faults.Push(t_f=8.0), duration=16.0, params=omrctl.Params.paper(1).replace(recovery=False))
    s_off = faults.summarise(off, nominal, U_MAX, tail=2.0)
    assert not faults.recovered(off, s_off, tail=2.0)
    assert s_off["tail_e"] > 10.0 * s["tail_e"]


# The faults a robot meets in service (omrctl.studies.faults.service_faults), shortened: the
# fault at T_F = 4 s (ρ ≈ 0.11 in the paper preset, 0.13 in the recommended one) and the
# run 8 s long. The margins are stated with each test, against the values these runs gave
# (docs/RELIABILITY.md, "Faults", has the 30 s runs).

T_F = 4.0
DURATION = 8.0
PRESETS = faults.PRESETS  # the study's presets, Case 1 (omrctl.core.presets)


@functools.cache
def _nominal(preset: str) -> faults.Trace:
    return faults.run(None, duration=DURATION, params=PRESETS[preset]())


def _run(fault: faults.Fault, preset: str) -> tuple[faults.Trace, dict[str, object]]:
    tr = faults.run(fault, duration=DURATION, params=PRESETS[preset]())
    s = faults.summarise(tr, _nominal(preset), U_MAX, tail=2.0)
    assert s["finite"] and s["u_ok"]
    return tr, s


def _by_name(name: str) -> faults.Fault:
    return next(f for f in faults.service_faults(T_F) if f.name == name)


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize(("name", "missed"), [("late_10x_burst", 45), ("late_100x_burst", 495)])
def test_missed_deadlines_within_dt_max_hold_the_funnel(preset: str, name: str, missed: int) -> None:
    """5 samples in a row 10 (100) periods late: the plant runs on with the held voltage,
    the longer intervals are accepted, and the funnel holds. Measured peak |e|/ρ: 0.029
    and 0.13 (paper), 1e-4 and 0.053 (recommended); asserted < 0.5, half-way to the wall."""
    tr, s = _run(_by_name(name), preset)
    assert tr.missed == missed and tr.errors == []
    assert s["time_outside"] == 0.0 and s["peak_ratio"] < 0.5


@pytest.mark.parametrize("preset", PRESETS)
def test_a_sample_beyond_dt_max_is_rejected_the_voltage_held_and_the_funnel_holds(preset: str) -> None:
    """One sample 1.5 s late (dt_max = 1 s): a clear error, the state untouched, the
    previous voltage held for that sample (the firmware's policy), the next sample accepted.
    Measured peak |e|/ρ 0.22 (paper), 0.21 (recommended); asserted < 0.5."""
    tr, s = _run(_by_name("stall_over_dt_max"), preset)
    k = round((T_F + 1.499) * 1000)  # the late sample
    assert [round(t * 1000) for t, _ in tr.errors] == [k]
    assert "dt_max" in tr.errors[0][1] and "state unchanged" in tr.errors[0][1]
    assert tr.intact
    np.testing.assert_array_equal(tr.u[k], tr.u[k - 1])  # held over the stall and the rejected sample
    assert np.isfinite(tr.rho[k + 1]).all() and not np.array_equal(tr.u[k + 1], tr.u[k])  # stepped again
    assert s["time_outside"] == 0.0 and s["peak_ratio"] < 0.5


@pytest.mark.parametrize("preset", PRESETS)
def test_a_50_ms_sensor_dropout_keeps_the_funnel(preset: str) -> None:
    """Measured peak |e|/ρ 0.029 (paper), 0.073 (recommended); asserted < 0.5."""
    _, s = _run(_by_name("dropout"), preset)
    assert s["time_outside"] == 0.0 and s["peak_ratio"] < 0.5


def test_a_one_sample_encoder_glitch_of_1_m() -> None:
    """The recommended preset holds the funnel (measured peak |e|/ρ 0.0031, asserted
    < 0.1). The paper preset only stays finite and within u_max (checked in _run): the
    glitch step moves ŝ by O(10³), the composite adaptation follows it, and whether the
    error then touches the wall depends on when the glitch comes (docs/RELIABILITY.md,
    "Faults"), so no funnel verdict is asserted for it."""
    _, s = _run(_by_name("glitch"), "recommended")
    assert s["time_outside"] == 0.0 and s["peak_ratio"] < 0.1
    _run(_by_name("glitch"), "paper")


def test_a_one_sample_encoder_glitch_of_1_m_with_the_traction_limit() -> None:
    """With the floor's grip in the model the glitch step is traction-limited, and so is
    the held voltage at the next sample. That sample must not adapt on its prediction
    error, because the glitch step (the recovery's sliding-mode term alone) left ŝ at its
    own surface (docs/derivation.md §10). Measured peak |e|/ρ 0.0017, asserted < 0.1;
    adapting there instead left the funnel (peak 1.63)."""
    params = omrctl.Params.recommended(1, omrctl.RobotModel.paper().replace(mu=1.0))
    tr = faults.run(_by_name("glitch"), duration=DURATION, params=params)
    s = faults.summarise(tr, faults.run(None, duration=DURATION, params=params), U_MAX, tail=2.0)
    assert s["finite"] and s["u_ok"]
    assert s["time_outside"] == 0.0 and s["peak_ratio"] < 0.1


@pytest.mark.parametrize("preset", [*PRESETS, "recommended, f_max inf"])
def test_a_brown_out_during_a_push_leaves_the_funnel_and_recovers(preset: str) -> None:
    """±6 V for 2 s with a 100 N × 0.2 s push in it (12 V keeps that push inside the
    funnel). Measured: back inside 1.01 s (paper) and 0.90 s (the recommended preset
    without its traction limit) after t_f; asserted within 1.5 s and inside for the last
    2 s. With the limit the recommended preset pushes back with at most 0.8 × the grip per
    wheel (26 N against the 100 N push): measured back inside after 2.14 s; asserted
    within 3 s and inside for the last 1 s."""
    if preset == "recommended, f_max inf":
        params = omrctl.Params.recommended(1).replace(f_max=math.inf)
        tr = faults.run(_by_name("brownout_push"), duration=DURATION, params=params)
        s = faults.summarise(tr, faults.run(None, duration=DURATION, params=params), U_MAX, tail=2.0)
    else:
        tr, s = _run(_by_name("brownout_push"), preset)
    w = (tr.t >= T_F) & (tr.t < T_F + 2.0)
    assert np.abs(tr.u_plant[w]).max() <= 6.0 and np.abs(tr.u[w]).max() > 6.0
    # With the limit: back inside before the run ends, and inside for its last second.
    limit, last = (1.5, 2.0) if preset != "recommended" else (DURATION - T_F - 1.0, 1.0)
    assert s["peak_ratio"] > 1.0 and 0.0 < s["reenter"] < limit  # type: ignore[operator]
    assert (tr.ratio[tr.t >= DURATION - last] < 1.0).all()


def test_a_stalled_wheel_has_zero_speed_and_the_funnel_holds() -> None:
    """The stop holds omega_1 = 0 before every sample of the window. Measured peak
    |e|/ρ 0.32 (paper) with the fault at 4 s; asserted < 0.6."""
    stall = faults.StalledWheel(t_f=0.01, length=0.02)
    speeds: list[float] = []

    def probe(k: int, t: float, loop: object) -> None:
        stall.on_step(k, t, loop)  # type: ignore[arg-type]
        if stall.active(t):
            speeds.append(loop.plant.wheel_speeds()[0])  # type: ignore[attr-defined]

    from omrctl.loop import run
    from omrctl.world.plant import Plant
    from omrctl.world.references import Circle

    run(omrctl.Controller(omrctl.Params.paper(1)), Plant(), Circle(), rate_hz=1000, duration=0.05,
        xi0=faults.XI0, on_step=probe)  # fmt: skip
    assert len(speeds) == 20 and max(abs(w) for w in speeds) < 1e-12
    _, s = _run(_by_name("stall"), "paper")
    assert s["time_outside"] == 0.0 and s["peak_ratio"] < 0.6


@pytest.mark.parametrize("preset", PRESETS)
def test_a_reboot_from_a_1_s_old_snapshot(preset: str) -> None:
    """The restored t_prev is 1 s old, so the first step is rejected (interval 1.001 s >
    dt_max) with the old voltage held; the next is measured from the rejected sample. The
    funnel clock then runs 1.001 s behind the uninterrupted run's (ρ is that much wider),
    and the funnel holds."""
    tr, s = _run(_by_name("reboot"), preset)
    nominal = _nominal(preset)
    kf = round(T_F * 1000)
    assert [round(t * 1000) for t, _ in tr.errors] == [kf] and tr.intact
    # Held for that sample: the restored controller's last_u, the voltage of 1.001 s earlier.
    np.testing.assert_array_equal(tr.u[kf], tr.u[kf - 1001])
    assert not np.array_equal(tr.u[kf], tr.u[kf - 1])
    np.testing.assert_allclose(tr.rho[kf + 1 :], nominal.rho[kf - 1000 : -1001], rtol=1e-12)
    assert s["time_outside"] == 0.0


def test_a_corrupted_snapshot_is_rejected_and_the_controller_starts_cold() -> None:
    tr, s = _run(_by_name("reboot_corrupt"), "paper")
    assert isinstance(tr.fault, faults.Reboot) and tr.fault.rejected is not None
    assert "`checksum`" in tr.fault.rejected and "not restored" in tr.fault.rejected
    kf = round(T_F * 1000)
    np.testing.assert_array_equal(tr.rho[kf], omrctl.Params.paper(1).rho_0)  # a cold start
    assert s["time_outside"] == 0.0


FLOAT_FIELDS = ("theta_a_hat", "theta_b_hat", "s_hat", "u_prev", "q_u_a_prev", "elapsed")
"""The core state's float fields, which the checksum covers, as it covers `t_prev`, the
Python clock's reference (float64 whatever the dtype)."""


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_every_single_bit_flip_of_a_snapshot_is_rejected(dtype: str) -> None:
    """Every bit of every float field of the core state (163 floats: 10,432 flips in
    float64, 5,216 in float32), of `t_prev`, of `steps` and of `checksum`:
    ``Snapshot.from_dict`` raises ValueError naming `checksum`."""
    ctrl = omrctl.Controller(omrctl.Params.paper(1), dtype=dtype)  # type: ignore[arg-type]
    z = [0.0, 0.0, 0.0]
    for k in range(50):
        ctrl.step(k * 1e-3, [0.1, 0.1, 0.1], z, [0.5, 0.0, 0.0], [0.0, 0.2, 0.0], z)
    d = ctrl.snapshot().to_dict()
    assert omrctl.Snapshot.from_dict(d, dtype=dtype) == ctrl.snapshot()  # the unflipped one is fine
    flips = 0
    for key in FLOAT_FIELDS:
        a = np.asarray(d[key])
        assert a.dtype == np.dtype(dtype)
        for i in range(a.size):
            for b in range(8 * a.itemsize):
                with pytest.raises(ValueError, match="`checksum`"):
                    omrctl.Snapshot.from_dict(faults.flip_bit(d, key, i, b), dtype=dtype)
                flips += 1
    assert flips == (10_432 if dtype == "float64" else 5_216)
    for b in range(64):  # a flipped clock reference would block or skew every later step
        with pytest.raises(ValueError, match="`checksum`"):
            omrctl.Snapshot.from_dict(faults.flip_bit(d, "t_prev", 0, b), dtype=dtype)
    for key, width in (("steps", 64), ("checksum", 32)):
        for b in range(width):
            bad = dict(d)
            bad[key] = d[key] ^ (1 << b)
            with pytest.raises(ValueError, match="`checksum`"):
                omrctl.Snapshot.from_dict(bad, dtype=dtype)
