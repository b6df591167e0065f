"""``omrctl plot LOG``: any log drawn with the project's figure set (:mod:`omrctl.view.plots`).

The log becomes a :class:`omrctl.loop.SimResult` (:func:`as_result`) and the project's own
figure functions draw it: the path against the reference (``trajectory.png``), the errors
inside the funnel when the log has a reference and ``rho`` (``errors.png``), the voltages
(``control.png``) and the switch when the log has it (``switch.png``).  The path is the
pose fixes, interpolated between fixes, or without fixes the encoders' odometry with the
gyro's heading (for the geometry r, l).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from ..core._typing import FloatArray
from ..loop import SimResult
from ..loop.log.format import Log
from ..loop.result import metrics_of

__all__ = ["as_result", "path_of", "plot_log"]


def path_of(log: Log, r: float, l: float) -> FloatArray:
    """The robot's pose (n, 3): the pose fixes interpolated, or the odometry."""
    mask = log.fix_mask()
    if log.pose is not None and mask.sum() >= 2:
        return np.stack([np.interp(log.t, log.t[mask], log.pose[mask, i]) for i in range(3)], axis=1)
    from ..loop.log.signals import signals_of

    sig = signals_of(log, r, l)
    v = np.nan_to_num(sig.xi_dot[:, 0:2])
    xy = np.concatenate([np.zeros((1, 2)), np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(log.t)[:, None], axis=0)])
    out: FloatArray = np.column_stack([xy, sig.theta])
    return out


def as_result(log: Log, *, r: float = 0.05, l: float = 0.4, label: str = "log") -> SimResult:
    """The log as a recorded run (NaN where the log has no such signal)."""
    n = log.n
    nan3 = np.full((n, 3), np.nan)
    xi = path_of(log, r, l)
    xi_d = log.reference if log.reference is not None else nan3
    fields: dict[str, npt.NDArray[Any]] = {}
    from ..loop.engine import OUTPUTS, VECTOR_OUTPUTS

    for name in OUTPUTS:
        if name == "u":
            continue
        default = nan3 if name in VECTOR_OUTPUTS else np.full(n, np.nan)
        fields[name] = np.asarray(log.outputs.get(name, default))
    for flag in ("saturated", "funnel_violated", "gain_capped"):
        fields[flag] = np.asarray(fields[flag]) > 0.5
    period = float(np.median(np.diff(log.t)))
    return SimResult(
        t=log.t,
        xi=xi,
        xi_dot=np.full((n, 3), np.nan),
        xi_d=xi_d,
        xi_d_dot=nan3,
        xi_d_ddot=nan3,
        u=log.u,
        metrics=metrics_of(log.t, xi - xi_d, fields["rho"], log.u, fields["switch"], period),
        rate_hz=1.0 / period,
        label=label,
        **fields,  # type: ignore[arg-type]
    )


def plot_log(
    log: Log, out: str | Path, *, r: float = 0.05, l: float = 0.4, dpi: int = 110, title: str = "log"
) -> list[Path]:
    """Writes the figures of the module docstring into ``out``; returns their paths."""
    from . import plots

    res = as_result(log, r=r, l=l, label=title)
    d = Path(out)
    paths = [
        plots.plot_trajectory(res, d / "trajectory.png", title=f"Path: {title}", dpi=dpi),
        plots.plot_control(res, d / "control.png", title=f"Voltages: {title}", dpi=dpi),
    ]
    if log.reference is not None and "rho" in log.outputs:
        paths.append(plots.plot_errors(res, d / "errors.png", title=f"Errors and funnel: {title}", dpi=dpi))
    if "switch" in log.outputs:
        paths.append(plots.plot_switch(res, d / "switch.png", title=rf"Switch $\varrho$: {title}", dpi=dpi))
    return paths
