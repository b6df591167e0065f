"""The pieces of the numpy transcription of the step (:mod:`omrctl.core.numpy_step`):
the parameters as floats, the funnel (15)-(20), the fuzzy basis (25), the regressors
(23) and (6) and the sliding-mode gain with its sampled-data cap (31), (D4), for one
controller and row by row.  The funnel's formula (15) is :mod:`omrctl.core.funnel`'s and
the voltage limit (D5) :mod:`omrctl.core.saturation`'s, the ones every Python controller
shares."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from .funnel import bound

__all__: list[str] = []  # private to omrctl.core.numpy_step

F64 = npt.NDArray[np.float64]

_K = 0.8660254037844386  # sin(2 pi / 3), as the core spells it
_NEG_MAX = -np.finfo(np.float64).max


class _Gains:
    """The parameters as plain floats (every scalar field of ``Params.to_dict()``, read as
    an attribute) and float64 arrays."""

    def __init__(self, params: Any) -> None:
        d = params.to_dict()
        self._scalars = {k: float(v) for k, v in d.items() if isinstance(v, float)}
        self.rho_0 = np.asarray(d["rho_0"], dtype=np.float64)
        self.rho_inf = np.asarray(d["rho_inf"], dtype=np.float64)
        self.alpha_0 = np.asarray(d["alpha_0"], dtype=np.float64)
        self.pc = np.asarray(d["fls_position_centres"], dtype=np.float64)
        self.pw = np.asarray(d["fls_position_widths"], dtype=np.float64)
        self.vc = np.asarray(d["fls_velocity_centres"], dtype=np.float64)
        self.vw = np.asarray(d["fls_velocity_widths"], dtype=np.float64)
        self.theta_a_hat_0 = np.array(d["theta_a_hat_0"], dtype=np.float64)
        self.theta_b_hat_0 = np.array(d["theta_b_hat_0"], dtype=np.float64)
        self.implicit = d["realisation"] == "implicit"
        self.prescribed_performance = bool(d["prescribed_performance"])
        self.smooth_switch = bool(d["smooth_switch"])
        self.recovery = bool(d["recovery"])

    def __getattr__(self, name: str) -> float:
        try:
            return self.__dict__["_scalars"][name]  # type: ignore[no-any-return]
        except KeyError:
            raise AttributeError(name) from None


def _funnel(p: _Gains, age: Any, e: F64, e_dot: F64) -> tuple[F64, F64, F64, F64, Any, F64]:
    """The funnel (15) at ``age`` since the first step and the clamped ratio of the
    transformation (18)-(20): rho, rho_dot, rho_ddot, x, where the clamp acted, x_dot."""
    rho, rho_dot, rho_ddot = bound(p.rho_0, p.rho_inf, p.alpha_0, age)
    x = e / rho
    over = np.abs(x) >= p.x_max
    x = np.where(over, np.where(x > 0.0, p.x_max, -p.x_max), x)
    x_dot = e_dot / rho - e * rho_dot / (rho * rho)
    return rho, rho_dot, rho_ddot, x, over, x_dot


def _normalised(x: F64, centres: F64, widths: F64) -> F64:
    """Normalised Gaussian memberships along the last axis (log-sum-exp, as the core).

    ``x`` has shape (..., 3); the result (..., 3, K).
    """
    d = (x[..., None] - centres) / widths
    z = -(d * d)
    zmax = np.maximum(z.max(axis=-1, keepdims=True), _NEG_MAX)
    ez = np.exp(z - zmax)
    out: F64 = ez / ez.sum(axis=-1, keepdims=True)
    return out


def _cholesky_solve(a: F64, b: F64) -> F64:
    """Solve ``a x = b`` for symmetric positive definite (..., 3, 3) ``a``, by a 3x3
    Cholesky factorisation as the core does (``numpy.linalg.solve`` is an LU, whose
    rounding differs visibly where ``a`` is ill-conditioned, near the funnel wall)."""
    a00, a10, a11 = a[..., 0, 0], a[..., 1, 0], a[..., 1, 1]
    a20, a21, a22 = a[..., 2, 0], a[..., 2, 1], a[..., 2, 2]
    l00 = np.sqrt(a00)
    l10 = a10 / l00
    l20 = a20 / l00
    l11 = np.sqrt(a11 - l10 * l10)
    l21 = (a21 - l20 * l10) / l11
    l22 = np.sqrt(a22 - l20 * l20 - l21 * l21)
    y0 = b[..., 0] / l00
    y1 = (b[..., 1] - l10 * y0) / l11
    y2 = (b[..., 2] - l20 * y0 - l21 * y1) / l22
    x2 = y2 / l22
    x1 = (y1 - l21 * x2) / l11
    x0 = (y0 - l10 * x1 - l20 * x2) / l00
    return np.stack([x0, x1, x2], axis=-1)


def _det3(a: F64) -> F64:
    """Determinant of (..., 3, 3) matrices by cofactors along the first row, as nalgebra
    computes it (``numpy.linalg.det`` is an LU; B̂ is ill-conditioned early in a run)."""
    m12 = a[..., 1, 1] * a[..., 2, 2] - a[..., 2, 1] * a[..., 1, 2]
    m02 = a[..., 1, 0] * a[..., 2, 2] - a[..., 2, 0] * a[..., 1, 2]
    m01 = a[..., 1, 0] * a[..., 2, 1] - a[..., 2, 0] * a[..., 1, 1]
    return a[..., 0, 0] * m12 - a[..., 0, 1] * m02 + a[..., 0, 2] * m01


def _adjugate(a: F64) -> F64:
    """Adjugate of (..., 3, 3) matrices, the core's cofactor formula."""

    def m(r0: int, r1: int, c0: int, c1: int) -> F64:
        return a[..., r0, c0] * a[..., r1, c1] - a[..., r0, c1] * a[..., r1, c0]

    out = np.empty_like(a)
    out[..., 0, 0] = m(1, 2, 1, 2)
    out[..., 0, 1] = -m(0, 2, 1, 2)
    out[..., 0, 2] = m(0, 1, 1, 2)
    out[..., 1, 0] = -m(1, 2, 0, 2)
    out[..., 1, 1] = m(0, 2, 0, 2)
    out[..., 1, 2] = -m(0, 1, 0, 2)
    out[..., 2, 0] = m(1, 2, 0, 1)
    out[..., 2, 1] = -m(0, 2, 0, 1)
    out[..., 2, 2] = m(0, 1, 0, 1)
    return out


def _no_traction_limit(p: _Gains) -> _Gains:
    """The transcription has no traction limit (D10): it refuses a finite ``f_max``, so its
    ``force_scale`` is 1 and ``traction_limited`` False, as the core's with f_max = inf."""
    if math.isfinite(p.f_max):
        raise ValueError(f"f_max: the numpy transcription has no traction limit; f_max must be inf, got {p.f_max}")
    return p


def _inputs(t: Any, *vectors: Any) -> tuple[Any, ...]:
    """t and the five 3-vectors as float64, each checked: shape (3,), finite."""
    t = float(t)
    xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot = (np.asarray(v, dtype=np.float64) for v in vectors)
    for name, v in (
        ("xi", xi),
        ("xi_dot", xi_dot),
        ("xi_d", xi_d),
        ("xi_d_dot", xi_d_dot),
        ("xi_d_ddot", xi_d_ddot),
    ):
        if v.shape != (3,):
            raise ValueError(f"input `{name}` must have shape (3,), got {v.shape}")
        if not np.isfinite(v).all():
            raise ValueError(f"input `{name}` is not finite")
    if not math.isfinite(t):
        raise ValueError("input `t` is not finite")
    return (t, xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot)


def _regressors(p: _Gains, xi: F64, xi_dot: F64) -> tuple[F64, F64, F64]:
    """Y_aᵀ(θ) (23), H(θ) (6) and the fuzzy basis Y_b (25) at one state."""
    sn, cs = math.sin(xi[2]), math.cos(xi[2])
    sin = np.array([sn, -0.5 * sn + _K * cs, -0.5 * sn - _K * cs])
    cos = np.array([cs, -0.5 * cs - _K * sn, -0.5 * cs + _K * sn])
    y_a_t = np.zeros((3, 6))
    y_a_t[0, :3] = -sin
    y_a_t[1, :3] = cos
    y_a_t[2, 3:] = p.l
    h_mat = np.column_stack((-sin, cos, np.full(3, p.l)))
    mp = _normalised(xi, p.pc, p.pw)  # (3, 5)
    mv = _normalised(xi_dot, p.vc, p.vw)  # (3, 3)
    y_b = (mp[:, :, None] * mv[:, None, :]).reshape(-1)  # Y_b[15 i + 3 k + l]
    return y_a_t, h_mat, y_b


def _gain(p: _Gains, dt: float, g_inv: F64, s: F64, eta_psi: F64) -> tuple[float, bool]:
    """The sliding-mode gain k of (31) and whether the sampled-data cap b_max (D4) cut it."""
    gmax = float(np.abs(g_inv).max())
    den = dt * p.b_max * gmax * gmax
    cap = 1.0 / den if den > 0.0 and math.isfinite(den) else math.inf
    ns = float(np.linalg.norm(s))
    den = ns if ns > p.boundary_layer else p.boundary_layer
    robust = float(np.linalg.norm(g_inv * eta_psi))
    k = (p.k_s + (robust / den if den > 0.0 else 0.0)) / p.g_o
    gain_capped = k > cap
    k = min(k, cap)
    return k, gain_capped


def _regressors_rows(p: _Gains, xi: F64, xi_dot: F64) -> tuple[F64, F64, F64]:
    """Y_aᵀ(θ) (23), H(θ) (6) and the fuzzy basis Y_b (25), row by row."""
    n = xi.shape[0]
    sn, cs = np.sin(xi[:, 2]), np.cos(xi[:, 2])
    sin = np.stack([sn, -0.5 * sn + _K * cs, -0.5 * sn - _K * cs], axis=1)
    cos = np.stack([cs, -0.5 * cs - _K * sn, -0.5 * cs + _K * sn], axis=1)
    y_a_t = np.zeros((n, 3, 6))
    y_a_t[:, 0, :3] = -sin
    y_a_t[:, 1, :3] = cos
    y_a_t[:, 2, 3:] = p.l
    h_mat = np.empty((n, 3, 3))
    h_mat[:, :, 0] = -sin
    h_mat[:, :, 1] = cos
    h_mat[:, :, 2] = p.l
    mp = _normalised(xi, p.pc, p.pw)  # (N, 3, 5)
    mv = _normalised(xi_dot, p.vc, p.vw)  # (N, 3, 3)
    y_b = (mp[:, :, :, None] * mv[:, :, None, :]).reshape(n, -1)  # (N, 45)
    return y_a_t, h_mat, y_b


def _gain_rows(p: _Gains, dt: F64, g_inv: F64, s: F64, eta_psi: F64) -> tuple[F64, npt.NDArray[np.bool_]]:
    """The sliding-mode gain k of (31) per row and where the cap b_max (D4) cut it."""
    gmax = np.abs(g_inv).max(axis=1)
    den = dt * p.b_max * gmax * gmax
    with np.errstate(divide="ignore"):
        cap = np.where((den > 0.0) & np.isfinite(den), 1.0 / den, np.inf)
    ns = np.sqrt((s * s).sum(1))
    den = np.where(ns > p.boundary_layer, ns, p.boundary_layer)
    robust = np.sqrt(((g_inv * eta_psi) ** 2).sum(1))
    with np.errstate(divide="ignore", invalid="ignore"):
        k = (p.k_s + np.where(den > 0.0, robust / den, 0.0)) / p.g_o
    gain_capped = k > cap
    k = np.minimum(k, cap)
    return k, gain_capped


def _inputs_rows(n: int, t: Any, *vectors: Any) -> tuple[Any, ...]:
    """t as (n,) and the five vectors as (n, 3) float64, and the rows where all are finite."""
    tt = np.broadcast_to(np.asarray(t, dtype=np.float64), (n,))
    xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot = (np.asarray(v, dtype=np.float64).reshape(n, 3) for v in vectors)
    good = (
        np.isfinite(tt)
        & np.isfinite(xi).all(1)
        & np.isfinite(xi_dot).all(1)
        & np.isfinite(xi_d).all(1)
        & np.isfinite(xi_d_dot).all(1)
        & np.isfinite(xi_d_ddot).all(1)
    )
    return tt, xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot, good
