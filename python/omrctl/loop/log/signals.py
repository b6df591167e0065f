"""What the fit reads from a log: heading, velocities and wheel motion, differentiated once.

* **Heading** ``theta``: the gyro's rate integrated by the trapezoidal rule.  With pose
  fixes, the integration constant and the gyro's bias are fitted to the fixes' headings
  (least squares on ``theta_fix - theta_gyro = c0 + c1 (t - t0)``); without fixes the
  heading starts at 0 and the bias is left in (a 1 mrad/s bias turns H(theta) by 0.01 rad
  over 10 s).
* **Wheel speeds** ``omega``: central differences of the unwrapped encoder angles over
  ``2 h`` samples (h about 10 ms).  The fit itself uses the angle increments and the
  heading, not these speeds; the slip check, the prediction figure and the fit's
  ablation (``form="endpoints"``) use them.
* **Velocity** ``xi_dot = r H^-1(theta) omega`` (forward kinematics (7)) in x, y; the yaw
  rate from the gyro, averaged over the same ``2 h + 1`` samples, bias removed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core._typing import FloatArray
from ...world.plant import PHI
from .format import Log

__all__ = ["Signals", "h_rows", "signals_of", "yaw_rate_from_encoders"]


@dataclass(frozen=True)
class Signals:
    """A log's derived signals (n samples; the first and last ``half`` have no speed)."""

    t: FloatArray  # (n,)
    theta: FloatArray  # (n,)
    angles: FloatArray  # (n, 3) wheel angles [rad]
    omega: FloatArray  # (n, 3) wheel speeds [rad/s] (NaN at the ends)
    xi_dot: FloatArray  # (n, 3) world velocity from the encoders (x, y) and gyro (yaw)
    gyro_rate: FloatArray  # (n,) bias-corrected gyro rate
    gyro_bias: float
    half: int


def h_rows(theta: FloatArray, l: float) -> FloatArray:
    """The rows of H(theta) (6) at every sample: (n, 3 wheels, 3 components)."""
    th = np.asarray(theta)[:, None] + np.asarray(PHI)[None, :]
    out: FloatArray = np.stack([-np.sin(th), np.cos(th), np.full_like(th, l)], axis=2)
    return out


def _heading(log: Log) -> tuple[FloatArray, float]:
    t, g = log.t, log.gyro
    theta = np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(t))])
    mask = log.fix_mask()
    if log.pose is None or mask.sum() < 2:
        return theta, 0.0
    tf = t[mask] - t[0]
    resid = log.pose[mask, 2] - theta[mask]
    c1, c0 = np.polyfit(tf, resid, 1)
    out: FloatArray = theta + c0 + c1 * (t - t[0])
    return out, -float(c1)


def _central(x: FloatArray, t: FloatArray, half: int) -> FloatArray:
    out = np.full(x.shape, np.nan)
    dt = t[2 * half :] - t[: -2 * half]
    out[half:-half] = (x[2 * half :] - x[: -2 * half]) / dt[:, None]
    return out


def signals_of(log: Log, r: float, l: float, smooth_s: float = 0.01) -> Signals:
    """The derived signals of ``log`` for a robot of wheel radius r and wheel distance l."""
    dt = float(np.median(np.diff(log.t)))
    half = max(1, round(smooth_s / dt))
    theta, bias = _heading(log)
    angles = log.wheel_angles()
    omega = _central(angles, log.t, half)
    kern = np.ones(2 * half + 1) / (2 * half + 1)
    rate = np.full(log.n, np.nan)
    rate[half:-half] = np.convolve(log.gyro - bias, kern, mode="valid")
    s = np.sin(theta[:, None] + np.asarray(PHI)[None, :])
    c = np.cos(theta[:, None] + np.asarray(PHI)[None, :])
    k = 2.0 * r / 3.0
    xi_dot = np.stack([-k * (s * omega).sum(axis=1), k * (c * omega).sum(axis=1), rate], axis=1)
    return Signals(log.t, theta, angles, omega, xi_dot, log.gyro - bias, bias, half)


def yaw_rate_from_encoders(omega: FloatArray, r: float, l: float) -> FloatArray:
    """theta_dot = r (omega_1 + omega_2 + omega_3) / (3 l), the third row of (7)."""
    out: FloatArray = r * omega.sum(axis=1) / (3.0 * l)
    return out
