"""Fitting J, a_i and b_i (and, given m, the robot) to a log: least squares on (11)-(12).

**The equation.**  With no slip, ``H xi_dot = r omega`` (5), so (11) without h and d is

    M xi_ddot + r^-1 H^T I_b omega = r^-1 H^T I_a u,            M = diag(m, m, J)   (12)

linear in ``(m, J, a_i, b_i)``: the same structure as the adaptive law's regressor
``Y_a^T(theta) theta_a = r^-1 M^-1 H^T I_a`` of (23).  Multiplied by a weight
``w(t) = sin^2(pi (t - t_s) / T)`` that vanishes with its derivative at both ends of a
window ``[t_s, t_s + T]`` and integrated, the momentum term goes by parts onto the
weight (``int w M xi_ddot dt = -M int w' xi_dot dt``) and nothing is differentiated::

    -M int w' xi_dot dt = r^-1 sum_i ( a_i U_i - b_i W_i ),
    U_i = int w h_i(theta) u_i dt,   W_i = int w h_i(theta) omega_i dt = sum_k w h_i(theta) dphi_i,k

with ``h_i(theta) = (-sin(theta + phi_i), cos(theta + phi_i), l)`` the i-th row of H (6),
``int w' (x_dot, y_dot) dt = sum_k w' (2 r / 3) sum_i h_i,xy dphi_i,k`` (the forward
kinematics (7) on the encoders' angle increments dphi) and ``int w' theta_dot dt =
sum_k w' dtheta_k`` (the gyro's heading increments).  Encoder quantisation enters only
through weighted sums of increments, so coarse encoders cost little (docs/identify.md).  The plain
integral with the velocities at the window's two ends (``form="endpoints"``, one
derivative) is kept as the ablation of docs/identify.md.

**What is identifiable.**  Scaling m, J, a and b by one factor leaves the equation
unchanged: the log determines only ratios (``a_i / m``, ``b_i / m``, ``J / m``).  The
fit takes m as given (``--m``, a weighing) and returns ``J, a_i, b_i`` in its scale;
an error of x % in m is an error of x % in every constant, and the ratios (and every
acceleration the controller predicts) are unaffected.

**Least squares.**  Each window gives three rows (x, y, yaw) in the unknowns
``p = (J, a_1..a_3, b_1..b_3)``; the yaw rows are weighted by the ratio of the
translation rows' residual spread to theirs (two passes).  The columns are scaled to unit
norm and the condition number of the scaled matrix is reported: above
:data:`COND_WARN` the excitation does not separate the constants and the fit warns.
Confidence intervals come from a moving-block bootstrap over windows (blocks as long as
a window, so overlapping windows are resampled together).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

from ...core._typing import FloatArray
from ...loop.log import Log, LogError
from ...loop.log.signals import Signals, h_rows, signals_of
from ...world.plant import PlantParams
from .grip import GripEstimate, estimate_grip

__all__ = ["COND_WARN", "FitResult", "NAMES", "check_fit_log", "fit", "regression"]

NAMES = ("J", "a1", "a2", "a3", "b1", "b2", "b3")
"""The fitted unknowns, in the order of the regression's columns."""

COND_WARN = 200.0
"""Condition number (column-scaled) above which the fit warns of poor excitation."""

Form = Literal["modulated", "endpoints"]

MIN_DURATION = 2.0
MIN_VOLTS = 0.05


def check_fit_log(log: Log, *, min_duration: float = MIN_DURATION, src: str = "log") -> None:
    """Refuses a log the fit cannot use: too short, or no excitation (voltages that do not
    vary, or wheels that do not turn)."""
    if log.duration < min_duration or log.n < 50:
        raise LogError(
            f"{src}: too short: {log.duration:g} s and {log.n} samples; the fit needs at least "
            f"{min_duration:g} s and 50 samples"
        )
    spread = np.ptp(log.u, axis=0)
    turned = np.ptp(log.unwrapped_counts(), axis=0)
    for i in range(3):
        if float(spread[i]) < MIN_VOLTS:
            raise LogError(
                f"{src}: no excitation: u{i + 1} varies by {float(spread[i]):.3g} V "
                f"(the fit needs more than {MIN_VOLTS:g} V on every wheel)"
            )
        if int(turned[i]) < 4:
            raise LogError(
                f"{src}: no excitation: wheel {i + 1} does not turn (enc{i + 1} changes by {int(turned[i])} counts)"
            )


@dataclass
class FitResult:
    """The fitted robot and how far to trust it.

    Attributes:
        robot: the identified constants (m as given, r, l as given).
        ci: 95 % bootstrap interval per name of :data:`NAMES`.
        std: bootstrap standard deviation per name.
        cond: condition number of the column-scaled regression.
        warnings: what the user should know (poor excitation, ...).
        windows: number of windows.
        residual_rms: rms residual of the translation rows [N s] and the yaw rows [N m s].
        grip: the slip check (:class:`omrctl.studies.identify.grip.GripEstimate`).
        signals: the log's derived signals the fit used.
    """

    robot: PlantParams
    ci: dict[str, tuple[float, float]]
    std: dict[str, float]
    cond: float
    warnings: list[str] = field(default_factory=list)
    windows: int = 0
    residual_rms: tuple[float, float] = (0.0, 0.0)
    grip: GripEstimate | None = None
    signals: Signals | None = None

    def values(self) -> dict[str, float]:
        """The fitted unknowns by name."""
        p = self.robot
        return {"J": p.J, **{f"a{i + 1}": p.a[i] for i in range(3)}, **{f"b{i + 1}": p.b[i] for i in range(3)}}


def _windowed(x: FloatArray, kernel: FloatArray, starts: npt.NDArray[np.int64]) -> FloatArray:
    """``sum_j kernel_j x[s + j]`` for every start s, column by column of x (n-1, ...)."""
    flat = x.reshape(x.shape[0], -1)
    out = np.empty((starts.size, flat.shape[1]))
    rev = kernel[::-1]
    for c in range(flat.shape[1]):
        out[:, c] = np.convolve(flat[:, c], rev, mode="valid")[starts]
    return out.reshape((starts.size, *x.shape[1:]))


def regression(
    sig: Signals,
    log: Log,
    r: float,
    l: float,
    m: float,
    window_s: float,
    stride_s: float,
    form: Form = "modulated",
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The windowed equations: ``A`` (3 w, 7), ``y`` (3 w,) and each row's window start
    time (3 w,); rows ordered window by window (x, y, yaw).

    ``form="modulated"`` (the fit's): weight ``w = sin^2(pi (t - t_s) / T)`` and the
    momentum term by parts, no derivative at all; ``"endpoints"`` (an ablation): the
    plain integral with the velocities at the window's ends (one derivative)."""
    t = log.t
    dt = np.diff(t)
    th_mid = 0.5 * (sig.theta[1:] + sig.theta[:-1])
    hm = h_rows(th_mid, l)  # (n-1, wheel, comp)
    du = hm * (log.u[:-1, :, None] * dt[:, None, None])
    dw = hm * np.diff(sig.angles, axis=0)[:, :, None]
    step = float(np.median(dt))
    width = max(2, round(window_s / step))
    stride = max(1, round(stride_s / step))
    h = sig.half if form == "endpoints" else 0
    starts = np.arange(h, log.n - 1 - h - width, stride)
    if starts.size < 8:
        raise LogError(f"log: too short for {window_s:g} s windows: {starts.size} windows (the fit needs 8)")
    if form == "modulated":
        phase = np.pi * (np.arange(width) + 0.5) / width
        w_k, wdot_k = np.sin(phase) ** 2, (np.pi / (width * step)) * np.sin(2.0 * phase)
        U = _windowed(du, w_k, starts) / r
        W = _windowed(dw, w_k, starts) / r
        # -int w' xi_dot dt: x, y from the encoders' increments, r H^-1 dphi (7); yaw from the gyro
        dxy = (2.0 * r / 3.0) * dw[:, :, 0:2].sum(axis=1)
        mom = -_windowed(np.column_stack([dxy, np.diff(sig.theta)]), wdot_k, starts)
    else:
        ends = starts + width
        cu = np.concatenate([np.zeros((1, 3, 3)), np.cumsum(du, axis=0)])
        cw = np.concatenate([np.zeros((1, 3, 3)), np.cumsum(dw, axis=0)])
        U, W = (cu[ends] - cu[starts]) / r, (cw[ends] - cw[starts]) / r
        mom = sig.xi_dot[ends] - sig.xi_dot[starts]
    w = starts.size
    A = np.zeros((w, 3, 7))
    y = np.zeros((w, 3))
    for c in range(3):
        A[:, c, 1:4] = U[:, :, c]
        A[:, c, 4:7] = -W[:, :, c]
    y[:, 0:2] = m * mom[:, 0:2]
    A[:, 2, 0] = -mom[:, 2]
    return A.reshape(3 * w, 7), y.reshape(3 * w), np.repeat(t[starts], 3)


def _solve(A: FloatArray, y: FloatArray, wyaw: float) -> FloatArray:
    wts = np.tile([1.0, 1.0, wyaw], A.shape[0] // 3)
    Aw, yw = A * wts[:, None], y * wts
    scale = np.linalg.norm(Aw, axis=0)
    scale[scale == 0.0] = 1.0
    sol, *_ = np.linalg.lstsq(Aw / scale, yw, rcond=None)
    out: FloatArray = sol / scale
    return out


def _weighted(A: FloatArray, y: FloatArray) -> tuple[FloatArray, float, tuple[float, float]]:
    wyaw = 1.0
    p = _solve(A, y, wyaw)
    for _ in range(2):
        res = (A @ p - y).reshape(-1, 3)
        s_xy = float(np.sqrt(np.mean(res[:, :2] ** 2)))
        s_yaw = float(np.sqrt(np.mean(res[:, 2] ** 2)))
        wyaw = s_xy / s_yaw if s_yaw > 0.0 and s_xy > 0.0 else 1.0
        p = _solve(A, y, wyaw)
    res = (A @ p - y).reshape(-1, 3)
    return p, wyaw, (float(np.sqrt(np.mean(res[:, :2] ** 2))), float(np.sqrt(np.mean(res[:, 2] ** 2))))


def _condition(A: FloatArray, wyaw: float) -> float:
    wts = np.tile([1.0, 1.0, wyaw], A.shape[0] // 3)
    Aw = A * wts[:, None]
    scale = np.linalg.norm(Aw, axis=0)
    if (scale == 0.0).any():
        return math.inf
    return float(np.linalg.cond(Aw / scale))


def _bootstrap(A: FloatArray, y: FloatArray, wyaw: float, block: int, reps: int, seed: int) -> FloatArray:
    w = A.shape[0] // 3
    A3, y3 = A.reshape(w, 3, 7), y.reshape(w, 3)
    rng = np.random.default_rng(seed)
    nblocks = max(1, math.ceil(w / block))
    out = np.empty((reps, 7))
    for j in range(reps):
        starts = rng.integers(0, max(1, w - block + 1), nblocks)
        idx = (starts[:, None] + np.arange(block)[None, :]).reshape(-1)[:w]
        out[j] = _solve(A3[idx].reshape(-1, 7), y3[idx].reshape(-1), wyaw)
    return out


def fit(
    log: Log,
    *,
    r: float,
    l: float,
    m: float,
    window_s: float = 0.5,
    stride_s: float = 0.02,
    bootstrap: int = 200,
    seed: int = 0,
    src: str = "log",
    form: Form = "modulated",
) -> FitResult:
    """Fits ``J, a_i, b_i`` of (11)-(12) to ``log`` for a robot of given ``r, l`` and
    mass ``m`` (the module docstring); refuses a log it cannot use (:func:`check_fit_log`)."""
    for name, v in (("r", r), ("l", l), ("m", m)):
        if not (v > 0.0 and math.isfinite(v)):
            raise LogError(f"--{name} must be positive and finite, got {v!r}")
    check_fit_log(log, src=src)
    sig = signals_of(log, r, l)
    A, y, _ = regression(sig, log, r, l, m, window_s, stride_s, form)
    p, wyaw, rms = _weighted(A, y)
    cond = _condition(A, wyaw)
    warnings: list[str] = []
    if not cond < COND_WARN:
        warnings.append(
            f"poor excitation: the regression's condition number is {cond:.3g} (above {COND_WARN:g}); "
            "the constants are not separated by this log: drive each wheel with its own signal"
        )
    block = max(1, round(window_s / stride_s))
    boot = _bootstrap(A, y, wyaw, block, bootstrap, seed) if bootstrap > 0 else np.tile(p, (2, 1))
    ci = {
        n: (float(np.percentile(boot[:, i], 2.5)), float(np.percentile(boot[:, i], 97.5))) for i, n in enumerate(NAMES)
    }
    std = {n: float(np.std(boot[:, i])) for i, n in enumerate(NAMES)}
    bad = [n for i, n in enumerate(NAMES) if not p[i] > 0.0]
    if bad:
        why = (
            warnings[0]
            if warnings
            else ("the log does not describe plant (11) (wrong --r or --l, wheels numbered differently, or slip)")
        )
        raise LogError(
            f"{src}: the fit gives non-positive {', '.join(bad)} "
            f"({', '.join(f'{p[NAMES.index(n)]:.3g}' for n in bad)}): {why}"
        )
    robot = PlantParams(m=m, J=float(p[0]), r=r, l=l, a=tuple(p[1:4].tolist()), b=tuple(p[4:7].tolist()))
    grip = estimate_grip(log, sig, robot)
    if grip.slipped:
        warnings.append(
            f"the wheels slip from t = {grip.onset:.3g} s: the constants fitted from this log are biased; "
            "fit a log that stays within the traction limit (omrctl identify plan)"
        )
    return FitResult(robot, ci, std, cond, warnings, A.shape[0] // 3, rms, grip, sig)
