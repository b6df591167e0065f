"""One recorded closed-loop run: :func:`simulate` and its :class:`SimResult`."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..core._typing import BoolArray, FloatArray, Vec3Like
from ..core.defaults import PAPER_XI0, TAIL_WINDOW
from ..core.progress import Progress
from ..world.plant import Plant, PlantParams
from ..world.references import Circle, Reference
from ..world.sensors import Delayed, NoiseModel, Noisy, Sensor
from .engine import OUTPUTS, run
from .metrics import Metrics, MetricsAccumulator
from .protocols import Controller, Disturbance
from .record import STATE_FIELDS, Recorder

__all__ = ["SimResult", "simulate", "metrics_of"]

_ARRAY_FIELDS = ("t", "xi", "xi_dot", "xi_d", "xi_d_dot", "xi_d_ddot", *OUTPUTS)


@dataclass
class SimResult:
    """Recorded closed-loop run; arrays have n_samples rows.

    ``xi, xi_dot`` are the true plant states, ``xi_d*`` the reference; ``u ...
    funnel_violated`` are the controller outputs (``e`` as the controller computed
    it, from possibly noisy/delayed measurements).  ``metrics`` is computed from the
    true error ``xi - xi_d`` (see :attr:`tracking_error`), ``rho``, ``u`` and
    ``switch``.  A run that stopped early has ``completed`` False and, if a step was
    rejected, the message in ``error``.
    """

    t: FloatArray
    xi: FloatArray
    xi_dot: FloatArray
    xi_d: FloatArray
    xi_d_dot: FloatArray
    xi_d_ddot: FloatArray
    u: FloatArray
    u_a: FloatArray
    u_s: FloatArray
    switch: FloatArray
    s: FloatArray
    eps: FloatArray
    e: FloatArray
    rho: FloatArray
    det: FloatArray
    s_hat: FloatArray
    eta_hat: FloatArray
    force_scale: FloatArray
    saturated: BoolArray
    traction_limited: BoolArray
    funnel_violated: BoolArray
    gain_capped: BoolArray
    metrics: Metrics
    rate_hz: float
    completed: bool = True
    wall_time: float = 0.0
    label: str = ""
    meta: dict[str, Any] = field(default_factory=dict)
    error: str | None = None

    @property
    def tracking_error(self) -> FloatArray:
        """True tracking error e = xi - xi_d (13), shape (n, 3)."""
        return self.xi - self.xi_d

    @property
    def n_samples(self) -> int:
        return int(self.t.size)

    def to_npz(self, path: str | Path) -> Path:
        """Write all arrays plus ``metrics`` / ``meta`` (as JSON strings) to ``path``."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, Any] = {name: getattr(self, name) for name in _ARRAY_FIELDS}
        arrays["metrics_json"] = np.array(json.dumps(self.metrics.to_dict()))
        head = {
            "rate_hz": self.rate_hz,
            "completed": self.completed,
            "wall_time": self.wall_time,
            "label": self.label,
            "error": self.error,
        }
        arrays["meta_json"] = np.array(json.dumps({**head, **self.meta}, default=str))
        with p.open("wb") as fh:
            np.savez_compressed(fh, **arrays)
        return p

    @classmethod
    def from_npz(cls, path: str | Path) -> SimResult:
        """Load a file written by :meth:`to_npz` (metrics are recomputed from arrays)."""
        with np.load(Path(path), allow_pickle=False) as z:
            arrs = {name: np.array(z[name]) for name in _ARRAY_FIELDS}
            meta = json.loads(str(z["meta_json"]))
        rate = float(meta.pop("rate_hz"))
        return cls(
            **arrs,
            metrics=metrics_of(
                arrs["t"], arrs["xi"] - arrs["xi_d"], arrs["rho"], arrs["u"], arrs["switch"], 1.0 / rate
            ),
            rate_hz=rate,
            completed=bool(meta.pop("completed")),
            wall_time=float(meta.pop("wall_time")),
            label=str(meta.pop("label")),
            error=meta.pop("error", None),
            meta=meta,
        )


def metrics_of(
    t: FloatArray,
    e: FloatArray,
    rho: FloatArray,
    u: FloatArray,
    switch: FloatArray,
    period: float,
    tail_window: float = TAIL_WINDOW,
) -> Metrics:
    """:class:`Metrics` of one recorded run at a fixed ``period``; a run that blew up at
    once (fewer than two samples) gets NaN figures."""
    if t.size < 2:
        t = np.array([0.0, 1.0]) if t.size == 0 else np.array([t[0], t[0] + 1.0])
        nan3 = np.full((2, 3), np.nan)
        e, rho, u, switch, period = nan3, nan3, nan3, np.full(2, np.nan), 1.0
    acc = MetricsAccumulator(1, t_end=float(t[-1]), tail_window=tail_window)
    acc.update(t, e[:, None, :], rho[:, None, :], u[:, None, :], switch[:, None], dt=period)
    return acc.metrics(0)


def simulate(
    controller: Controller,
    *,
    reference: Reference = Circle(),
    plant: Any = None,
    xi0: Vec3Like = PAPER_XI0,
    xi_dot0: Vec3Like = (0.0, 0.0, 0.0),
    duration: float = 20.0,
    rate_hz: float = 1000.0,
    progress: bool | None = None,
    disturbance: Disturbance | None = None,
    noise: NoiseModel | None = None,
    delay_steps: int = 0,
    sensor: Sensor | None = None,
    stop_on_nonfinite: bool = True,
    label: str = "",
) -> SimResult:
    """Run the sampled closed loop (:mod:`omrctl.loop.engine`) and record every signal.

    Args:
        controller: object with ``step(t, xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot)``
            returning a :class:`~omrctl.loop.protocols.StepOutput`; from the default
            plant it receives tuples of floats.
        reference: trajectory (default: Section 4's circle).
        plant: the plant to drive: default ``Plant(PlantParams())`` with Section 4's h,
            or any one-row plant (:class:`~omrctl.loop.PlantLike`).  It is reset to
            (xi0, xi_dot0) at t = 0.  ``disturbance`` is attached to it.
        xi0, xi_dot0: initial pose and velocity.
        duration: simulated time [s].
        rate_hz: control rate [Hz]; u is held between samples (ZOH).
        progress: True forces a stderr progress bar, False silences it, None shows it
            on a TTY when the run is projected to take more than ~2 s.
        disturbance: external force ``d(t)`` added to (11).
        noise: measurement model ``(xi, xi_dot) -> (xi_m, xi_dot_m)``.
        delay_steps: the controller at t_k sees the measurement taken at
            ``t_{k - delay_steps}`` (the first one until then).
        sensor: a full sensor model ``measure(t, plant)`` (:mod:`omrctl.world.sensors`),
            applied before ``noise`` and ``delay_steps``.
        stop_on_nonfinite: end the run at the first non-finite u or state, or at a
            rejected step (arrays are truncated; ``completed`` is False).
        label: name stored in the result (used in plot legends).
    """
    if delay_steps < 0:
        raise ValueError("delay_steps must be >= 0")
    d: Any = disturbance  # the scalar plant's d(t) gives a 3-tuple
    if plant is None:
        plant = Plant(PlantParams(), disturbance=d)
    elif disturbance is not None:
        if isinstance(plant, Plant):  # a copy with the disturbance; the caller's is left alone
            plant = Plant(plant.params, h=plant.h, disturbance=d, options=plant.options, max_step=plant.max_step)
        else:
            plant.disturbance = disturbance
    meas = sensor
    if noise is not None:
        meas = Noisy(noise) if meas is None else Noisy(noise, meas)
    if delay_steps > 0:
        meas = Delayed(delay_steps) if meas is None else Delayed(delay_steps, meas)
    rec = Recorder(STATE_FIELDS + OUTPUTS)
    n = round(duration * rate_hz) + 1
    bar = Progress(n, enabled=progress)
    done = [0]

    def tick(k: int) -> None:
        done[0] += k
        if done[0] >= bar.next_check:
            bar.update(done[0])

    wall0 = time.perf_counter()
    loop = run(
        controller,
        plant,
        reference,
        rate_hz=rate_hz,
        duration=duration,
        xi0=xi0,
        xi_dot0=xi_dot0,
        sensor=meas,
        observers=[rec],
        tick=tick,
        ticks=max(1, n // 50),
        stop_on_failure=stop_on_nonfinite,
    )
    wall = time.perf_counter() - wall0
    bar.close(loop.samples)
    a = rec.arrays()

    def row(name: str) -> Any:
        return np.ascontiguousarray(a[name][:, 0])

    t = a["t"]
    xi, ref, rho, u_plant = row("xi"), a["ref"], row("rho"), row("u_plant")
    return SimResult(
        t=t,
        xi=xi,
        xi_dot=row("xi_dot"),
        xi_d=np.ascontiguousarray(ref[:, 0]),
        xi_d_dot=np.ascontiguousarray(ref[:, 1]),
        xi_d_ddot=np.ascontiguousarray(ref[:, 2]),
        **{name: row(name) for name in OUTPUTS},
        metrics=metrics_of(t, xi - ref[:, 0], rho, u_plant, row("switch"), 1.0 / rate_hz),
        rate_hz=float(rate_hz),
        completed=loop.completed,
        wall_time=wall,
        label=label,
        error=loop.errors[0] if not loop.completed else None,
        meta={
            "duration": float(duration),
            "xi0": [float(v) for v in xi0],
            "xi_dot0": [float(v) for v in xi_dot0],
            "delay_steps": int(delay_steps),
            "noise": noise is not None,
            "disturbance": disturbance is not None,
            "reference": repr(reference),
            "plant_params": repr(getattr(plant, "params", None)),
        },
    )
