"""omrctl.studies.identify.study: the excitation played on MuJoCo with the engine's truth
recorded, the noisy logs read from it, and the study's error figures (the fits themselves
are tests/studies/identify/test_fit.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from omrctl.loop.log import SensorSpec
from omrctl.studies.identify import PlanSpec
from omrctl.studies.identify.fit import NAMES
from omrctl.studies.identify.study import _errors, _worst, differentiated_fit, excite, noisy_log
from omrctl.world.plant import PlantParams
from tests.identify_helpers import ROBOT, _log


def test_the_excitation_records_the_engine_at_every_control_instant_and_the_log_reads_it() -> None:
    pytest.importorskip("mujoco", minversion="4", reason="mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')")
    res, truth = excite(PlanSpec(duration=1.0, band=(1.0, 3.0), ramp_s=0.2))
    n = res.t.size
    assert n == 1001 and len(truth.angles) == len(truth.xi) == len(truth.xi_dot) == n
    np.testing.assert_array_equal(np.array(truth.xi), res.xi)  # the true state is passed on
    spec = SensorSpec(counts_per_rev=4096, counter_bits=0, gyro_bias=0.0, gyro_noise_density=0.0, fix_every=10,
                      fix_sigma=(0.0, 0.0, 0.0))  # fmt: skip
    log = noisy_log(res, truth, seed=0, sensors=spec)
    np.testing.assert_array_equal(log.u, res.u)
    q = 2.0 * math.pi / 4096
    np.testing.assert_array_equal(log.counts, np.floor(np.array(truth.angles) / q).astype(np.int64))
    np.testing.assert_array_equal(log.gyro, res.xi_dot[:, 2])  # no bias, no noise
    fixes = np.isfinite(log.pose[:, 0])
    assert np.flatnonzero(fixes).tolist() == list(range(0, n, 10))
    np.testing.assert_array_equal(log.pose[fixes], res.xi[fixes])
    again = noisy_log(res, truth, seed=0)
    np.testing.assert_array_equal(again.gyro, noisy_log(res, truth, seed=0).gyro)  # a seed is one log
    assert not np.array_equal(again.gyro, noisy_log(res, truth, seed=1).gyro)


def test_the_errors_are_per_cent_of_the_truth_and_the_worst_leaves_m_out() -> None:
    ref = PlantParams()
    values = {"m": 2.0 * ref.m, "J": 1.1 * ref.J, **{f"a{i + 1}": ref.a[i] for i in range(3)},
              **{f"b{i + 1}": 0.5 * ref.b[i] for i in range(3)}}  # fmt: skip
    errs = _errors(values, ref)
    assert errs["m"] == pytest.approx(100.0) and errs["J"] == pytest.approx(10.0)
    assert errs["a1"] == 0.0 and errs["b3"] == pytest.approx(-50.0)
    assert _worst(errs) == pytest.approx(50.0)  # the weighed mass is not a fitted figure


def test_the_differentiated_fit_returns_every_constant_and_the_given_mass(
    profile: tuple[np.ndarray, np.ndarray],
) -> None:
    log = _log(ROBOT, *profile, spec=SensorSpec(counts_per_rev=1 << 20, counter_bits=0, gyro_bias=0.0,
                                                 gyro_noise_density=0.0))  # fmt: skip
    d = differentiated_fit(log, ROBOT.r, ROBOT.l, ROBOT.m)
    assert list(d) == ["m", *NAMES] and d["m"] == ROBOT.m
    truth = {"J": ROBOT.J, **{f"a{i + 1}": ROBOT.a[i] for i in range(3)}}
    # with near-ideal encoders and gyro the ablation is close: the a_i and J within 5 % (measured 0.24-0.52 %)
    assert all(abs(d[k] / v - 1.0) < 0.05 for k, v in truth.items()), d
