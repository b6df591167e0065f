"""The type policy of the bindings holds for the estimator too: every argument of
`Estimator.update` and `EstimatorBank` refuses what is not a real number (or an integer
counter), names the argument, and leaves the state unchanged."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import omrctl

GOOD: dict[str, Any] = {
    "t": 0.001,
    "counts": [1, 2, 3],
    "gyro_z": 0.0,
    "u": [0.0, 0.0, 0.0],
    "pose_fix": ((0.0, 0.0, 0.0), 0.02),
}
NOT_REAL = [True, np.bool_(False), "0.1", b"1", 1 + 2j, np.complex128(1.0), {0: 1.0}, object()]


def _warm() -> omrctl.Estimator:
    est = omrctl.Estimator()
    est.update(0.0, [0, 0, 0], 0.0)
    return est


@pytest.mark.parametrize("bad", NOT_REAL, ids=repr)
@pytest.mark.parametrize("field", ["t", "gyro_z"])
def test_scalars_refuse_what_is_not_real(field: str, bad: Any) -> None:
    est = _warm()
    before = est.snapshot()
    with pytest.raises(TypeError, match=f"`{field}`"):
        est.update(**{**GOOD, field: bad})
    assert est.snapshot() == before


@pytest.mark.parametrize("bad", [True, 1.5, "3", np.float64(2.0), None], ids=repr)
def test_counters_are_integers(bad: Any) -> None:
    est = _warm()
    before = est.snapshot()
    with pytest.raises(TypeError, match=r"counts\[1\]"):
        est.update(**{**GOOD, "counts": [1, bad, 3]})
    assert est.snapshot() == before


@pytest.mark.parametrize("bad", [[True, 0.0, 0.0], ["0", 0, 0], [1j, 0, 0]], ids=repr)
def test_vectors_refuse_non_reals(bad: Any) -> None:
    est = _warm()
    with pytest.raises(TypeError, match="`u"):
        est.update(**{**GOOD, "u": bad})
    with pytest.raises(TypeError, match="pose_fix"):
        est.update(**{**GOOD, "pose_fix": (bad, 0.02)})


def test_good_values_pass_and_counters_wrap() -> None:
    # The ablation of the refusals above: real numbers of every accepted kind go through.
    est = _warm()
    out = est.update(
        np.float32(0.001),
        np.array([2**32 + 1, -1, 3], dtype=np.int64),
        np.int16(0),
        u=(1, 2.0, 3),
        pose_fix=(0.0, 0.0, 0.0, 0.02),
    )
    assert np.all(np.isfinite(out.xi))


def test_the_bank_refuses_strings_complex_and_bools() -> None:
    bank = omrctl.EstimatorBank(2)
    counts = np.zeros((2, 3), dtype=np.int64)
    with pytest.raises(TypeError, match="gyro_z"):
        bank.update(0.0, counts, np.array(["0", "0"]))
    with pytest.raises(TypeError, match="gyro_z"):
        bank.update(0.0, counts, np.array([1j, 0]))
    with pytest.raises(TypeError, match="counts"):
        bank.update(0.0, counts.astype(bool), np.zeros(2))
    with pytest.raises(TypeError, match="`n`"):
        omrctl.EstimatorBank(True)
    with pytest.raises(ValueError, match="`n`"):
        omrctl.EstimatorBank(2**62)
    out = bank.update(0.0, counts, np.zeros(2))
    assert not out["failed"].any()
