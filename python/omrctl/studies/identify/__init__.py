"""System identification from a logged run: a safe excitation profile
(:mod:`.plan`), the fit of J, a_i, b_i of (11)-(12) (:mod:`.fit`), the grip seen in the
log (:mod:`.grip`) and the figure of measured against predicted (:mod:`.figures`);
docs/identify.md."""

from __future__ import annotations

from .fit import COND_WARN, NAMES, FitResult, check_fit_log, fit
from .grip import GripEstimate, estimate_grip
from .plan import DEFAULT_MU, PlanReport, PlanSpec, plan, simulate_profile, wheel_force_limit

__all__ = [
    "COND_WARN",
    "DEFAULT_MU",
    "FitResult",
    "GripEstimate",
    "NAMES",
    "PlanReport",
    "PlanSpec",
    "check_fit_log",
    "estimate_grip",
    "fit",
    "plan",
    "simulate_profile",
    "wheel_force_limit",
]
