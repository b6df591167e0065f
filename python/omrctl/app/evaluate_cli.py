"""``omrctl evaluate``: its arguments and its run (the evaluation is
:mod:`omrctl.studies.eval`)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

__all__ = ["add_arguments", "run_command"]


def add_arguments(e: argparse.ArgumentParser) -> None:
    """The arguments of ``omrctl evaluate``."""
    e.add_argument(
        "--quick", action="store_true", help="reduced counts and durations (the pipeline check, a few minutes)"
    )
    e.add_argument(
        "--out",
        default=None,
        help="Markdown report to write, or a folder (existing, or ending in /) for its EVALUATION.md; plots "
        "and results.json go to evaluation/ beside it "
        "(default: docs/EVALUATION.md, or out/evaluation-quick/EVALUATION.md with --quick)",
    )
    e.add_argument(
        "--runs",
        type=int,
        default=None,
        metavar="N",
        help="Monte Carlo runs per main, 200 Hz and harder-plant job (default 200, 20 with --quick); the rate "
        "and push sweeps get max(4, N // 4); the report says it is reduced",
    )
    e.add_argument(
        "--mujoco-runs",
        type=int,
        default=None,
        metavar="N",
        help="runs per MuJoCo and sensing job (default 8, 2 with --quick)",
    )
    e.add_argument(
        "--only",
        default=None,
        metavar="GROUPS",
        help="run only these groups of jobs, comma-separated (main, sweep, push, plant, lowrate, mujoco, "
        "sensing, traction, size); the report has their sections only "
        "(default --out: out/evaluation-<groups>/EVALUATION.md)",
    )
    e.add_argument("--workers", type=int, default=None, help="worker processes (default: one per CPU)")
    e.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run the jobs on the Dask distributed cluster at ADDRESS (e.g. tcp://host:8786) instead of "
        "local processes; needs the extra: pip install 'omrctl[distributed]'",
    )
    e.add_argument("--dpi", type=int, default=110, help="plot resolution (default 110)")
    e.add_argument("--no-progress", action="store_true", help="never show a progress bar")


def run_command(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    """Runs ``omrctl evaluate``; returns the exit status."""
    from ..core.progress import format_seconds
    from ..studies.eval import SuiteConfig, evaluate, write_report
    from ..view._plotting import require_matplotlib

    if args.workers is not None and args.workers < 1:
        parser.error("--workers must be >= 1")
    if args.runs is not None and args.runs < 1:
        parser.error("--runs must be >= 1")
    try:
        require_matplotlib("omrctl evaluate (its report has plots)")
    except ModuleNotFoundError as exc:
        print(f"omrctl: {exc}", file=sys.stderr)
        return 2
    if args.mujoco_runs is not None and args.mujoco_runs < 1:
        parser.error("--mujoco-runs must be >= 1")
    config = SuiteConfig.quick() if args.quick else SuiteConfig.full()
    if args.only is not None:
        try:
            config = config.only(args.only)
        except ValueError as exc:
            parser.error(f"--only: {exc}")
    if args.runs is not None:
        config = config.with_runs(args.runs)
    if args.mujoco_runs is not None:
        config = config.with_mujoco_runs(args.mujoco_runs)
    if args.out:
        out = args.out
        if Path(out).is_dir() or out.endswith(("/", os.sep)):  # a folder: the report goes in it
            out = str(Path(out) / "EVALUATION.md")
    elif config.groups:
        out = f"out/evaluation-{'-'.join(config.groups)}{'-quick' if args.quick else ''}/EVALUATION.md"
    else:
        out = "out/evaluation-quick/EVALUATION.md" if args.quick else "docs/EVALUATION.md"
    progress = False if args.no_progress else None
    if args.scheduler is None:
        ev = evaluate(config, workers=args.workers, progress=progress)
    else:
        from ..studies.eval.distributed import connect

        try:
            client = connect(args.scheduler)
        except (ModuleNotFoundError, OSError, TimeoutError) as exc:
            print(f"omrctl: --scheduler {args.scheduler}: {exc}", file=sys.stderr)
            return 2
        with client:
            ev = evaluate(
                config, workers=sum(client.nthreads().values()), progress=progress, executor=client.get_executor()
            )
    paths = write_report(ev, out, dpi=args.dpi)
    print(f"{len(ev.results)} jobs in {format_seconds(ev.wall_time)} on {ev.workers} workers")
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0
