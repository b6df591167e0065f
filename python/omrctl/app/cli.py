"""The ``omrctl`` command line (also ``python -m omrctl``)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from ..core.defaults import RATE_HZ, RUN_SECONDS

__all__ = ["main"]


def _rates(text: str) -> list[float]:
    try:
        rates = [float(x) for x in text.split(",") if x.strip()]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--rates: not a comma-separated list of numbers: {text!r}") from exc
    if any(r <= 0 for r in rates):
        raise argparse.ArgumentTypeError("--rates: every rate must be > 0 Hz")
    return rates


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="omrctl", description="Adaptive fuzzy sliding-mode control of omnidirectional robots."
    )
    p.add_argument("--version", action="store_true", help="print the version and exit")
    sub = p.add_subparsers(dest="command")
    r = sub.add_parser("reproduce", help="reproduce the paper's Figures 3-8 and print a metrics table")
    r.add_argument(
        "--out", default="out", help="output directory for fig3.png ... fig8.png and metrics.json (default: out)"
    )
    r.add_argument(
        "--rate", type=float, default=RATE_HZ, help=f"control rate of the figure runs in Hz (default {RATE_HZ:g})"
    )
    r.add_argument(
        "--rates",
        type=_rates,
        default=[200.0, 5000.0],
        help="further rates (Hz, comma-separated) checked for acceptance, no figures (default 200,5000; '' for none)",
    )
    r.add_argument("--duration", type=float, default=RUN_SECONDS, help=f"simulated seconds (default {RUN_SECONDS:g})")
    r.add_argument("--dpi", type=int, default=150, help="figure resolution (default 150)")
    r.add_argument("--no-progress", action="store_true", help="never show a progress bar")
    r.add_argument("--check", action="store_true", help="exit with status 1 if any acceptance check fails")
    from . import evaluate_cli

    evaluate_cli.add_arguments(
        sub.add_parser(
            "evaluate",
            help="compare the controller with baselines and ablations (Monte Carlo, disturbances, rate sweep)",
        )
    )
    _simulate_parser(sub)
    _params_parser(sub)
    from .identify_cli import add_identify_parser, add_plot_parser

    add_identify_parser(sub)
    add_plot_parser(sub)
    from .animate_command import add_arguments

    add_arguments(
        sub.add_parser("animate", help="animate a saved run (SimResult.to_npz), or run a paper case and animate it")
    )
    from . import fil_cli

    fil_cli.add_arguments(
        sub.add_parser(
            "fil",
            help="firmware in the loop: the firmware's control loop (QEMU or its x86 stand-in) closed through MuJoCo",
            description=fil_cli.__doc__,
        )
    )
    return p


def _simulate_parser(sub: Any) -> None:
    from ..core.params_io import PRESETS
    from .one_run import PLANTS

    s = sub.add_parser(
        "simulate",
        help="one closed-loop run with your own parameters: metrics.json, figures and an animation",
        description="Runs one closed loop on Section 4's circle from the paper's start and writes metrics.json, "
        "params.toml, result.npz, errors/control/switch/trajectory PNGs and run.gif into --out.",
    )
    s.add_argument("--params", default=None, metavar="FILE", help="parameter file, .toml or .json (docs/cli.md)")
    s.add_argument("--preset", choices=PRESETS, default=None, help="preset (default: the file's, else recommended)")
    s.add_argument("--case", type=int, choices=(1, 2), default=None, help="paper case (default: the file's, else 1)")
    s.add_argument("--plant", choices=PLANTS, default="model", help="the paper's model (11) or MuJoCo (default model)")
    s.add_argument("--rate", type=float, default=RATE_HZ, help=f"control rate in Hz (default {RATE_HZ:g})")
    s.add_argument("--duration", type=float, default=RUN_SECONDS, help=f"simulated seconds (default {RUN_SECONDS:g})")
    s.add_argument("--out", default="run", help="output directory (default: run)")
    s.add_argument("--dpi", type=int, default=110, help="figure resolution (default 110)")
    s.add_argument("--no-animation", action="store_true", help="skip run.gif")
    s.add_argument("--no-progress", action="store_true", help="never show a progress bar")
    s.add_argument("--check", action="store_true", help="exit with status 1 unless the run held its funnel")
    s.add_argument(
        "--play",
        default=None,
        metavar="FILE",
        help="open loop: play the voltages of a profile or log (omrctl identify plan) instead of the controller",
    )


def _params_parser(sub: Any) -> None:
    from ..core.params_io import FORMATS, PRESETS

    pp = sub.add_parser("params", help="write a parameter file from a preset, or check one")
    pp.set_defaults(params_help=pp.print_help)
    psub = pp.add_subparsers(dest="params_command")
    d = psub.add_parser("dump", help="print every parameter of a preset as TOML or JSON (to edit and pass back)")
    d.add_argument("--preset", choices=PRESETS, default="recommended", help="preset (default recommended)")
    d.add_argument("--case", type=int, choices=(1, 2), default=1, help="paper case (default 1)")
    d.add_argument("--format", choices=FORMATS, default="toml", help="output format (default toml)")
    c = psub.add_parser("check", help="validate a parameter file and print a one-line summary")
    c.add_argument("file", help="parameter file, .toml or .json")


def main(argv: Sequence[str] | None = None) -> int:
    """Runs the command line; returns the exit status."""
    parser = _parser()
    args = parser.parse_args(list(argv) if argv is not None else None)
    if args.version:
        from .._omrctl import __version__

        print(__version__)
        return 0
    if args.command == "reproduce":
        from ..studies.reproduce import format_table, reproduce
        from ..view._plotting import require_matplotlib

        try:
            require_matplotlib("omrctl reproduce (it draws the paper's figures)")
        except ModuleNotFoundError as exc:
            print(f"omrctl: {exc}", file=sys.stderr)
            return 2
        if args.duration <= 0:
            parser.error("--duration must be > 0")
        if args.rate <= 0:
            parser.error("--rate must be > 0")
        runs, figures = reproduce(
            args.out,
            rate_hz=args.rate,
            extra_rates=args.rates,
            duration=args.duration,
            progress=False if args.no_progress else None,
            dpi=args.dpi,
        )
        print(format_table(runs))
        print(f"\nwrote {', '.join(str(f) for f in figures)} and {args.out}/metrics.json")
        failed = [r for r in runs if not r.passed]
        for r in failed:
            bad = [k for k, ok in r.checks.items() if not ok]
            print(f"Case {r.case} at {r.rate_hz:g} Hz failed: {', '.join(bad)}", file=sys.stderr)
        return 1 if (failed and args.check) else 0
    if args.command == "evaluate":
        from .evaluate_cli import run_command as run_evaluate

        return run_evaluate(parser, args)
    if args.command == "simulate":
        return _simulate(parser, args)
    if args.command == "params":
        return _params(args)
    if args.command == "identify":
        from .identify_cli import run_identify

        return run_identify(args)
    if args.command == "plot":
        from .identify_cli import run_plot

        return run_plot(args)
    if args.command == "animate":
        from .animate_command import run_command

        try:
            return run_command(args)
        except (ValueError, RuntimeError, ImportError, OSError) as exc:
            print(f"omrctl animate: {exc}", file=sys.stderr)
            return 2
    if args.command == "fil":
        from .fil_cli import run_command as run_fil

        return run_fil(args)
    parser.print_help()
    return 2


def _params(args: argparse.Namespace) -> int:
    from ..core.params_io import ParamsFileError, dump_params, load_params, preset_file

    if args.params_command == "dump":
        sys.stdout.write(dump_params(preset_file(args.preset, args.case), args.format))
        return 0
    if args.params_command == "check":
        try:
            pf = load_params(args.file)
        except (ParamsFileError, OSError) as exc:
            print(f"omrctl: {exc}", file=sys.stderr)
            return 2
        print(f"{args.file}: ok: {pf.summary()}")
        return 0
    args.params_help()
    return 2


def _simulate(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    from ..core.params_io import ParamsFileError, load_params, preset_file
    from ..loop.log import LogError
    from ..view._plotting import require_matplotlib
    from .one_run import RunSettings, run_logged, write_outputs

    if not 0.0 < args.rate < float("inf"):
        parser.error("--rate must be > 0 and finite")
    if not 0.0 < args.duration < float("inf"):
        parser.error("--duration must be > 0 and finite")
    if args.dpi < 1:
        parser.error("--dpi must be >= 1")
    if round(args.duration * args.rate) < 1:  # the loop's sample count is this + 1
        parser.error(
            f"--duration {args.duration:g} s at --rate {args.rate:g} Hz gives fewer than two samples "
            "(the metrics need at least two)"
        )
    try:
        require_matplotlib("omrctl simulate (it draws the run's figures and animation)")
        if args.params is None:
            pf = preset_file(args.preset or "recommended", args.case or 1)
        else:
            pf = load_params(args.params, preset=args.preset, case=args.case)
        if 1.0 / args.rate > pf.params.dt_max:
            print(
                f"omrctl: --rate {args.rate:g} Hz samples every {1.0 / args.rate:g} s, beyond the parameters' "
                f"dt_max = {pf.params.dt_max:g} s: every step after the first would be rejected",
                file=sys.stderr,
            )
            return 2
        settings = RunSettings(pf, args.plant, args.rate, args.duration, args.play)
        progress = False if args.no_progress else None
        result, log = run_logged(settings, progress=progress)
    except (ParamsFileError, OSError, ImportError, LogError) as exc:
        print(f"omrctl: {exc}", file=sys.stderr)
        return 2
    try:
        paths = write_outputs(
            settings, result, args.out, animation=not args.no_animation, dpi=args.dpi, progress=progress, log=log
        )
    except OSError as exc:
        print(f"omrctl: cannot write into {args.out}: {exc}", file=sys.stderr)
        return 2
    if args.play is not None:
        print(f"{settings.label}: {float(result.t[-1]):g} s, max |u| {max(result.metrics.max_abs_u):.3g} V")
        print("wrote " + ", ".join(str(p) for p in paths))
        return 0 if result.completed else 1
    m = result.metrics
    held = bool(result.completed and m.finite and m.funnel_held)
    tail = ", ".join(f"{v:.3g}" for v in m.tail_max_abs_e)
    print(
        f"{settings.label}, {args.duration:g} s: funnel {'held' if held else 'NOT held'}, "
        f"tail max|e| ({tail}), energy {m.control_energy:.4g} V^2 s, switch > 0.5 for {100 * m.switch_share:.1f} %"
    )
    if not result.completed:
        print(f"the run stopped at t = {float(result.t[-1]):g} s: {result.error}", file=sys.stderr)
    print("wrote " + ", ".join(str(p) for p in paths))
    return 1 if (args.check and not held) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
