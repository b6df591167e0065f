"""The estimator's figures on MuJoCo (docs/estimator.md §7): the recommended preset at
1 kHz, 2048 counts/rev, gyro sigma 0.005 rad/s and bias 0.01 rad/s, pose fixes at 50 Hz
(2 mm, 2 mrad, 20 ms old), against the true-state run; Monte Carlo over ±30 % robots;
slip events; drift without fixes; the ablations.

    python -m omrctl.studies.estimation_study [--seconds 20] [--mc 4]
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from .._omrctl import Controller, Estimator, EstimatorParams, Params, RobotModel
from ..core._typing import FloatArray
from ..core.defaults import RUN_SECONDS
from ..loop import simulate
from ..world.estimation import EstimatedState, LastVoltage
from ..world.mujoco import MujocoPlant
from ..world.mujoco.model import DEFAULT_FLOOR_MU
from ..world.plant import PlantParams
from ..world.references import Circle, FigureEight, LineWithHeading
from ..world.sensors import EncoderCounts, PoseFixes, RateGyro, as_noise_model
from .eval.sensing import COUNTS_PER_REV, FIX_LATENCY, FIX_RATE_HZ, FIX_SIGMA, GYRO_BIAS, GYRO_SIGMA
from .mujoco_study import XI0

__all__ = ["Event", "run", "main"]


class Event(LastVoltage):
    """A MuJoCo row with a slip event over ``[t0, t1)``: ``"stall"`` brakes wheel
    ``wheel`` (0-based, as the counters; a joint damping of 100 N m s/rad, which MuJoCo's Euler step integrates
    implicitly, so the wheel all but stops), ``"low_mu"`` drops the floor's friction to
    ``mu`` (a low-friction patch met in time rather than in space)."""

    def __init__(self, single: Any, kind: str, t0: float, t1: float, wheel: int = 1, mu: float = 0.1) -> None:
        super().__init__(single)
        self.kind, self.t0, self.t1, self.wheel, self.mu = kind, t0, t1, wheel, mu
        m = single.bank.model(single.row)
        self._m = m
        self._dof = int(m.joint(f"wheel{wheel + 1}").dofadr[0])  # joints wheel1..wheel3
        self._floor = int(m.geom("floor").id)
        self._damp0 = float(m.dof_damping[self._dof])
        self._mu0 = float(m.geom_friction[self._floor, 0])

    def advance(self, u: Any, dt: float) -> None:
        on = self.t0 <= float(self.t) < self.t1
        if self.kind == "stall":
            self._m.dof_damping[self._dof] = 100.0 if on else self._damp0
        else:
            self._m.geom_friction[self._floor, 0] = self.mu if on else self._mu0
        super().advance(u, dt)


def _robot(draw: FloatArray | None) -> PlantParams:
    p = PlantParams()
    if draw is None:
        return p
    return PlantParams(m=p.m * draw[0], J=p.J * draw[1], r=p.r, l=p.l, a=tuple(np.asarray(p.a) * draw[2:5]), b=p.b)


def _controller(name: str, case: int, model: RobotModel) -> Any:
    if name == "recommended":
        return Controller(Params.recommended(case, model))
    if name == "paper":
        return Controller(Params.paper(case))
    if name == "pid":
        from ..loop.baselines import PID, PIDGains

        return PID(PIDGains.from_bandwidth(12.7))
    raise ValueError(f"controller must be 'recommended', 'paper' or 'pid', got {name!r}")


def run(
    case: int = 1,
    sensing: str = "fixes",
    seconds: float = RUN_SECONDS,
    draw: FloatArray | None = None,
    event: tuple[str, float, float] | None = None,
    seed: int = 0,
    controller: str = "recommended",
    reference: Any = None,
    grip: bool = False,
    **changes: Any,
) -> dict[str, Any]:
    """One closed-loop MuJoCo run; ``sensing`` is ``"true"``, ``"fixes"`` or ``"none"``
    (the estimator with or without pose fixes); ``controller`` ``"recommended"`` or
    ``"paper"`` (Case ``case``) or ``"pid"`` (the tuned PID baseline); ``changes`` go to
    the EstimatorParams.  ``grip``: the controller's model has the floor's μ
    (:data:`~omrctl.world.mujoco.model.DEFAULT_FLOOR_MU`), so the recommended preset has
    its traction limit and the start-of-run wheel spin does not happen; else Section 4's
    robot as printed (μ = ∞, no limit)."""
    model = RobotModel.paper().replace(mu=DEFAULT_FLOOR_MU) if grip else RobotModel.paper()
    bank = MujocoPlant(_robot(draw))
    single = bank.single()
    plant: Any = Event(single, event[0], event[1], event[2]) if event else LastVoltage(single)
    sens = None
    if sensing != "true":
        est = Estimator(EstimatorParams(pose_0=list(XI0), **changes), model)
        fixes = PoseFixes(FIX_RATE_HZ, FIX_LATENCY, FIX_SIGMA, seed=seed + 2) if sensing == "fixes" else None
        gyro = RateGyro(GYRO_SIGMA, GYRO_BIAS, seed=seed + 1)
        sens = EstimatedState(est, EncoderCounts(COUNTS_PER_REV), gyro, fixes)
    ctrl = _controller(controller, case, model)
    noise = as_noise_model(sens, plant) if sens is not None else None
    ref = reference if reference is not None else Circle()
    res = simulate(ctrl, reference=ref, plant=plant, xi0=XI0, duration=seconds, noise=noise, progress=False)
    m = res.metrics
    out: dict[str, Any] = {
        "held": bool(m.funnel_held),
        "max_ratio": [float(x) for x in m.max_ratio],
        "tail_max_e": [float(x) for x in m.tail_max_abs_e],
        "tail_chatter": float(max(m.tail_chattering_index)),
    }
    if sens is not None and sens.log is not None:
        a = sens.log.arrays()
        verr = np.linalg.norm((a["xi_dot"] - a["xi_dot_true"])[:, :2], axis=1)
        out["vel_err_rms"] = float(np.sqrt(np.mean(verr[100:] ** 2)))
        out["pose_err_end"] = [float(x) for x in (a["xi"][-1] - a["xi_true"][-1])]
        out["bias_end"] = float(a["gyro_bias"][-1])
        out["fixes"] = [sens.log.fixes_accepted, sens.log.fixes_rejected]
        flags = a["slipping"]
        out["flagged_share"] = float(flags.any(axis=1).mean())
        if event is not None:
            t = a["t"]
            on = (t >= event[1]) & (t < event[2])
            hit = np.flatnonzero(on & flags[:, 1])
            out["flag_delay_ms"] = float((t[hit[0]] - event[1]) * 1e3) if hit.size else None
            out["vel_err_event"] = float(verr[on].max())
            off = t < event[1]
            out["flagged_share_before"] = float(flags[off & (t > 0.5)].any(axis=1).mean())
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=RUN_SECONDS)
    ap.add_argument("--mc", type=int, default=4, help="Monte Carlo robots per case")
    sections = "nominal, controllers, scenarios, mc, events, ablations, grip"
    ap.add_argument("--only", default="", help=f"comma list of sections ({sections})")
    args = ap.parse_args(argv)
    only = set(args.only.split(",")) if args.only else None

    def show(name: str, r: dict[str, Any]) -> None:
        print(f"{name}: {json.dumps(r)}", flush=True)

    t0 = time.perf_counter()
    if only is None or "nominal" in only:
        for case in (1, 2):
            for sensing in ("true", "fixes", "none"):
                show(f"case {case}, {sensing}", run(case, sensing, args.seconds))
    if only is None or "controllers" in only:
        for ctrl, case in (("paper", 1), ("paper", 2), ("pid", 1)):
            for sensing in ("true", "fixes"):
                show(f"{ctrl} case {case}, {sensing}", run(case, sensing, args.seconds, controller=ctrl))
    scenarios = {
        "Case 1 circle": (1, Circle()),
        "Case 2 circle": (2, Circle()),
        "figure-eight": (1, FigureEight()),
        "line + heading change": (1, LineWithHeading()),
    }
    if only is None or "scenarios" in only:
        for name, (case, ref) in list(scenarios.items())[2:]:
            for sensing in ("true", "fixes"):
                show(f"{name}, {sensing}", run(case, sensing, args.seconds, reference=ref))
    if only is None or "mc" in only:
        rng = np.random.default_rng(2026)
        for name, (case, ref) in scenarios.items():
            held = 0
            for k in range(args.mc):
                draw = rng.uniform(0.7, 1.3, 5)
                r = run(case, "fixes", args.seconds, draw=draw, seed=10 + k, reference=ref)
                held += r["held"]
                show(f"{name}, MC {k}, draw {np.round(draw, 3).tolist()}", r)
            print(f"{name}: funnel held in {held}/{args.mc} Monte Carlo runs", flush=True)
    if only is None or "events" in only:
        for ev in (("stall", 5.0, 6.0), ("low_mu", 5.0, 6.0)):
            show(f"event {ev[0]}", run(1, "fixes", 10.0, event=ev))
            show(f"event {ev[0]}, slip detector off", run(1, "fixes", 10.0, event=ev, slip_detector=False))
    if only is None or "ablations" in only:
        ablations: dict[str, dict[str, Any]] = {
            "model predictor off": {"model_predictor": False},
            "gyro off": {"use_gyro": False},
            "latency compensation off": {"latency_compensation": False},
        }
        for name, ch in ablations.items():
            show(f"ablation {name}, fixes", run(1, "fixes", 10.0, **ch))
            show(f"ablation {name}, no fixes", run(1, "none", 10.0, **ch))
    if only is None or "grip" in only:
        _grip(args.seconds, args.mc, show)
    print(f"wall {time.perf_counter() - t0:.0f} s", flush=True)


LOW_NOISE: dict[str, Any] = {"accel_noise": 0.02, "output_tau": 1.0}
"""The process-noise variant of the ``grip`` section (docs/estimator.md §7.7)."""


def _grip(seconds: float, mc: int, show: Callable[[str, dict[str, Any]], None]) -> None:
    """The ``grip`` section: the recommended preset with the traction limit (the model's μ
    the floor's), at the default process noise and at :data:`LOW_NOISE`, nominal and over
    ``mc`` ±30 % robots per case (the same draws for both)."""
    variants: tuple[tuple[str, dict[str, Any]], ...] = (("default noise", {}), ("low noise", LOW_NOISE))
    for name, ch in variants:
        for case in (1, 2):
            for sensing in ("true", "fixes", "none"):
                if sensing == "true" and ch:
                    continue
                show(f"grip, {name}, case {case}, {sensing}", run(case, sensing, seconds, grip=True, **ch))
        if name == "low noise":
            show(f"grip, {name}, paper case 2, fixes", run(2, "fixes", seconds, controller="paper", **ch))
        rng = np.random.default_rng(2026)
        for case in (1, 2):
            held = 0
            for k in range(mc):
                draw = rng.uniform(0.7, 1.3, 5)
                r = run(case, "fixes", seconds, draw=draw, seed=10 + k, grip=True, **ch)
                held += r["held"]
                show(f"grip, {name}, case {case}, MC {k}", r)
            print(f"grip, {name}, case {case}: funnel held in {held}/{mc} Monte Carlo runs", flush=True)


if __name__ == "__main__":
    main()
