"""A dummy controller for the closed-loop tests: computed-torque PD with its own funnel
check, in the controller's step protocol (shared by tests/loop/test_result.py,
tests/core/test_progress.py and tests/view/test_plots.py)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from omrctl.world.plant import PHI, PlantParams, Vec3


@dataclass
class DummyOut:
    u: Vec3
    u_a: Vec3
    u_s: Vec3
    switch: float
    s: Vec3
    eps: Vec3
    e: Vec3
    rho: Vec3
    det: float
    s_hat: Vec3
    eta_hat: Vec3
    saturated: bool
    funnel_violated: bool
    gain_capped: bool
    force_scale: float = 1.0
    traction_limited: bool = False


class ComputedTorquePD:
    """World-frame PD plus model feed-forward, mapped to voltages through H^-T.

    Wanted generalised force F = M (xi_d_ddot - kp e - kd e_dot) + r^-2 H^T I_b H xi_dot
    (h is ignored); wheel forces f = H^-T F from (7); voltages u_i = (r f_i + b_i w_i)/a_i
    from (9)-(10).  rho follows (15) with Case 1's constants so the funnel is checked.
    """

    def __init__(
        self, p: PlantParams | None = None, kp: float = 25.0, kd: float = 10.0, nan_after: float | None = None
    ) -> None:
        self.p = p if p is not None else PlantParams()
        self.kp, self.kd = kp, kd
        self.nan_after = nan_after
        self.seen: list[tuple[Vec3, Vec3]] = []

    def step(self, t: float, xi: Vec3, xi_dot: Vec3, xi_d: Vec3, xi_d_dot: Vec3, xi_d_ddot: Vec3) -> DummyOut:
        p = self.p
        self.seen.append((xi, xi_dot))
        e = (xi[0] - xi_d[0], xi[1] - xi_d[1], xi[2] - xi_d[2])
        ed = (xi_dot[0] - xi_d_dot[0], xi_dot[1] - xi_d_dot[1], xi_dot[2] - xi_d_dot[2])
        acc = [xi_d_ddot[i] - self.kp * e[i] - self.kd * ed[i] for i in range(3)]
        F = (p.m * acc[0], p.m * acc[1], p.J * acc[2])
        u = []
        for i, ph in enumerate(PHI):
            s, c = math.sin(xi[2] + ph), math.cos(xi[2] + ph)
            f = (2.0 / 3.0) * (-s * F[0] + c * F[1] + F[2] / (2.0 * p.l))
            om = (-s * xi_dot[0] + c * xi_dot[1] + p.l * xi_dot[2]) / p.r
            u.append((p.r * f + p.b[i] * om) / p.a[i])
        if self.nan_after is not None and t > self.nan_after:
            u[1] = float("nan")
        r = 0.45 * math.exp(-0.5 * t) + 0.05
        rho = (r, r, r)
        viol = any(abs(x) >= r for x in e)
        uu = (u[0], u[1], u[2])
        z = (0.0, 0.0, 0.0)
        return DummyOut(uu, uu, z, 1.0, ed, e, e, rho, 4.0, z, z, False, viol, False)
