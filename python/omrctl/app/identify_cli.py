"""The command line of identification and logs: ``omrctl identify plan|fit`` and
``omrctl plot LOG`` (docs/cli.md, docs/identify.md)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

__all__ = ["add_identify_parser", "add_plot_parser", "run_identify", "run_plot", "model_toml"]


def _band(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--band: expected 'F_LO,F_HI' in Hz, got {text!r}") from None
    return lo, hi


def add_identify_parser(sub: Any) -> None:
    from ..studies.identify.plan import DEFAULT_MU, PlanSpec

    d = PlanSpec()
    ip = sub.add_parser("identify", help="identify the robot's constants: an excitation plan, then a fit to its log")
    ip.set_defaults(identify_help=ip.print_help)
    isub = ip.add_subparsers(dest="identify_command")
    p = isub.add_parser(
        "plan",
        help="write a safe excitation profile (per-wheel voltages) that `omrctl simulate --play` and the firmware play",
    )
    p.add_argument(
        "--params",
        default=None,
        metavar="FILE",
        help="the robot's [model] from a parameter file (default: the paper's robot)",
    )
    p.add_argument("--duration", type=float, default=d.duration, help=f"length in s (default {d.duration:g})")
    p.add_argument("--rate", type=float, default=d.rate_hz, help=f"sample rate in Hz (default {d.rate_hz:g})")
    p.add_argument("--band", type=_band, default=d.band, help="excited band F_LO,F_HI in Hz (default 0.2,3)")
    p.add_argument("--kind", choices=("multisine", "prbs"), default=d.kind, help=f"signal (default {d.kind})")
    p.add_argument("--radius", type=float, default=d.radius, help=f"workspace radius in m (default {d.radius:g})")
    p.add_argument(
        "--mu", type=float, default=DEFAULT_MU, help=f"floor friction coefficient assumed (default {DEFAULT_MU:g})"
    )
    p.add_argument(
        "--margin", type=float, default=d.margin, help=f"share of the traction limit used (default {d.margin:g})"
    )
    p.add_argument("--u-max", type=float, default=d.u_max, help=f"largest voltage in V (default {d.u_max:g})")
    p.add_argument("--seed", type=int, default=d.seed, help="seed of the phases or bits (default 0)")
    p.add_argument("--out", default="plan.csv", help="profile file, .csv or .npz (default plan.csv)")
    f = isub.add_parser(
        "fit", help="fit J, a_i, b_i of (11)-(12) to a log; prints a parameter file ([model]) to stdout"
    )
    f.add_argument("log", help="the log, .csv or .npz (docs/log-format.md)")
    f.add_argument("--r", type=float, required=True, help="wheel radius r in m")
    f.add_argument("--l", type=float, required=True, help="distance l from the centre to each wheel in m")
    f.add_argument(
        "--m", type=float, required=True, help="mass m in kg (weighed): the log fixes only ratios such as a_i / m"
    )
    f.add_argument("--window", type=float, default=0.5, help="integration window in s (default 0.5)")
    f.add_argument("--bootstrap", type=int, default=200, help="bootstrap resamples for the intervals (default 200)")
    f.add_argument("--seed", type=int, default=0, help="bootstrap seed (default 0)")
    f.add_argument("--figure", default=None, metavar="PNG", help="write the figure of measured against predicted")


def add_plot_parser(sub: Any) -> None:
    p = sub.add_parser(
        "plot", help="draw a log with the project's figures (path, errors in the funnel, voltages, switch)"
    )
    p.add_argument("log", help="the log, .csv or .npz (docs/log-format.md)")
    p.add_argument("--out", default="plots", help="output directory (default plots)")
    p.add_argument("--r", type=float, default=0.05, help="wheel radius for the odometry of a log without pose fixes")
    p.add_argument("--l", type=float, default=0.4, help="wheel distance for that odometry")
    p.add_argument("--dpi", type=int, default=110, help="figure resolution (default 110)")


def model_toml(res: Any, src: str) -> str:
    """The parameter file of a fit: the recommended preset on the identified ``[model]``,
    with the intervals, the condition number and the grip as comments."""
    from ..core.params_io import to_toml

    p = res.robot
    lines = [
        f"omrctl identify fit {src}: the recommended preset built on the identified robot.",
        "m, r and l are as given; J, a and b are fitted (95 % bootstrap intervals):",
    ]
    lines += [f"  {n} = {v:.6g}  [{res.ci[n][0]:.6g}, {res.ci[n][1]:.6g}]" for n, v in res.values().items()]
    lines.append(f"condition number {res.cond:.3g}; {res.windows} windows")
    lines += [f"WARNING: {w}" for w in res.warnings]
    if res.grip is not None:
        lines.append(res.grip.describe())
    model = {"m": p.m, "J": p.J, "r": p.r, "l": p.l, "a": list(p.a), "b": list(p.b)}
    return to_toml({"preset": "recommended", "case": 1, "model": model}, header="\n".join(lines))


def _plan(args: argparse.Namespace) -> int:
    from ..core.params_io import load_params
    from ..loop.log import write_profile
    from ..studies.identify.plan import PlanSpec, plan
    from ..world.plant import PlantParams

    robot = PlantParams.of(load_params(args.params).model) if args.params else PlantParams()
    spec = PlanSpec(
        duration=args.duration,
        rate_hz=args.rate,
        band=args.band,
        kind=args.kind,
        radius=args.radius,
        mu=args.mu,
        margin=args.margin,
        u_max=args.u_max,
        seed=args.seed,
    )
    t, u, rep = plan(robot, spec)
    meta = {
        "source": "omrctl identify plan",
        "signal": spec.kind,
        "band_hz": f"{spec.band[0]:g}-{spec.band[1]:g}",
        "amplitude_v": f"{rep.amplitude:.4g}",
        "mu": f"{spec.mu:g}",
        "force_limit_n": f"{rep.force_limit:.4g}",
        "max_force_n": f"{rep.max_force:.4g}",
        "radius_m": f"{spec.radius:g}",
        "max_radius_m": f"{rep.max_radius:.4g}",
    }
    path = write_profile(args.out, t, u, meta)
    print(
        f"wrote {path}: {spec.kind} over {spec.band[0]:g}-{spec.band[1]:g} Hz, "
        f"{spec.duration:g} s at {spec.rate_hz:g} Hz, amplitude {rep.amplitude:.3g} V; "
        f"on plant (11): wheel force <= {rep.max_force:.3g} N "
        f"(limit {rep.force_limit:.3g} N at mu = {spec.mu:g}), "
        f"radius <= {rep.max_radius:.3g} m (bound {spec.radius:g} m)"
    )
    return 0


def _fit(args: argparse.Namespace) -> int:
    from ..loop.log import read_log
    from ..studies.identify.fit import fit

    log = read_log(args.log)
    res = fit(
        log, r=args.r, l=args.l, m=args.m, window_s=args.window, bootstrap=args.bootstrap, seed=args.seed, src=args.log
    )
    for w in res.warnings:
        print(f"omrctl identify fit: warning: {w}", file=sys.stderr)
    if res.grip is not None:
        print(f"omrctl identify fit: {res.grip.describe()}", file=sys.stderr)
    if args.figure:
        from ..studies.identify.figures import plot_fit

        assert res.signals is not None
        plot_fit(log, res.signals, res.robot, args.figure, title=f"Identified model against {args.log}")
    sys.stdout.write(model_toml(res, args.log))
    return 0


def run_identify(args: argparse.Namespace) -> int:
    """``omrctl identify ...``; a bad log, file or option gets one line and status 2."""
    from ..core.params_io import ParamsFileError
    from ..loop.log import LogError

    try:
        if args.identify_command == "plan":
            return _plan(args)
        if args.identify_command == "fit":
            return _fit(args)
    except (LogError, ParamsFileError, ValueError, OSError) as exc:
        print(f"omrctl identify {args.identify_command}: {exc}", file=sys.stderr)
        return 2
    args.identify_help()
    return 2


def run_plot(args: argparse.Namespace) -> int:
    """``omrctl plot LOG``."""
    from ..loop.log import LogError, read_log

    try:
        from ..view.log_plot import plot_log

        paths = plot_log(read_log(args.log), args.out, r=args.r, l=args.l, dpi=args.dpi, title=args.log)
    except (LogError, OSError, ModuleNotFoundError) as exc:
        print(f"omrctl plot: {exc}", file=sys.stderr)
        return 2
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0
