"""One closed-loop run with a fault, and its figures of merit."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..._omrctl import Controller, Params, Snapshot
from ...core._typing import BoolArray, FloatArray
from ...core.defaults import PAPER_XI0, RATE_HZ, TAIL_WINDOW
from ...loop import Loop, Recorder
from ...loop import run as run_loop
from ...world.plant import Plant, PlantParams
from ...world.references import Circle
from .hooks import Fault, HoldOnError

__all__ = ["XI0", "Trace", "FreezeAbove", "run", "summarise", "recovered", "identical", "verdict"]

XI0 = PAPER_XI0
"""The paper's start (:data:`omrctl.core.defaults.PAPER_XI0`)."""


@dataclass
class Trace:
    """A recorded run; arrays have one row per control sample (NaN after a failure)."""

    name: str
    title: str
    t: FloatArray
    e: FloatArray  # true tracking error ξ − ξ_d
    rho: FloatArray
    u: FloatArray  # commanded by the controller
    u_plant: FloatArray  # what the plant received
    switch: FloatArray
    det: FloatArray
    saturated: BoolArray
    theta_norm: FloatArray  # ‖ϑ̂_a‖_F, ‖ϑ̂_b‖_F entering every 10th sample's successor
    wall: float
    completed: bool
    fault: Fault = field(repr=False, default_factory=Fault)
    errors: list[tuple[float, str]] = field(default_factory=list)  # rejected steps (t, message)
    intact: bool = True  # every rejected step left the state bitwise unchanged
    missed: int = 0  # samples on which the controller was not stepped (held output)

    @property
    def ratio(self) -> FloatArray:
        out: FloatArray = np.abs(self.e) / self.rho
        return out


class FreezeAbove:
    """A controller whose estimates are put back after any step on which it saw
    max_i |e_i|/rho_i above ``threshold`` (the adaptation frozen near the funnel wall),
    through snapshot and restore; everything else is ``inner``'s."""

    def __init__(self, inner: Controller, threshold: float) -> None:
        self.inner = inner
        self.threshold = float(threshold)

    @property
    def params(self) -> Params:
        return self.inner.params

    def snapshot(self) -> Snapshot:
        return self.inner.snapshot()

    def restore(self, snap: Snapshot) -> None:
        self.inner.restore(snap)

    def step(self, t: float, *args: Any) -> Any:
        before = self.inner.snapshot()
        out = self.inner.step(t, *args)
        if float(np.max(np.abs(out.e) / out.rho)) > self.threshold:
            d = self.inner.snapshot().to_dict()
            b = before.to_dict()
            d["theta_a_hat"], d["theta_b_hat"] = b["theta_a_hat"], b["theta_b_hat"]
            del d["checksum"]  # an edited state: its old checksum no longer matches, by design
            self.inner.restore(Snapshot.from_dict(d))
        return out


def _norms(ctrl: Any) -> tuple[float, float]:
    d = ctrl.snapshot().to_dict()
    return float(np.linalg.norm(d["theta_a_hat"])), float(np.linalg.norm(d["theta_b_hat"]))


def _padded(a: Any, n: int, fill: Any) -> Any:
    out = np.full((n,) + a.shape[1:], fill, dtype=a.dtype)
    out[: a.shape[0]] = a
    return out


def run(
    fault: Fault | None = None,
    *,
    duration: float = 30.0,
    rate_hz: float = RATE_HZ,
    case: int = 1,
    params: Params | None = None,
    freeze_above: float | None = None,
) -> Trace:
    """One closed-loop run with ``fault`` on the Case ``case`` circle from :data:`XI0`
    (Rust controller, the scalar Python plant).  ``freeze_above`` wraps the controller in
    :class:`FreezeAbove`.  A rejected step holds the previous voltage
    (:class:`~omrctl.studies.faults.hooks.HoldOnError`, the firmware's policy) and the run goes on;
    the trace keeps the errors."""
    fault = fault if fault is not None else Fault()
    params = params if params is not None else Params.paper(case)
    inner: Any = Controller(params)
    if freeze_above is not None:
        inner = FreezeAbove(inner, freeze_above)
    plant, ctrl = fault.install(Plant(PlantParams(), disturbance=fault.disturbance()), HoldOnError(inner))
    n = round(duration * rate_hz) + 1
    theta = np.full((n, 2), np.nan)

    def on_step(k: int, t: float, loop: Loop) -> None:
        if k >= 1 and (k - 1) % 10 == 0:  # the estimates after step k - 1
            theta[k - 1] = _norms(loop.controller)
        fault.on_step(k, t, loop)

    rec = Recorder(("t", "xi", "ref", "u_plant", "u", "rho", "switch", "det", "saturated"))
    wall0 = time.perf_counter()
    loop = run_loop(
        ctrl,
        plant,
        Circle(),
        rate_hz=rate_hz,
        duration=duration,
        xi0=XI0,
        sensor=fault.sensor(),
        actuator=fault.actuate,
        on_step=on_step,
        observers=[rec],
    )
    wall = time.perf_counter() - wall0
    if loop.completed and (n - 1) % 10 == 0:
        theta[n - 1] = _norms(loop.controller)
    a = rec.arrays()
    m = a["t"].shape[0]
    row = {k: a[k][:, 0] for k in ("xi", "u_plant", "u", "rho", "switch", "det", "saturated")}
    e = row["xi"] - a["ref"][:, 0]
    ok = np.isfinite(row["u"]).all(axis=1) if not loop.completed else np.ones(m, dtype=np.bool_)
    e = np.where(ok[:, None], e, np.nan)  # the rejected step has no tracking sample
    return Trace(
        fault.name,
        fault.title,
        np.arange(n) / rate_hz,
        _padded(e, n, np.nan),
        _padded(row["rho"], n, np.nan),
        _padded(row["u"], n, np.nan),
        _padded(row["u_plant"], n, np.nan),
        _padded(row["switch"], n, np.nan),
        _padded(row["det"], n, np.nan),
        _padded(row["saturated"], n, False),
        theta,
        wall,
        loop.completed,
        fault,
        ctrl.errors,
        ctrl.intact,
        ctrl.missed,
    )


def summarise(tr: Trace, nominal: Trace, u_max: float, tail: float = TAIL_WINDOW) -> dict[str, Any]:
    """Peak |e|/rho after t_f, time outside the funnel, time to re-enter it for good, time
    to get back within 2x the nominal tracking error, the saturated share of the first
    2 s, the tail error (last ``tail`` s) against the nominal run's."""
    t = tr.t
    tf = tr.fault.t_f
    after = t >= tf
    ratio = tr.ratio.max(axis=1)
    abs_e = np.abs(tr.e).max(axis=1)
    nom_abs_e = np.abs(nominal.e).max(axis=1)
    steady = (nominal.t >= tf - 5.0) & (nominal.t < tf)
    band = 2.0 * float(nom_abs_e[steady].max())  # 2x the nominal error just before t_f
    out_mask = after & (ratio >= 1.0)
    dt = float(t[1] - t[0])
    reenter = float(t[np.flatnonzero(out_mask)[-1]] + dt - tf) if out_mask.any() else 0.0
    off = after & (abs_e > band)
    recover = float(t[np.flatnonzero(off)[-1]] + dt - tf) if off.any() else 0.0
    first2 = after & (t < tf + 2.0)
    tail_m = t >= t[-1] - tail
    return {
        "name": tr.name,
        "title": tr.title,
        "finite": bool(tr.completed and np.isfinite(tr.u).all() and np.isfinite(tr.e).all()),
        "u_ok": bool(np.abs(tr.u).max() <= u_max),
        "peak_ratio": float(np.max(ratio[after])),
        "peak_e": float(abs_e[after].max()),
        "time_outside": float(out_mask.sum() * dt),
        "reenter": reenter,
        "recover": recover,
        "band": band,
        "sat_share": float(tr.saturated[first2].mean()),
        "peak_u": float(np.abs(tr.u[first2]).max()),
        "tail_e": float(abs_e[tail_m].max()),
        "nominal_tail_e": float(nom_abs_e[tail_m].max()),
        "peak_switch": float(np.nanmax(tr.switch[after])),
        "theta_b_jump": float(np.nanmax(np.abs(tr.theta_norm[after, 1] - nominal.theta_norm[after, 1]))),
    }


def recovered(tr: Trace, s: dict[str, Any], tail: float = TAIL_WINDOW) -> bool:
    """Finite, back inside the funnel for the last ``tail`` s, and a tail error within
    1.5x the nominal run's."""
    return bool(
        s["finite"] and s["tail_e"] <= 1.5 * s["nominal_tail_e"] and (tr.ratio[tr.t >= tr.t[-1] - tail] < 1.0).all()
    )


def identical(a: Trace, b: Trace) -> bool:
    """Bitwise equality of every recorded signal."""
    return all(
        np.array_equal(getattr(a, f), getattr(b, f), equal_nan=True)
        for f in ("e", "rho", "u", "u_plant", "switch", "det", "saturated", "theta_norm")
    )


def verdict(s: dict[str, Any]) -> str:
    """The funnel's verdict: "funnel held" (never outside it after t_f), "recovered within
    X s" (back inside for good X s after t_f, and inside for the whole tail), or "not
    recovered"; prefixed by "clear error, state intact" when steps were rejected, and by
    "snapshot rejected, cold start" for a corrupted snapshot.  How close the tracking gets
    back to nominal is in the table's other columns."""
    inside_tail = s["reenter"] <= s["duration_after"] - s["tail"]
    if not s["finite"]:
        v = "**not finite**"
    elif s["time_outside"] == 0.0:
        v = "funnel held"
    elif inside_tail:
        v = f"recovered within {s['reenter']:.2f} s"
    else:
        v = "**not recovered**"
    pre = []
    if s["snapshot_rejected"]:
        pre.append("snapshot rejected, cold start")
    if s["rejected"]:
        pre.append("clear error, state intact" if s["intact"] else "**error changed the state**")
    return "; ".join(pre + [v])
