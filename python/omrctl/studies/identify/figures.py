"""Measured against predicted: the identified model run open loop on the log's voltages.

:func:`predict` integrates plant (11) without h, with the identified constants, under
the log's voltages (zero-order hold), from the measured heading and velocity at the
first sample that has a speed; :func:`fit_percent` is the usual
``100 (1 - |y - y_hat| / |y - mean(y)|)`` per wheel speed; :func:`plot_fit` draws the
wheel speeds and the yaw rate, measured and predicted.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...core._typing import FloatArray
from ...loop.log import Log
from ...loop.log.signals import Signals
from ...world.plant import Plant, PlantParams

__all__ = ["fit_percent", "plot_fit", "predict"]


def predict(log: Log, sig: Signals, robot: PlantParams) -> tuple[FloatArray, FloatArray]:
    """Predicted wheel speeds (n, 3) and yaw rate (n,) (NaN before the start sample)."""
    k0 = sig.half
    plant = Plant(robot, h=None, xi0=(0.0, 0.0, float(sig.theta[k0])), xi_dot0=tuple(sig.xi_dot[k0].tolist()))
    omega = np.full((log.n, 3), np.nan)
    rate = np.full(log.n, np.nan)
    for k in range(k0, log.n):
        omega[k] = plant.wheel_speeds()
        rate[k] = plant.xi_dot[2]
        if k + 1 < log.n:
            plant.advance(log.u[k].tolist(), float(log.t[k + 1] - log.t[k]))
    return omega, rate


def fit_percent(measured: FloatArray, predicted: FloatArray) -> FloatArray:
    """``100 (1 - |y - y_hat| / |y - mean(y)|)`` per column over the samples where both exist."""
    ok = np.isfinite(measured).all(axis=1) & np.isfinite(predicted).all(axis=1)
    y, yh = measured[ok], predicted[ok]
    out: FloatArray = 100.0 * (1.0 - np.linalg.norm(y - yh, axis=0) / np.linalg.norm(y - y.mean(axis=0), axis=0))
    return out


def plot_fit(log: Log, sig: Signals, robot: PlantParams, path: str | Path, *, dpi: int = 110, title: str = "") -> Path:
    """The figure of the module docstring."""
    from ...view._plotting import new_figure, save_figure

    omega, rate = predict(log, sig, robot)
    pct = fit_percent(sig.omega, omega)
    fig = new_figure(7.5, 8.0, what="omrctl identify fit --figure")
    axes = fig.subplots(4, 1, sharex=True)
    for i in range(3):
        ax = axes[i]
        ax.plot(log.t, sig.omega[:, i], lw=0.8, label="measured (encoders)")
        ax.plot(log.t, omega[:, i], "--", lw=1.0, label=f"predicted (fit {pct[i]:.1f} %)")
        ax.set_ylabel(rf"$\omega_{i + 1}$ [rad/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    axes[3].plot(log.t, sig.gyro_rate, lw=0.6, label="measured (gyro)")
    axes[3].plot(log.t, rate, "--", lw=1.0, label="predicted")
    axes[3].set_ylabel(r"$\dot\theta$ [rad/s]")
    axes[3].set_xlabel("time $t$ [s]")
    axes[3].grid(True, alpha=0.3)
    axes[3].legend(loc="upper right", fontsize=7)
    fig.suptitle(title or "Identified model (11) against the log, open loop")
    return save_figure(fig, path, dpi)
