"""The grip seen in a log: where the wheels' counts stop agreeing with the chassis' motion.

Without slip, the encoders' yaw rate ``r sum_i omega_i / (3 l)`` (7) equals the gyro's,
and the encoders' odometry moves the robot as far as the pose fixes say.  Slip is found
when either disagreement leaves its noise band (eight times its white-noise level, and at
least :data:`YAW_FLOOR` / :data:`SPEED_FLOOR`) for three samples running.  The largest
wheel force ``f_i = (a_i u_i - b_i omega_i) / r`` of the given constants over the 0.1 s
before that onset, over the normal load ``m g / 3``, estimates the friction
coefficient; a log without slip gives only a lower bound, the largest force it
transmitted.  A log that slips biases a fit made from it: give the constants of a fit to
a log within the traction limit (``omrctl identify plan``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core._typing import FloatArray
from ...loop.log import Log
from ...loop.log.signals import Signals, yaw_rate_from_encoders
from ...world.plant import PlantParams
from .plan import wheel_force_limit

__all__ = ["GripEstimate", "SPEED_FLOOR", "YAW_FLOOR", "estimate_grip"]

YAW_FLOOR = 0.05
"""Smallest yaw-rate disagreement counted as slip [rad/s]."""

SPEED_FLOOR = 0.05
"""Smallest disagreement of odometry and pose fixes counted as slip [m/s]."""

_FIX_SPAN = 0.2  # s between the pose fixes compared


@dataclass(frozen=True)
class GripEstimate:
    """``slipped``: whether the log shows slip; ``onset``: when it starts [s]; ``mu``:
    the estimate at the onset, or with no slip the lower bound; ``max_force``: the
    largest wheel force of the log [N]."""

    slipped: bool
    onset: float | None
    mu: float
    max_force: float

    def describe(self) -> str:
        if self.slipped:
            return f"grip: slip from t = {self.onset:.3g} s; mu ~ {self.mu:.3g} (wheel force at the onset over m g / 3)"
        return (
            f"grip: no slip in this log; mu >= {self.mu:.3g} "
            f"(the largest wheel force, {self.max_force:.3g} N, over m g / 3)"
        )


def _robust_sigma(x: FloatArray) -> float:
    """The white-noise level of ``x``: the median absolute deviation of its first
    differences over sqrt(2), which slow slip (however long) does not inflate."""
    x = x[np.isfinite(x)]
    if x.size < 3:
        return 0.0
    d = np.diff(x)
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / np.sqrt(2.0))


def _onset(dev: FloatArray, t: FloatArray, floor: float, run: int = 3) -> float | None:
    """The first time ``dev`` stays above its band (``max(8 sigma, floor)``) for ``run``
    samples."""
    sigma = _robust_sigma(dev)
    dev = np.nan_to_num(dev)
    flag = dev > max(8.0 * sigma, floor)
    good = np.convolve(flag.astype(np.float64), np.ones(run), mode="valid") >= run
    idx = np.flatnonzero(good)
    if not idx.size:
        return None
    return float(t[int(idx[0])])


def _yaw_slip(sig: Signals, robot: PlantParams) -> float | None:
    d = yaw_rate_from_encoders(sig.omega, robot.r, robot.l) - sig.xi_dot[:, 2]
    return _onset(np.abs(d), sig.t, YAW_FLOOR)


def _position_slip(log: Log, sig: Signals) -> float | None:
    mask = log.fix_mask()
    if log.pose is None or mask.sum() < 4:
        return None
    idx = np.flatnonzero(mask)
    step = max(1, round(_FIX_SPAN / float(np.median(np.diff(log.t[idx])))))
    a, b = idx[:-step], idx[step:]
    v = np.nan_to_num(sig.xi_dot[:, 0:2])
    dt = np.diff(log.t)[:, None]
    odo = np.concatenate([np.zeros((1, 2)), np.cumsum(0.5 * (v[1:] + v[:-1]) * dt, axis=0)])
    span = log.t[b] - log.t[a]
    d = np.hypot(*((log.pose[b, :2] - log.pose[a, :2]) - (odo[b] - odo[a])).T) / span
    return _onset(d, log.t[b], SPEED_FLOOR)


def estimate_grip(log: Log, sig: Signals, robot: PlantParams) -> GripEstimate:
    """The grip of the module docstring, with the wheel forces of ``robot``'s constants."""
    a, b = np.asarray(robot.a), np.asarray(robot.b)
    force = np.abs((a * log.u - b * sig.omega) / robot.r)
    per_mu = wheel_force_limit(robot, 1.0)
    onsets = [o for o in (_yaw_slip(sig, robot), _position_slip(log, sig)) if o is not None]
    fmax = float(np.nanmax(force))
    if not onsets:
        return GripEstimate(False, None, fmax / per_mu, fmax)
    onset = min(onsets)
    before = (log.t >= onset - 0.1) & (log.t <= onset)
    f_on = float(np.nanmax(force[before])) if np.isfinite(force[before]).any() else fmax
    return GripEstimate(True, onset, f_on / per_mu, fmax)
