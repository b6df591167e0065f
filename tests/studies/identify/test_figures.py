"""omrctl.studies.identify.figures: the identified model's open-loop prediction against the
log, its fit percentage and the figure of ``omrctl identify fit --figure``."""

from __future__ import annotations

import struct
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from omrctl.loop.log.signals import signals_of
from omrctl.studies.identify.figures import fit_percent, plot_fit, predict
from tests.identify_helpers import ROBOT, _log


def test_the_fit_percentage_is_one_minus_the_relative_residual_per_column() -> None:
    y = np.array([[0.0, 1.0], [2.0, 3.0], [4.0, np.nan], [6.0, 7.0]])
    np.testing.assert_allclose(fit_percent(y, y.copy()), [100.0, 100.0])
    mean_only = np.tile(np.nanmean(y[[0, 1, 3]], axis=0), (4, 1))
    np.testing.assert_allclose(fit_percent(y, mean_only), [0.0, 0.0], atol=1e-12)  # the mean scores 0 %
    half = y + 0.5 * (y - y[[0, 1, 3]].mean(axis=0))  # residual half the spread: 50 %
    np.testing.assert_allclose(fit_percent(y, half), [50.0, 50.0])


def test_the_true_robot_predicts_the_log_and_a_wrong_one_does_not(
    profile: tuple[np.ndarray, np.ndarray], tmp_path: Path
) -> None:
    t, u = profile
    k = t <= 4.0
    log = _log(ROBOT, t[k], u[k])
    sig = signals_of(log, ROBOT.r, ROBOT.l)
    omega, rate = predict(log, sig, ROBOT)
    assert np.isnan(omega[: sig.half]).all() and np.isfinite(omega[sig.half :]).all()
    good = fit_percent(sig.omega, omega)
    wrong = fit_percent(sig.omega, predict(log, sig, replace(ROBOT, a=tuple(2.0 * a for a in ROBOT.a)))[0])
    assert np.all(good > 95.0) and np.all(wrong < good - 20.0), (good, wrong)
    assert np.nanmax(np.abs(rate - sig.xi_dot[:, 2])) < 0.1 * np.nanmax(np.abs(sig.xi_dot[:, 2]))
    pytest.importorskip("matplotlib")
    png = plot_fit(log, sig, ROBOT, tmp_path / "fit.png", dpi=20)
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and struct.unpack(">II", data[16:24]) == (150, 160)  # 7.5 x 8 in
