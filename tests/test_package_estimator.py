"""omrctl.Estimator from Python: the parameter table, updates, errors leave the state
untouched, snapshot/restore, counter wraps."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import omrctl


def _drive(est: omrctl.Estimator, steps: int, offset: int = 0, rate: float = 4.0) -> omrctl.EstimatorOutput:
    """Wheels 0..2 turning at +rate, -rate, 0 rad/s, sampled at 1 kHz with 2048 counts/rev."""
    q = 2.0 * math.pi / 2048
    out = None
    for k in range(steps):
        t = k * 1e-3
        a = np.array([rate, -rate, 0.0]) * t
        counts = [(math.floor(x / q) + offset) % (1 << 32) for x in a]
        out = est.update(t, counts, 0.0)
    assert out is not None
    return out


def _drive_on(est: omrctl.Estimator, k0: int, k1: int, rate: float = 4.0) -> omrctl.EstimatorOutput:
    q = 2.0 * math.pi / 2048
    out = None
    for k in range(k0, k1):
        a = np.array([rate, -rate, 0.0]) * k * 1e-3
        out = est.update(k * 1e-3, [math.floor(x / q) % (1 << 32) for x in a], 0.0)
    assert out is not None
    return out


def test_params_follow_the_core_table() -> None:
    p = omrctl.EstimatorParams()
    names = [n for n, _, _ in omrctl.EstimatorParams.schema()]
    assert list(omrctl.EstimatorParams.FIELDS) == names
    assert set(p.to_dict()) == set(names)
    q = p.replace(counts_per_rev=4096.0, slip_detector=False)
    assert q.counts_per_rev == 4096.0 and not q.slip_detector and p.slip_detector
    assert omrctl.EstimatorParams.from_dict(q.to_dict()) == q
    assert pickle.loads(pickle.dumps(q)) == q
    with pytest.raises(omrctl.ParamError, match="gyro_noise"):
        omrctl.Estimator(p.replace(gyro_noise=-1.0))
    with pytest.raises(TypeError, match="no field `nope`"):
        p.replace(nope=1.0)
    names_out = [n for n, _, _ in omrctl.EstimatorOutput.schema()]
    assert {"xi", "xi_dot", "slip", "slipping", "gyro_bias", "fix_accepted", "fix_rejected"} <= set(names_out)


def test_constant_wheel_speeds_give_the_kinematic_velocity() -> None:
    est = omrctl.Estimator(omrctl.EstimatorParams(model_predictor=False))
    o = _drive(est, 2000)
    x0 = np.asarray(o.xi)
    o = _drive_on(est, 2000, 3000)
    model = omrctl.RobotModel.paper()
    # xi_dot = r H^-1(theta) omega at theta = 0 (7), omega = (4, -4, 0).
    s3 = math.sqrt(3.0)
    vx = model.r * (2.0 / 3.0) * (0.0 * 4 - (s3 / 2) * (-4.0) + (s3 / 2) * 0.0)
    # The quantised counts beat against the sample rate: the velocity ripples by a few
    # per cent around the truth, and the pose (its integral) is exact to a count.
    assert o.nu[0] == pytest.approx(vx, rel=0.1)
    assert (np.asarray(o.xi)[0] - x0[0]) / 1.0 == pytest.approx(vx, rel=2e-3)
    assert abs(o.nu[2]) < 5e-3
    assert o.slipping == (False, False, False)
    assert set(o.to_dict()) == {n for n, _, _ in omrctl.EstimatorOutput.schema()}


def test_counter_wraps_do_not_show() -> None:
    a = _drive(omrctl.Estimator(), 500)
    b = _drive(omrctl.Estimator(), 500, offset=(1 << 32) - 300)
    np.testing.assert_array_equal(a.xi, b.xi)
    np.testing.assert_array_equal(a.xi_dot, b.xi_dot)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"gyro_z": float("nan")}, "gyro_z"),
        ({"u": [0.0, float("inf"), 0.0]}, r"u\[1\]"),
        ({"pose_fix": ((0.0, 0.0, 0.0), -0.1)}, "pose_fix.age"),
        ({"pose_fix": (0.0, float("nan"), 0.0, 0.0)}, r"pose_fix.xi\[1\]"),
        ({"t": 0.0}, "must increase"),
        ({"counts": [0, 0]}, "3 entries"),
        ({"counts": [0, 1 << 30, 0]}, r"counts\[1\]"),
    ],
)
def test_a_rejected_update_names_the_field_and_changes_nothing(kwargs: dict[str, object], match: str) -> None:
    est = omrctl.Estimator()
    est.update(0.0, [0, 0, 0], 0.0)
    before = est.snapshot()
    args: dict[str, object] = {"t": 1e-3, "counts": [1, 1, 1], "gyro_z": 0.0}
    args.update(kwargs)
    with pytest.raises((omrctl.EstimatorError, TypeError), match=match):
        est.update(**args)  # type: ignore[arg-type]
    assert est.snapshot() == before
    assert est.snapshot().checksum == before.checksum


def test_counts_must_be_integers() -> None:
    est = omrctl.Estimator()
    with pytest.raises(TypeError, match=r"counts\[0\]"):
        est.update(0.0, [0.5, 0, 0], 0.0)
    with pytest.raises(TypeError, match=r"counts\[2\]"):
        est.update(0.0, [0, 0, True], 0.0)
    est.update(0.0, np.array([-1, 2, 3]), 0.0)  # numpy ints, negative wraps


def test_snapshot_restore_continues_bitwise() -> None:
    a = omrctl.Estimator()
    _drive(a, 300)
    snap = a.snapshot()
    b = omrctl.Estimator()
    b.restore(snap)
    assert b.snapshot() == snap and b.snapshot().checksum == snap.checksum
    for k in range(300, 400):
        ta = a.update(k * 1e-3, [k, -k, 0], 0.001, u=[1.0, 0.0, -1.0])
        tb = b.update(k * 1e-3, [k, -k, 0], 0.001, u=[1.0, 0.0, -1.0])
        assert ta.to_dict().keys() == tb.to_dict().keys()
        np.testing.assert_array_equal(ta.xi, tb.xi)
        np.testing.assert_array_equal(ta.xi_dot, tb.xi_dot)
    assert a.snapshot() == b.snapshot()
    a.reset()
    assert a.snapshot() != b.snapshot()


def test_a_consistent_fix_is_accepted_and_an_outlier_rejected() -> None:
    est = omrctl.Estimator()
    est.update(0.0, [0, 0, 0], 0.0)
    o = est.update(1e-3, [0, 0, 0], 0.0, pose_fix=((0.001, 0.0, 0.0), 0.0))
    # The filter's pose takes the correction at once; the output through the lag (E11).
    assert o.fix_accepted and not o.fix_rejected and o.xi[0] == 0.0
    moved = float(est.snapshot().xi[0])
    assert moved > 0.0
    for k in range(200):
        o = est.update(2e-3 + 0.01 * k, [0, 0, 0], 0.0)
    assert 0.9 * moved < o.xi[0] <= moved
    o = est.update(2e-3 + 0.01 * 200, [0, 0, 0], 0.0, pose_fix=(5.0, 0.0, 0.0, 0.0))
    assert o.fix_rejected and not o.fix_accepted and o.fix_distance > 16.27
    assert o.xi[0] < 0.01


def test_a_bank_matches_single_estimators_row_by_row() -> None:
    n = 3
    bank = omrctl.EstimatorBank(n)
    singles = [omrctl.Estimator() for _ in range(n)]
    q = 2.0 * math.pi / 2048
    for k in range(200):
        t = k * 1e-3
        counts = np.array([[math.floor((i + 1) * 3.0 * t / q), -math.floor(2.0 * t / q), i] for i in range(n)])
        gyro = np.array([0.01 * i for i in range(n)])
        fix = np.full((n, 4), np.nan)
        if k % 20 == 0:
            fix[1] = (0.0, 0.0, 0.0, 0.0)
        out = bank.update(t, counts, gyro, u=np.ones((n, 3)), pose_fix=fix)
        for i, e in enumerate(singles):
            o = e.update(
                t,
                counts[i].tolist(),
                float(gyro[i]),
                u=[1.0, 1.0, 1.0],
                pose_fix=(0.0, 0.0, 0.0, 0.0) if (i == 1 and k % 20 == 0) else None,
            )
            np.testing.assert_array_equal(out["xi"][i], o.xi)
            np.testing.assert_array_equal(out["xi_dot"][i], o.xi_dot)
            assert tuple(out["slipping"][i]) == o.slipping
            assert out["fix_accepted"][i] == o.fix_accepted
    assert not out["failed"].any() and out["errors"] == [None] * n
    assert bank.snapshot(2) == singles[2].snapshot()
    # A bad row fails alone and keeps its state; the others go on.
    before = bank.snapshot(0)
    gyro[0] = np.nan
    out = bank.update(0.2, counts, gyro)
    assert out["failed"].tolist() == [True, False, False]
    assert "gyro_z" in out["errors"][0] and np.isnan(out["xi"][0]).all()
    assert bank.snapshot(0) == before
    with pytest.raises(TypeError, match="integers"):
        bank.update(0.21, counts.astype(float), gyro)
