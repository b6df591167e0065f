"""Sampled-data closed loop: controller at a fixed rate, plant (11) between samples.

At each control instant ``t_k = k / rate_hz`` (k = 0..n, n = round(duration * rate_hz))
the loop reads the plant state (optionally through a noise model and a measurement
delay), evaluates the reference (xi_d, xi_d_dot, xi_d_ddot), calls
``controller.step(...)`` -- which evaluates the control law (30)-(32) and its
adaptive laws (35), (37) -- and applies the returned voltage u over
``[t_k, t_{k+1})`` with the plant's RK4 (zero-order hold).  The last sample,
at ``t_n = duration``, is recorded but its u is not applied.

The controller is duck-typed (see :class:`Controller` and :class:`StepOutput`); the
Rust-backed controller of the package and any Python object with the same ``step``
signature both work.  The controller is used as given (it is not reset).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from .metrics import Metrics, compute_metrics
from .plant import DelayLine, Disturbance, Plant, PlantParams, Vec3, Vec3Like
from .progress import Progress
from .references import Circle, Reference

__all__ = [
    "StepOutput",
    "Controller",
    "NoiseModel",
    "SimResult",
    "simulate",
]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

NoiseModel = Callable[[Vec3, Vec3], tuple[Vec3, Vec3]]
"""``noise(xi, xi_dot) -> (xi_measured, xi_dot_measured)``, e.g.
:class:`omrctl.plant.SensorNoise` or :class:`omrctl.plant.WheelSpeedNoise`."""


class StepOutput(Protocol):
    """What ``controller.step`` returns (attribute access only).

    Vectors are length-3 sequences of floats or numpy arrays.
    """

    @property
    def u(self) -> Vec3Like: ...  # applied wheel voltages (30), after saturation
    @property
    def u_a(self) -> Vec3Like: ...  # adaptive linearising part (27)/(31)
    @property
    def u_s(self) -> Vec3Like: ...  # sliding-mode part (31)
    @property
    def switch(self) -> float: ...  # smooth switching value varrho (32)
    @property
    def s(self) -> Vec3Like: ...  # error metric s (20)
    @property
    def eps(self) -> Vec3Like: ...  # transformed error epsilon (18)
    @property
    def e(self) -> Vec3Like: ...  # tracking error e (13) as seen by the controller
    @property
    def rho(self) -> Vec3Like: ...  # performance function rho (15)
    @property
    def det(self) -> float: ...  # det(Y_a^T theta_hat_a) of (32)
    @property
    def s_hat(self) -> Vec3Like: ...  # serial-parallel model state (35)
    @property
    def saturated(self) -> bool: ...  # voltage limit active
    @property
    def funnel_violated(self) -> bool: ...  # |e_i| >= rho_i for some i


class Controller(Protocol):
    """Duck type accepted by :func:`simulate`; it is passed tuples of 3 floats (any
    ``step`` accepting ``Sequence[float]`` or ``ArrayLike`` satisfies this)."""

    def step(
        self,
        t: float,
        xi: Vec3,
        xi_dot: Vec3,
        xi_d: Vec3,
        xi_d_dot: Vec3,
        xi_d_ddot: Vec3,
    ) -> StepOutput: ...


_VEC_FIELDS = ("u", "u_a", "u_s", "s", "eps", "e", "rho", "s_hat")
_ARRAY_FIELDS = (
    "t", "xi", "xi_dot", "xi_d", "xi_d_dot", "xi_d_ddot",
    "u", "u_a", "u_s", "switch", "s", "eps", "e", "rho", "det", "s_hat",
    "saturated", "funnel_violated",
)


@dataclass
class SimResult:
    """Recorded closed-loop run; arrays have n_samples rows.

    ``xi, xi_dot`` are the true plant states, ``xi_d*`` the reference; ``u ...
    funnel_violated`` are the controller outputs (``e`` as the controller computed
    it, from possibly noisy/delayed measurements).  ``metrics`` is computed from the
    true error ``xi - xi_d`` (see :attr:`tracking_error`), ``rho``, ``u`` and
    ``switch``.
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
    saturated: BoolArray
    funnel_violated: BoolArray
    metrics: Metrics
    rate_hz: float
    completed: bool = True
    wall_time: float = 0.0
    label: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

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
        arrays["meta_json"] = np.array(
            json.dumps(
                {
                    "rate_hz": self.rate_hz,
                    "completed": self.completed,
                    "wall_time": self.wall_time,
                    "label": self.label,
                    **self.meta,
                },
                default=str,
            )
        )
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
        completed = bool(meta.pop("completed"))
        wall = float(meta.pop("wall_time"))
        label = str(meta.pop("label"))
        return cls(
            **arrs,
            metrics=_metrics_of(arrs["t"], arrs["xi"] - arrs["xi_d"], arrs["rho"],
                                arrs["u"], arrs["switch"]),
            rate_hz=rate,
            completed=completed,
            wall_time=wall,
            label=label,
            meta=meta,
        )


def _metrics_of(
    t: FloatArray, e: FloatArray, rho: FloatArray, u: FloatArray, switch: FloatArray
) -> Metrics:
    if t.size < 2:  # a run that blew up at once: pad so metrics stay defined
        t = np.array([0.0, 1.0]) if t.size == 0 else np.array([t[0], t[0] + 1.0])
        nanv = np.full((2, 3), np.nan)
        return compute_metrics(t, nanv, nanv, nanv, np.full(2, np.nan))
    return compute_metrics(t, e, rho, u, switch)


def simulate(
    controller: Controller,
    *,
    reference: Reference = Circle(),
    plant: Plant | None = None,
    xi0: Vec3Like = (0.1, 0.1, 0.1),
    xi_dot0: Vec3Like = (0.0, 0.0, 0.0),
    duration: float = 20.0,
    rate_hz: float = 1000.0,
    progress: bool | None = None,
    disturbance: Disturbance | None = None,
    noise: NoiseModel | None = None,
    delay_steps: int = 0,
    stop_on_nonfinite: bool = True,
    label: str = "",
) -> SimResult:
    """Run the sampled closed loop and record every signal.

    Args:
        controller: object with ``step(t, xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot)``
            returning a :class:`StepOutput`; it receives tuples of floats.
        reference: trajectory (default: Section 4's circle).
        plant: the plant to drive; default ``Plant(PlantParams())`` with Section 4's h.
            It is reset to (xi0, xi_dot0) at t = 0.  If ``disturbance`` is given, a
            copy of it with that disturbance is driven instead.
        xi0, xi_dot0: initial pose and velocity.
        duration: simulated time [s].
        rate_hz: control rate [Hz]; u is held between samples (ZOH).
        progress: True forces a stderr progress bar, False silences it, None shows it
            on a TTY when the run is projected to take more than ~2 s.
        disturbance: external force ``d(t)`` added to (11).
        noise: measurement model ``(xi, xi_dot) -> (xi_m, xi_dot_m)``.
        delay_steps: the controller at t_k sees the measurement taken at
            ``t_{k - delay_steps}`` (the first one until then).
        stop_on_nonfinite: end the run at the first non-finite u or state
            (arrays are truncated; ``completed`` is False).
        label: name stored in the result (used in plot legends).
    """
    if not rate_hz > 0.0:
        raise ValueError("rate_hz must be positive")
    if not duration > 0.0:
        raise ValueError("duration must be positive")
    if delay_steps < 0:
        raise ValueError("delay_steps must be >= 0")
    if plant is None:
        plant = Plant(PlantParams(), disturbance=disturbance)
    elif disturbance is not None:
        plant = Plant(plant.params, h=plant.h, disturbance=disturbance, max_step=plant.max_step)
    plant.reset(xi0, xi_dot0, 0.0)

    dt = 1.0 / rate_hz
    n = int(round(duration * rate_hz))
    ns = n + 1
    xi_l: list[Vec3] = []
    xid_l: list[Vec3] = []
    ref_l: list[tuple[Vec3, Vec3, Vec3]] = []
    vecs = {name: np.empty((ns, 3)) for name in _VEC_FIELDS}
    U, UA, US, S, EPS, E, RHO, SHAT = (vecs[name] for name in _VEC_FIELDS)
    SW = np.empty(ns)
    DET = np.empty(ns)
    SAT = np.zeros(ns, dtype=np.bool_)
    FV = np.zeros(ns, dtype=np.bool_)

    step = controller.step
    adv = plant.advance
    ref = reference
    isfinite = math.isfinite
    line: DelayLine[tuple[Vec3, Vec3]] | None = (
        DelayLine(delay_steps) if delay_steps > 0 else None
    )
    bar = Progress(ns, enabled=progress)
    next_check = bar.next_check
    completed = True
    k_end = ns
    wall0 = time.perf_counter()

    for k in range(ns):
        t = k * dt
        xi = plant.xi
        xid = plant.xi_dot
        xi_l.append(xi)
        xid_l.append(xid)
        if noise is not None:
            xm, xdm = noise(xi, xid)
        else:
            xm, xdm = xi, xid
        if line is not None:
            xm, xdm = line.push((xm, xdm))
        r = ref(t)
        ref_l.append(r)
        out = step(t, xm, xdm, r[0], r[1], r[2])
        U[k] = out.u
        UA[k] = out.u_a
        US[k] = out.u_s
        S[k] = out.s
        EPS[k] = out.eps
        E[k] = out.e
        RHO[k] = out.rho
        SHAT[k] = out.s_hat
        SW[k] = out.switch
        DET[k] = out.det
        SAT[k] = out.saturated
        FV[k] = out.funnel_violated
        if k == n:
            break
        u = U[k].tolist()
        if stop_on_nonfinite and not isfinite(
            u[0] + u[1] + u[2] + xi[0] + xi[1] + xi[2] + xid[0] + xid[1] + xid[2]
        ):
            completed = False
            k_end = k + 1
            break
        adv(u, dt)
        if k >= next_check:
            bar.update(k)
            next_check = bar.next_check

    wall = time.perf_counter() - wall0
    bar.close(k_end)

    m = k_end
    t_arr = np.arange(m, dtype=np.float64) * dt
    xi_a = np.array(xi_l[:m], dtype=np.float64).reshape(m, 3)
    xid_a = np.array(xid_l[:m], dtype=np.float64).reshape(m, 3)
    refs = np.array(ref_l[:m], dtype=np.float64).reshape(m, 3, 3)
    xi_d = np.ascontiguousarray(refs[:, 0, :])
    trunc = slice(0, m)
    result = SimResult(
        t=t_arr,
        xi=xi_a,
        xi_dot=xid_a,
        xi_d=xi_d,
        xi_d_dot=np.ascontiguousarray(refs[:, 1, :]),
        xi_d_ddot=np.ascontiguousarray(refs[:, 2, :]),
        u=U[trunc],
        u_a=UA[trunc],
        u_s=US[trunc],
        switch=SW[trunc],
        s=S[trunc],
        eps=EPS[trunc],
        e=E[trunc],
        rho=RHO[trunc],
        det=DET[trunc],
        s_hat=SHAT[trunc],
        saturated=SAT[trunc],
        funnel_violated=FV[trunc],
        metrics=_metrics_of(t_arr, xi_a - xi_d, RHO[trunc], U[trunc], SW[trunc]),
        rate_hz=float(rate_hz),
        completed=completed,
        wall_time=wall,
        label=label,
        meta={
            "duration": float(duration),
            "xi0": [float(v) for v in xi0],
            "xi_dot0": [float(v) for v in xi_dot0],
            "delay_steps": int(delay_steps),
            "noise": noise is not None,
            "disturbance": disturbance is not None,
            "reference": repr(reference),
            "plant_params": repr(plant.params),
        },
    )
    return result
