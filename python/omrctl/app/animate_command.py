"""``omrctl animate``: its arguments and the command (a saved run, or a paper case run
on plant (11) or MuJoCo, drawn by :func:`omrctl.view.animate.animate`)."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ..core.defaults import RUN_SECONDS
from ..loop import SimResult
from ..view.animate import animate

__all__ = ["add_arguments", "run_command"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``omrctl animate`` (see :func:`run_command`)."""
    parser.add_argument(
        "result",
        nargs="?",
        default=None,
        help="a run saved with SimResult.to_npz; without it, a paper case is run first",
    )
    parser.add_argument("--case", type=int, choices=(1, 2), default=1, help="paper case to run (default 1)")
    parser.add_argument(
        "--plant",
        choices=("model", "mujoco"),
        default="model",
        help="plant for the run: the paper's model (11) or MuJoCo (needs omrctl[mujoco])",
    )
    parser.add_argument(
        "--duration", type=float, default=RUN_SECONDS, help=f"simulated seconds of the run (default {RUN_SECONDS:g})"
    )
    parser.add_argument("--out", default="run.gif", help="animation file, .gif or .mp4 (default run.gif)")
    parser.add_argument("--fps", type=float, default=12.0, help="frames per second (default 12)")
    parser.add_argument("--speed", type=float, default=1.0, help="simulated seconds per second of video (default 1)")
    parser.add_argument("--dpi", type=int, default=80, help="resolution (default 80)")
    parser.add_argument(
        "--render", default=None, help="with --plant mujoco: also write MuJoCo's own rendered clip to this .gif/.mp4"
    )
    parser.add_argument("--no-progress", action="store_true", help="never show a progress bar")


def run_command(args: argparse.Namespace) -> int:
    """``omrctl animate``: animate a saved run, or run paper case ``--case`` on
    ``--plant`` and animate it (and, for MuJoCo, ``--render`` its rendered clip)."""
    progress = False if args.no_progress else None
    for name in ("duration", "fps", "speed"):
        if not getattr(args, name) > 0:
            raise ValueError(f"--{name} must be > 0, got {getattr(args, name)!r}")
    if args.render is not None and (args.result is not None or args.plant != "mujoco"):
        raise ValueError("--render needs a MuJoCo run: --plant mujoco and no saved result")
    written = []
    if args.result is not None:
        result = SimResult.from_npz(args.result)
    else:
        from .._omrctl import Controller, Params
        from ..core.defaults import PAPER_XI0
        from ..loop import simulate

        plant: Any = None
        bank: Any = None
        if args.plant == "mujoco":
            from ..world.mujoco import MujocoPlant

            bank = MujocoPlant(record_every=1.0 / args.fps if args.render else None)
            plant = bank.single()
        result = simulate(
            Controller(Params.paper(case=args.case)),
            plant=plant,
            xi0=PAPER_XI0,
            duration=args.duration,
            progress=progress,
            label=f"Paper Case {args.case} on {'MuJoCo' if bank is not None else 'plant (11)'}",
        )
        if args.render is not None:
            from ..view.render import render_clip
            from ..world.references import Circle, sample_reference

            ref = sample_reference(Circle(), np.linspace(0.0, float(result.t[-1]), 400))[0]
            written.append(render_clip(bank, args.render, reference_xy=ref, fps=args.fps, progress=progress))
    written.insert(0, animate(result, args.out, fps=args.fps, speed=args.speed, dpi=args.dpi, progress=progress))
    print("wrote " + ", ".join(str(p) for p in written))
    return 0
