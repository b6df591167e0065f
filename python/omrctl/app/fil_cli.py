"""``omrctl fil`` (also ``scripts/fil``): one
firmware-in-the-loop run on MuJoCo, recorded into ``--out`` as ``omrctl simulate`` does,
with a verdict; exit status 0 only if the verdict passed."""

from __future__ import annotations

import argparse
import os
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..core.defaults import RATE_HZ, RUN_SECONDS
from ..studies.fil.driver import FilConfig, run_lockstep
from ..studies.fil.faults import FaultPlan, ResetKind
from ..studies.fil.link import Link, LinkError, free_port, qemu_argv, start_device
from ..studies.fil.wire import WireLog

__all__ = ["add_arguments", "main", "run_command"]

TARGETS = ("device", "qemu", "loopback")


def _stall(text: str) -> tuple[float, float]:
    start, _, length = text.partition(":")
    try:
        return float(start), float(length) if length else 0.2
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--stall: expected START[:LENGTH] in seconds, got {text!r}") from exc


def _reset(text: str) -> tuple[float, ResetKind]:
    at, _, kind = text.partition(":")
    kind = kind or "warm"
    if kind not in ("warm", "cold"):
        raise argparse.ArgumentTypeError(f"--reset: the kind must be warm or cold, got {kind!r}")
    try:
        return float(at), "warm" if kind == "warm" else "cold"
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--reset: expected TIME[:warm|cold], got {text!r}") from exc


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``omrctl fil``."""
    p.add_argument(
        "--target",
        choices=TARGETS,
        default="device",
        help="the firmware: the x86 stand-in over TCP (device), the QEMU board (qemu), or the Python model of "
        "the loop (loopback: the host side's own check, not the firmware) (default device)",
    )
    p.add_argument("--device-bin", default=os.environ.get("OMRCTL_FIL_DEVICE"), help="stand-in binary")
    p.add_argument(
        "--firmware",
        default=os.environ.get("OMRCTL_FIL_FIRMWARE"),
        metavar="ELF",
        help="the lockstep firmware for --target qemu (or OMRCTL_FIL_FIRMWARE)",
    )
    p.add_argument(
        "--qemu",
        default=os.environ.get("OMRCTL_FIL_QEMU"),
        metavar="CMD",
        help="instead of --firmware: a whole QEMU command line, {uart} and {monitor} standing for the ports",
    )
    p.add_argument(
        "--replay-tool", default=os.environ.get("OMRCTL_FIL_REPLAY"), help="the replay tool, run on wire.bin"
    )
    p.add_argument("--case", type=int, choices=(1, 2), default=1, help="paper case of the recommended preset")
    p.add_argument("--duration", type=float, default=RUN_SECONDS, help=f"robot seconds (default {RUN_SECONDS:g})")
    p.add_argument("--rate", type=float, default=RATE_HZ, help=f"control rate in Hz (default {RATE_HZ:g})")
    p.add_argument("--seed", type=int, default=0, help="seed of the sensor noise and of the faults")
    p.add_argument("--no-fixes", action="store_true", help="no pose fixes (encoders and gyro only)")
    p.add_argument(
        "--explicit-reference",
        action="store_true",
        help="send the reference in every SENSOR frame instead of the circle as a trajectory choice (SENSOR_TRAJ)",
    )
    p.add_argument(
        "--no-watchdog", action="store_true", help="ablation: the firmware's watchdog off (stand-in and loopback only)"
    )
    p.add_argument("--drop", type=float, default=0.0, help="share of SENSOR frames dropped (0.01 = 1 %%)")
    p.add_argument("--corrupt", type=float, default=0.0, help="share of SENSOR frames with one corrupted byte")
    p.add_argument("--stall", type=_stall, action="append", default=[], metavar="START[:LEN]", help="link stall")
    p.add_argument("--reset", type=_reset, action="append", default=[], metavar="TIME[:warm|cold]", help="reset")
    p.add_argument("--timeout", type=float, default=2.0, help="wall seconds to wait for one frame (default 2)")
    p.add_argument("--out", default="fil-run", help="output directory (default fil-run)")
    p.add_argument("--dpi", type=int, default=110, help="figure resolution (default 110)")
    p.add_argument("--no-animation", action="store_true", help="skip run.gif")
    p.add_argument("--no-figures", action="store_true", help="write metrics.json, result.npz and wire.bin only")
    p.add_argument("--no-progress", action="store_true", help="never show a progress bar")


def open_link(args: argparse.Namespace, config: FilConfig) -> Link:
    """The link of ``--target``."""
    if args.target == "loopback":
        from .. import _omrctl
        from ..studies.fil.driver import robot_model
        from ..studies.fil.loopback import LoopbackDevice, LoopbackLink

        est = _omrctl.EstimatorParams(counts_per_rev=config.counts_per_rev)
        dev = LoopbackDevice(
            config.params(), est, robot_model(), rate_hz=config.rate_hz, watchdog=not args.no_watchdog, case=config.case
        )
        return LoopbackLink(dev)
    if args.target == "device":
        if not args.device_bin:
            raise LinkError("--target device needs --device-bin (or OMRCTL_FIL_DEVICE)")
        port, monitor = free_port(), free_port()
        argv = [args.device_bin, "--listen", f"127.0.0.1:{port}", "--monitor", f"127.0.0.1:{monitor}"]
        argv += ["--case", str(config.case)] + (["--no-watchdog"] if args.no_watchdog else [])
        return start_device(argv, port, monitor_port=monitor, name="stand-in")
    uart, monitor = free_port(), free_port()
    if args.qemu:
        argv = [a.format(uart=uart, monitor=monitor) for a in shlex.split(args.qemu)]
    elif args.firmware:
        argv = qemu_argv(args.firmware, config.case, uart, monitor)
    else:
        raise LinkError("--target qemu needs --firmware ELF (or OMRCTL_FIL_FIRMWARE) or --qemu CMD")
    return start_device(argv, uart, monitor_port=monitor, name="qemu")


def _config(args: argparse.Namespace) -> FilConfig:
    plan = FaultPlan(
        drop=args.drop, corrupt=args.corrupt, stalls=tuple(args.stall), resets=tuple(args.reset), seed=args.seed
    )
    return FilConfig(
        case=args.case,
        duration=args.duration,
        rate_hz=args.rate,
        seed=args.seed,
        fix_rate_hz=0.0 if args.no_fixes else 50.0,
        timeout=args.timeout,
        faults=plan,
        onboard_reference=not args.explicit_reference,
    )


def run_command(args: argparse.Namespace) -> int:
    """Runs the parsed command; returns the exit status."""
    from ..studies.fil.record import run_replay, write_outputs
    from ..studies.fil.verdict import judge

    try:
        config = _config(args)
        link = open_link(args, config)
    except (ValueError, LinkError) as exc:
        print(f"omrctl fil: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    wire = WireLog(out / "wire.bin")
    progress = False if args.no_progress else None
    try:
        trace = run_lockstep(link, config, wire=wire, progress=progress)
    except LinkError as exc:
        print(f"omrctl fil: {exc}", file=sys.stderr)
        return 2
    finally:
        wire.close()
        link.close()
    replay = None
    if args.replay_tool:
        tool = shlex.split(args.replay_tool) + (["--no-watchdog"] if args.no_watchdog else [])
        replay = run_replay(tool, out / "wire.bin")
    verdict = judge(trace, config.params(), periods=config.periods, replay=replay)
    label = f"Case {config.case}, recommended preset, {config.rate_hz:g} Hz, firmware in the loop ({trace.link})"
    if config.faults.any:
        label += f"\n{config.faults.describe()}"  # a second line in the figures' titles
    if args.no_figures:
        import json

        from ..studies.fil.record import report, to_result

        out.mkdir(parents=True, exist_ok=True)
        doc = report(trace, config, verdict, to_result(trace, config, label))
        (out / "metrics.json").write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n", encoding="utf-8")
        paths = [out / "metrics.json"]
    else:
        paths = write_outputs(
            trace, config, verdict, out, label=label, animation=not args.no_animation, dpi=args.dpi, progress=progress
        )
    _print(verdict, trace, label.replace("\n", ", "))
    print("wrote " + ", ".join(str(p) for p in [*paths, out / "wire.bin"]))
    return 0 if verdict.passed else 1


def _print(verdict: Any, trace: Any, label: str) -> None:
    v = verdict
    replay = "not run" if v.replay_identical is None else ("identical" if v.replay_identical else "MISMATCH")
    print(
        f"{label}: {'PASS' if v.passed else 'FAIL'}: funnel {'held' if v.funnel_held else 'NOT held'} "
        f"(max true ratio {v.max_ratio:.3f}), watchdog {'ok' if v.watchdog_ok else 'FAILED'} "
        f"({v.gaps_checked} gaps >= 50 ms), wire {'ok' if v.wire_ok else 'BAD'}, firmware "
        f"{'alive' if v.alive else 'DEAD'}, replay {replay}; {trace.wall_time:.1f} s wall"
    )
    for note in v.notes:
        print(f"  {note}")
    if v.replay_line:
        print(f"  replay: {v.replay_line}")


def main(argv: Sequence[str] | None = None) -> int:
    """``omrctl fil`` on its own: parses ``argv`` and runs; returns the exit status."""
    p = argparse.ArgumentParser(prog="omrctl fil", description=__doc__)
    add_arguments(p)
    args = p.parse_args(list(argv) if argv is not None else None)
    return run_command(args)
