"""The control step in plain numpy: the baseline a Python user would otherwise write.

This is the same law as ``crates/omrctl-core`` (``docs/derivation.md``): the error
transformation (15)-(20) with the funnel clamp, the per-axis 45-rule FLS, the implicit
(default) or forward-Euler adaptation (35)/(37), the smooth switch (32) without division
by det, the sampled-data gain cap on the sliding-mode term and the direction-preserving
voltage limit. It is written the way one would write it by hand with numpy: 1-D arrays
and small matrix products, no compiled code. ``tests/test_numpy_baseline.py`` checks it
against the Rust controller on a closed loop (agreement to ~1e-9), so it doubles as an
independent transcription of the core (the test oracle), and ``benches/compare_python.py``
times it as the baseline.

Two forms:

* :class:`NumpyController` steps one controller (3-vectors, a 45x3 weight matrix).
* :class:`NumpyBank` steps N controllers at once, every quantity with a leading axis N
  (``einsum`` and batched ``numpy.linalg``) — what one would write to vectorise a
  Monte Carlo study without the Rust bank.

Both take an ``omrctl.Params`` (per-axis FLS; any realisation and either ablation
switch). Inputs are validated like the core's (finite, strictly increasing t) and a
rejected step leaves the state unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["NumpyController", "NumpyBank", "NumpyOutput"]

F64 = npt.NDArray[np.float64]

_K = 0.8660254037844386  # sin(2 pi / 3), as the core spells it
_NEG_MAX = -np.finfo(np.float64).max


@dataclass
class NumpyOutput:
    """The fields of ``omrctl.Output`` (vectors shape (3,), or (N, 3) for the bank)."""

    u: F64
    u_a: F64
    u_s: F64
    switch: Any
    s: F64
    eps: F64
    e: F64
    rho: F64
    det: Any
    s_hat: F64
    eta_hat: F64
    dt: Any
    saturated: Any
    funnel_violated: Any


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
    dd = (p.rho_0 - p.rho_inf) * np.exp(-p.alpha_0 * age)
    rho = p.rho_inf + dd
    rho_dot = -p.alpha_0 * dd
    rho_ddot = p.alpha_0 * p.alpha_0 * dd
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


class NumpyController:
    """One controller, numpy on 3-vectors. ``step`` has ``omrctl.Controller.step``'s
    signature and returns a :class:`NumpyOutput`; it raises ``ValueError`` for a
    non-finite input, a non-increasing t or an overflow, with the state unchanged."""

    def __init__(self, params: Any) -> None:
        self.p = _Gains(params)
        self.reset()

    def reset(self) -> None:
        p = self.p
        self.theta_a_hat = p.theta_a_hat_0.copy()
        self.theta_b_hat = p.theta_b_hat_0.copy()
        self.s_hat: F64 = np.zeros(3)
        self.u_prev: F64 = np.zeros(3)
        self.q_u_a_prev: F64 = np.zeros(3)
        self.t_prev = 0.0
        self.t_0 = 0.0
        self.steps = 0

    def snapshot(self) -> dict[str, Any]:
        """The state, keyed like ``omrctl.Snapshot.to_dict()``."""
        return {
            "theta_a_hat": self.theta_a_hat.copy(),
            "theta_b_hat": self.theta_b_hat.copy(),
            "s_hat": self.s_hat.copy(),
            "u_prev": self.u_prev.copy(),
            "q_u_a_prev": self.q_u_a_prev.copy(),
            "t_prev": self.t_prev,
            "t_0": self.t_0,
            "steps": self.steps,
        }

    def step(self, t: float, xi: Any, xi_dot: Any, xi_d: Any, xi_d_dot: Any, xi_d_ddot: Any) -> NumpyOutput:
        p = self.p
        t = float(t)
        xi = np.asarray(xi, dtype=np.float64)
        xi_dot = np.asarray(xi_dot, dtype=np.float64)
        xi_d = np.asarray(xi_d, dtype=np.float64)
        xi_d_dot = np.asarray(xi_d_dot, dtype=np.float64)
        xi_d_ddot = np.asarray(xi_d_ddot, dtype=np.float64)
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
        first = self.steps == 0
        if not first and t <= self.t_prev:
            raise ValueError("input `t` must increase strictly from one step to the next")
        t_0 = t if first else self.t_0
        dt = 0.0 if first else t - self.t_prev

        # Funnel (15) and the transformation (18)-(20), ψ of docs/errata.md item 3.
        e = xi - xi_d
        e_dot = xi_dot - xi_d_dot
        lam = p.lambda_s
        # The funnel transform is always evaluated: it gives the violation flag, and ŝ
        # follows its s while the adaptation is frozen.
        rho, rho_dot, rho_ddot, x, over, x_dot = _funnel(p, t - t_0, e, e_dot)
        violated = bool(over.any())
        g = 1.0 - x * x
        s_funnel = x_dot / g + lam * np.arctanh(x)
        # Recovery guard (D8): frozen near the wall or after a saturated voltage; on or
        # outside the wall, the plain surface and the sliding-mode term alone.
        guarded = p.recovery and p.prescribed_performance
        recovering = guarded and violated
        frozen = recovering or (
            guarded and (float(np.abs(x).max()) >= p.x_freeze or float(np.abs(self.u_prev).max()) >= p.u_max)
        )
        if p.prescribed_performance and not recovering:
            eps = np.arctanh(x)
            s = s_funnel
            big_g = rho * g
            psi = -xi_d_ddot + rho * (2.0 * x * x_dot * x_dot / g + lam * x_dot) - 2.0 * x_dot * rho_dot - x * rho_ddot
        else:
            eps = e
            s = e_dot + e * lam
            big_g = np.ones(3)
            psi = e_dot * lam - xi_d_ddot
        g_inv = 1.0 / big_g

        # Regressors Y_aᵀ(θ) (23), H(θ) (6) and the fuzzy basis Y_b (25).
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

        # Adaptation over the interval just ended (35), (37).
        th_a, th_b = self.theta_a_hat, self.theta_b_hat
        s_hat: F64 = self.s_hat
        u_prev, q_u_a = self.u_prev, self.q_u_a_prev
        if first or frozen:
            s_hat = s_funnel.copy()
        elif p.implicit:
            h = dt
            c = 1.0 / (1.0 + h * p.gamma_1 * p.sigma_1)
            kap = c * h * p.gamma_1 * p.gamma_2
            gs = g_inv * s
            y_a_gs = y_a_t.T @ gs
            bar_a = (th_a + (np.outer(y_a_gs, q_u_a) + np.outer(y_a_gs, u_prev * p.gamma_2)) * (h * p.gamma_1)) * c
            bar_b = (th_b + np.outer(y_b, gs * (h * p.gamma_1 * (1.0 + p.gamma_2)))) * c
            pred = y_a_t @ (bar_a @ u_prev) + bar_b.T @ y_b + psi
            rhs = s_hat + (g_inv * pred + s * p.beta) * h
            dmat = (y_a_t @ y_a_t.T) * (u_prev @ u_prev) + np.eye(3) * (y_b @ y_b)
            a = np.eye(3) * (1.0 + h * p.beta) + (g_inv[:, None] * dmat * g_inv) * (h * kap)
            s_hat = _cholesky_solve(a, rhs)
            gsh = g_inv * s_hat
            th_a = bar_a - np.outer(y_a_t.T @ gsh, u_prev * kap)
            th_b = bar_b - np.outer(y_b, gsh * kap)
        else:
            h = dt
            s_tilde = s - s_hat
            gs = g_inv * s
            gst = g_inv * s_tilde
            pred = y_a_t @ (th_a @ u_prev) + th_b.T @ y_b + psi
            s_hat = s_hat + (g_inv * pred + s_tilde * p.beta) * h
            da = np.outer(y_a_t.T @ gs, q_u_a) + np.outer(y_a_t.T @ gst, u_prev * p.gamma_2) - th_a * p.sigma_1
            th_a = th_a + da * (p.gamma_1 * h)
            gh = p.gamma_1 * h
            th_b = th_b * (1.0 - gh * p.sigma_1) + np.outer(y_b, (gs + gst * p.gamma_2) * gh)

        # The control (30)-(32) with the updated estimates.
        b_hat = y_a_t @ th_a
        det = float(_det3(b_hat))
        if recovering:
            q, q_over_det = 0.0, 0.0
        elif p.smooth_switch:
            z = det / p.w
            q = -math.expm1(-(z * z))
            q_over_det = 0.0 if det == 0.0 or not math.isfinite(q) else q / det
        else:
            q = 1.0
            q_over_det = 1.0 / det if det != 0.0 else math.inf
        eta_hat = th_b.T @ y_b
        eta_psi = eta_hat + psi
        v = big_g * s * p.k_s + eta_psi
        u_a = -(_adjugate(b_hat) @ v) * q_over_det
        gmax = float(np.abs(g_inv).max())
        den = dt * p.b_max * gmax * gmax
        cap = 1.0 / den if den > 0.0 and math.isfinite(den) else math.inf
        ns = float(np.linalg.norm(s))
        den = ns if ns > p.boundary_layer else p.boundary_layer
        robust = float(np.linalg.norm(g_inv * eta_psi))
        k = (p.k_s + (robust / den if den > 0.0 else 0.0)) / p.g_o
        k = min(k, cap)
        u_s = -(h_mat @ (g_inv * s)) * k * (1.0 - q)
        u = u_a + u_s
        peak = float(np.abs(u).max())
        if peak > p.u_max:
            kappa = p.u_max / peak
            i = int(np.argmax(np.abs(u)))
            sign = -1.0 if u[i] < 0.0 else 1.0
            u = np.clip(u * kappa, -p.u_max, p.u_max)
            u[i] = sign * p.u_max  # the peak wheel at the limit exactly, as the core
            saturated = True
        else:
            kappa = 1.0
            saturated = False

        out = NumpyOutput(u, u_a, u_s, q, s, eps, e, rho, det, s_hat, eta_hat, dt, saturated, violated)
        q_u_a_new = u_a * kappa
        for name in ("u", "u_a", "u_s", "switch", "s", "eps", "e", "rho", "det", "s_hat", "eta_hat"):
            if not np.isfinite(getattr(out, name)).all():
                raise ValueError(f"inputs are finite but too large: computed `{name}` overflowed")
        if not (np.isfinite(th_a).all() and np.isfinite(th_b).all() and np.isfinite(q_u_a_new).all()):
            raise ValueError("inputs are finite but too large: computed `estimates` overflowed")
        self.theta_a_hat, self.theta_b_hat, self.s_hat = th_a, th_b, s_hat
        self.u_prev, self.q_u_a_prev = u, q_u_a_new
        self.t_prev, self.t_0 = t, t_0
        self.steps += 1
        return out


class NumpyBank:
    """N controllers with one set of parameters, stepped together in numpy.

    ``step(t, xi, ...)`` takes a scalar t and (N, 3) arrays. A row whose inputs are not
    finite, or whose result overflows, is left unchanged and reported in ``ok``
    (its outputs NaN), as ``omrctl.ControllerBank`` does.
    """

    def __init__(self, params: Any, n: int) -> None:
        self.p = _Gains(params)
        if not self.p.implicit or not (self.p.prescribed_performance and self.p.smooth_switch):
            # (the recovery guard, on or off, is implemented)
            raise NotImplementedError("NumpyBank implements the default law only")
        self.n = int(n)
        p = self.p
        self.theta_a_hat: F64 = np.repeat(p.theta_a_hat_0[None], self.n, axis=0)  # (N, 6, 3)
        self.theta_b_hat: F64 = np.repeat(p.theta_b_hat_0[None], self.n, axis=0)  # (N, 45, 3)
        self.s_hat: F64 = np.zeros((self.n, 3))
        self.u_prev: F64 = np.zeros((self.n, 3))
        self.q_u_a_prev: F64 = np.zeros((self.n, 3))
        self.t_prev: F64 = np.zeros(self.n)
        self.t_0: F64 = np.zeros(self.n)
        self.steps: npt.NDArray[np.int64] = np.zeros(self.n, dtype=np.int64)
        self.ok: npt.NDArray[np.bool_] = np.ones(self.n, dtype=bool)

    def step(self, t: float, xi: F64, xi_dot: F64, xi_d: F64, xi_d_dot: F64, xi_d_ddot: F64) -> NumpyOutput:
        p = self.p
        n = self.n
        tt = np.broadcast_to(np.asarray(t, dtype=np.float64), (n,))
        xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot = (
            np.asarray(v, dtype=np.float64).reshape(n, 3) for v in (xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot)
        )
        good = (
            np.isfinite(tt)
            & np.isfinite(xi).all(1)
            & np.isfinite(xi_dot).all(1)
            & np.isfinite(xi_d).all(1)
            & np.isfinite(xi_d_dot).all(1)
            & np.isfinite(xi_d_ddot).all(1)
        )
        first = self.steps == 0
        good &= first | (tt > self.t_prev)
        t_0 = np.where(first, tt, self.t_0)
        dt = np.where(first, 0.0, tt - self.t_prev)

        e = xi - xi_d
        e_dot = xi_dot - xi_d_dot
        lam = p.lambda_s
        rho, rho_dot, rho_ddot, x, over, x_dot = _funnel(p, (tt - t_0)[:, None], e, e_dot)
        violated = over.any(axis=1)
        g = 1.0 - x * x
        eps = np.arctanh(x)
        s_funnel = x_dot / g + lam * eps
        s = s_funnel
        big_g = rho * g
        psi = -xi_d_ddot + rho * (2.0 * x * x_dot * x_dot / g + lam * x_dot) - 2.0 * x_dot * rho_dot - x * rho_ddot
        # Recovery guard (D8), row by row: see Controller.step above.
        recovering: npt.NDArray[np.bool_] = np.asarray(violated & p.recovery)
        frozen = recovering | (
            p.recovery & ((np.abs(x).max(axis=1) >= p.x_freeze) | (np.abs(self.u_prev).max(axis=1) >= p.u_max))
        )
        rc = recovering[:, None]
        eps = np.where(rc, e, eps)
        s = np.where(rc, e_dot + e * lam, s)
        big_g = np.where(rc, 1.0, big_g)
        psi = np.where(rc, e_dot * lam - xi_d_ddot, psi)
        g_inv = 1.0 / big_g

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

        # Implicit adaptation, every row (first-step rows are overwritten below).
        h = dt
        c = 1.0 / (1.0 + h * p.gamma_1 * p.sigma_1)
        kap = c * h * p.gamma_1 * p.gamma_2
        u_prev, q_u_a = self.u_prev, self.q_u_a_prev
        gs = g_inv * s
        y_a_gs = np.einsum("nij,ni->nj", y_a_t, gs)  # Y_a G⁻¹ s, (N, 6)
        hg = (h * p.gamma_1)[:, None, None]
        bar_a = (self.theta_a_hat + (y_a_gs[:, :, None] * (q_u_a + u_prev * p.gamma_2)[:, None, :]) * hg) * c[
            :, None, None
        ]
        fb = (h * p.gamma_1 * (1.0 + p.gamma_2))[:, None]
        bar_b = (self.theta_b_hat + y_b[:, :, None] * (gs * fb)[:, None, :]) * c[:, None, None]
        pred = (
            np.einsum("nij,nj->ni", y_a_t, np.einsum("njk,nk->nj", bar_a, u_prev))
            + np.einsum("nbi,nb->ni", bar_b, y_b)
            + psi
        )
        rhs = self.s_hat + (g_inv * pred + s * p.beta) * h[:, None]
        dmat = (
            np.einsum("nij,nkj->nik", y_a_t, y_a_t) * (u_prev * u_prev).sum(1)[:, None, None]
            + np.eye(3) * (y_b * y_b).sum(1)[:, None, None]
        )
        a = (
            np.eye(3) * (1.0 + h * p.beta)[:, None, None]
            + g_inv[:, :, None] * dmat * g_inv[:, None, :] * (h * kap)[:, None, None]
        )
        s_hat = _cholesky_solve(a, rhs)
        gsh = g_inv * s_hat
        th_a = bar_a - np.einsum("nij,ni->nj", y_a_t, gsh)[:, :, None] * (u_prev * kap[:, None])[:, None, :]
        th_b = bar_b - y_b[:, :, None] * (gsh * kap[:, None])[:, None, :]
        keep = first | frozen
        th_a = np.where(keep[:, None, None], self.theta_a_hat, th_a)
        th_b = np.where(keep[:, None, None], self.theta_b_hat, th_b)
        s_hat = np.where(keep[:, None], s_funnel, s_hat)

        b_hat = np.einsum("nij,njk->nik", y_a_t, th_a)
        det = _det3(b_hat)
        z = det / p.w
        q = -np.expm1(-(z * z))
        with np.errstate(divide="ignore", invalid="ignore"):
            q_over_det = np.where((det == 0.0) | ~np.isfinite(q), 0.0, q / det)
        q = np.where(recovering, 0.0, q)
        q_over_det = np.where(recovering, 0.0, q_over_det)
        eta_hat = np.einsum("nbi,nb->ni", th_b, y_b)
        eta_psi = eta_hat + psi
        v = big_g * s * p.k_s + eta_psi
        u_a = -np.einsum("nij,nj->ni", _adjugate(b_hat), v) * q_over_det[:, None]
        gmax = np.abs(g_inv).max(axis=1)
        den = dt * p.b_max * gmax * gmax
        with np.errstate(divide="ignore"):
            cap = np.where((den > 0.0) & np.isfinite(den), 1.0 / den, np.inf)
        ns = np.sqrt((s * s).sum(1))
        den = np.where(ns > p.boundary_layer, ns, p.boundary_layer)
        robust = np.sqrt(((g_inv * eta_psi) ** 2).sum(1))
        with np.errstate(divide="ignore", invalid="ignore"):
            k = (p.k_s + np.where(den > 0.0, robust / den, 0.0)) / p.g_o
        k = np.minimum(k, cap)
        u_s = (-np.einsum("nij,nj->ni", h_mat, g_inv * s) * k[:, None]) * (1.0 - q)[:, None]
        u = u_a + u_s
        peak = np.abs(u).max(axis=1)
        saturated = peak > p.u_max
        with np.errstate(divide="ignore", invalid="ignore"):
            kappa = np.where(saturated, p.u_max / peak, 1.0)
        limited = np.clip(u * kappa[:, None], -p.u_max, p.u_max)
        imax = np.argmax(np.abs(u), axis=1)
        rows = np.arange(n)
        limited[rows, imax] = np.where(u[rows, imax] < 0.0, -p.u_max, p.u_max)
        u = np.where(saturated[:, None], limited, u)

        out = NumpyOutput(u, u_a, u_s, q, s, eps, e, rho, det, s_hat, eta_hat, dt, saturated, violated)
        fin = good.copy()
        for arr in (u, u_a, u_s, s, eps, e, rho, s_hat, eta_hat):
            fin &= np.isfinite(arr).all(axis=1)
        fin &= np.isfinite(q) & np.isfinite(det)
        fin &= np.isfinite(th_a).all(axis=(1, 2)) & np.isfinite(th_b).all(axis=(1, 2))
        m = fin
        self.theta_a_hat = np.where(m[:, None, None], th_a, self.theta_a_hat)
        self.theta_b_hat = np.where(m[:, None, None], th_b, self.theta_b_hat)
        self.s_hat = np.where(m[:, None], s_hat, self.s_hat)
        self.u_prev = np.where(m[:, None], u, self.u_prev)
        self.q_u_a_prev = np.where(m[:, None], u_a * kappa[:, None], self.q_u_a_prev)
        self.t_prev = np.where(m, tt, self.t_prev)
        self.t_0 = np.where(m, t_0, self.t_0)
        self.steps = self.steps + m
        self.ok = m
        if not m.all():
            for name in ("u", "u_a", "u_s", "s", "eps", "e", "rho", "s_hat", "eta_hat"):
                arr = np.array(getattr(out, name))
                arr[~m] = np.nan
                setattr(out, name, arr)
        return out
