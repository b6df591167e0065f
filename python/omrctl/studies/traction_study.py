"""The traction limit on the MuJoCo robot: ``python -m omrctl.studies.traction_study``.

Runs the recommended preset at 12 V, with the model's mu equal to the floor's, over the
floor mu, motor lag and gear friction of :func:`omrctl.world.mujoco.model.engine_variants`, in
both cases; the same runs with the traction limit off (``f_max = inf``) and with the
paper preset; and the grip overestimated by 25 % (model mu = 1.25 x floor mu). Prints one
line per run and writes the figures as JSON (docs/mujoco.md, "Traction")."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .._omrctl import Controller, Params, RobotModel
from ..core.defaults import PAPER_XI0, RUN_SECONDS
from ..core.robots import size_axis
from ..loop import simulate
from ..world.mujoco.model import ModelOptions, engine_variants
from ..world.mujoco.plant import MujocoPlant

XI0 = PAPER_XI0


def run_one(params: Params, robot: RobotModel, options: ModelOptions, seconds: float) -> dict[str, Any]:
    """One 1 kHz run from the paper's start: funnel, tail, IAE, energy and the slip figures
    the MuJoCo plant tracks (:attr:`MujocoPlant.max_slip`, ``max_slip_late`` after the first
    second, ``slip_time`` with some wheel slipping by more than 10 % of its rim speed)."""
    bank = MujocoPlant(robot, options=options, track_slip=True)
    res = simulate(Controller(params), plant=bank.single(), xi0=XI0, duration=seconds, progress=False)
    m = res.metrics
    return {
        "funnel_held": bool(m.funnel_held),
        "max_ratio": float(max(m.max_ratio)),
        "tail": float(max(m.tail_max_abs_e)),
        "iae": float(sum(m.iae)),
        "energy": float(m.control_energy),
        "max_slip": float(bank.max_slip[0]),
        "max_slip_after_1s": float(bank.max_slip_late[0]),
        "slip_time": float(bank.slip_time[0]),
        "limited_share": float(np.mean(res.traction_limited)),
    }


def sizes(seconds: float) -> list[dict[str, Any]]:
    """The recommended preset on each robot of :func:`omrctl.core.robots.size_axis`, on
    MuJoCo with its own constants and floor (mu = 1), both cases."""
    rows = []
    for name, robot in size_axis().items():
        for case in (1, 2):
            r = {
                "robot": name,
                "case": case,
                **run_one(Params.recommended(case, robot), robot, ModelOptions(), seconds),
            }
            rows.append(r)
            print(json.dumps(r), flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=RUN_SECONDS)
    ap.add_argument("--out", type=Path, default=None, help="write the figures as JSON here")
    ap.add_argument("--sizes", action="store_true", help="run the robot-size axis instead")
    args = ap.parse_args(argv)
    if args.sizes:
        out = sizes(args.seconds)
        if args.out is not None:
            args.out.write_text(json.dumps(out, indent=1))
        return 0
    rows: list[dict[str, Any]] = []
    for name, opt in engine_variants().items():
        assert opt.mu is not None
        robot = RobotModel.paper().replace(mu=opt.mu)
        for case in (1, 2):
            rec = Params.recommended(case, robot)
            runs = {
                "recommended": rec,
                "recommended, f_max inf": rec.replace(f_max=math.inf),
                "paper": Params.paper(case),
            }
            for label, p in runs.items():
                r = {"variant": name, "case": case, "preset": label, **run_one(p, robot, opt, args.seconds)}
                rows.append(r)
                print(json.dumps(r), flush=True)
    for mu in (0.5, 1.0):
        robot = RobotModel.paper().replace(mu=1.25 * mu)
        for case in (1, 2):
            opt = ModelOptions(mu=mu)
            r = {
                "variant": f"floor mu {mu:g}, model mu {1.25 * mu:g}",
                "case": case,
                "preset": "recommended, grip overestimated 25 %",
                **run_one(Params.recommended(case, robot), robot, opt, args.seconds),
            }
            rows.append(r)
            print(json.dumps(r), flush=True)
    if args.out is not None:
        args.out.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
