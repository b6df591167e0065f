"""The fault study: every fault with the robot in the loop, for both presets, a Markdown
table each, figures.

Each run is the Case 1 circle at 1 kHz from the paper's start xi(0) = [0.1, 0.1, 0.1]
(Rust controller, Python plant), with one fault at t_f = 10 s, when the funnel has
contracted to rho ≈ 0.053 (rho_inf = 0.05); see :mod:`omrctl.studies.faults.hooks`.  It runs
with ``Params.paper(1)`` and with ``Params.recommended(1)``.  For each fault it writes
``fault_<name>.png`` (both presets) and prints a table row per preset: peak |e|/rho after
the fault, time outside the funnel, time to re-enter it for good, time to get back within
2x the nominal tracking error, the saturated share of the first 2 s, the tail error (last
5 s) against the nominal run's, the rejected steps, and a verdict (:func:`verdict`).

:func:`main` fails (status 1) if a run is not finite, if |u| > u_max at any step, if a
rejected step changed the state, if the warm restart is not bitwise identical to the
uninterrupted run, or if a corrupted snapshot was restored; a fault from which tracking
does not recover is reported (a finding about the law, not a failure).
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

from ..._omrctl import Params
from ...core.defaults import TAIL_WINDOW
from ...core.presets import FILE_PRESETS, preset_params
from .hooks import Reboot, all_faults, service_faults
from .runs import Trace, identical, recovered, run, summarise, verdict

__all__ = ["HEADER", "PRESETS", "fmt_row", "verdict", "study", "main"]

PRESETS: dict[str, Callable[[], Params]] = {name: partial(preset_params, name, 1) for name in FILE_PRESETS}
"""The presets every fault runs with (Case 1): :data:`omrctl.core.presets.FILE_PRESETS`."""

HEADER = (
    "| fault | peak \\|e\\|/ρ after t_f | time outside funnel [s] | back in funnel "
    "after [s] | within 2x nominal after [s] | saturated share, first 2 s | peak "
    "\\|u\\| [V] | peak ϱ | tail max\\|e\\| (vs nominal) | rejected steps | verdict |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|"
)


def fmt_row(s: dict[str, Any]) -> str:
    """One row of :data:`HEADER`'s table."""
    return (
        f"| {s['name']} | {s['peak_ratio']:.2f} | {s['time_outside']:.3f} | "
        f"{s['reenter']:.3f} | {s['recover']:.2f} | {s['sat_share']:.2f} | "
        f"{s['peak_u']:.1f} | {s['peak_switch']:.1e} | {s['tail_e']:.2e} "
        f"({s['tail_e'] / s['nominal_tail_e']:.2f}x) | {s['rejected']} | {verdict(s)} |"
    )


def _summary(tr: Trace, nominal: Trace, u_max: float) -> dict[str, Any]:
    s = summarise(tr, nominal, u_max)
    s["recovered"] = recovered(tr, s)
    s["tail"] = TAIL_WINDOW
    s["duration_after"] = float(tr.t[-1] - tr.fault.t_f)
    s["rejected"] = len(tr.errors)
    s["intact"] = tr.intact
    s["errors"] = tr.errors
    s["snapshot_rejected"] = tr.fault.rejected if isinstance(tr.fault, Reboot) else None
    return s


def _figures(
    out: Path,
    nominals: dict[str, Trace],
    traces: dict[str, dict[str, Trace]],
    summaries: dict[str, dict[str, dict[str, Any]]],
) -> None:
    from .figures import plot_presets, plot_restart

    plot_restart(
        nominals["paper"], traces["paper"]["restart"], traces["paper"]["cold"], summaries["paper"]["cold"],
        out / "fault_restart.png",
    )  # fmt: skip
    for name in traces["paper"]:
        if name in ("restart", "cold"):
            continue
        plot_presets(
            {p: traces[p][name] for p in traces},
            nominals,
            {p: summaries[p][name] for p in traces},
            out / f"fault_{name}.png",
        )


def _failures(preset: str, summaries: dict[str, dict[str, Any]]) -> list[str]:
    out = []
    for n, s in summaries.items():
        if not s["finite"]:
            out.append(f"{preset} {n}: not finite")
        if not s["u_ok"]:
            out.append(f"{preset} {n}: |u| > u_max")
        if not s["intact"]:
            out.append(f"{preset} {n}: a rejected step changed the state")
    if not summaries["reboot_corrupt"]["snapshot_rejected"]:
        out.append(f"{preset} reboot_corrupt: the corrupted snapshot was restored")
    return out


def study(out: Path | None, *, duration: float = 30.0, t_fault: float = 10.0) -> tuple[list[str], list[str]]:
    """Runs the study (figures into ``out`` unless None); returns the printed lines and
    the failures.  The fault time must lie inside the run (a ``ValueError`` says so)."""
    if not (math.isfinite(duration) and 0.0 < t_fault < duration):
        raise ValueError(
            f"t_fault = {t_fault:g} s must lie inside the run, 0 < t_fault < duration = {duration:g} s "
            "(set a shorter t_fault for a short run)"
        )
    wall0 = time.perf_counter()
    nominals: dict[str, Trace] = {}
    traces: dict[str, dict[str, Trace]] = {}
    summaries: dict[str, dict[str, dict[str, Any]]] = {}
    lines: list[str] = []
    failures: list[str] = []
    for preset, make in PRESETS.items():
        params = make()
        nominal = run(None, duration=duration, params=params)
        faults = all_faults(t_fault) + service_faults(t_fault)  # fresh objects: they keep run state
        traces[preset] = {f.name: run(f, duration=duration, params=params) for f in faults}
        summaries[preset] = {n: _summary(tr, nominal, params.u_max) for n, tr in traces[preset].items()}
        nominals[preset] = nominal
        failures += _failures(preset, summaries[preset])
        warm = identical(traces[preset]["restart"], nominal)
        if not warm:
            failures.append(f"{preset} restart: the warm restart is not bitwise identical")
        s_nom = summarise(nominal, nominal, params.u_max)
        lines += [
            f"## {preset}: Params.{preset}(1)",
            "",
            f"nominal run: tail max|e| {s_nom['tail_e']:.2e}, max|e| over [t_f − 5 s, t_f) "
            f"{s_nom['band'] / 2:.2e}, ρ(t_f) {nominal.rho[nominal.t >= t_fault][0, 0]:.4f}",
            f"warm restart bitwise identical to the uninterrupted run: {warm}",
            "",
            HEADER,
        ]
        lines += [fmt_row(s) for s in summaries[preset].values()] + [""]
        lines += [f"{s['name']}: peak |e| {s['peak_e']:.3e}" for s in summaries[preset].values()]
        for s in summaries[preset].values():
            lines += [f"{s['name']}: rejected at t = {t:.3f}: {msg}" for t, msg in s["errors"]]
            if s["snapshot_rejected"]:
                lines.append(f"{s['name']}: {s['snapshot_rejected']}")
        lines.append("")
    if out is not None:
        _figures(out, nominals, traces, summaries)
    n = sum(len(v) + 1 for v in traces.values())
    lines.append(f"{n} runs of {duration:g} s in {time.perf_counter() - wall0:.1f} s")
    return lines, failures


def main(argv: list[str] | None = None, *, default_out: Path | None = None) -> int:
    """The command line of ``scripts/faults.py``."""
    ap = argparse.ArgumentParser(
        description="Faults with the robot in the loop: what the controller does, and whether tracking recovers."
    )
    ap.add_argument("--out", type=Path, default=default_out, help="directory of the figures")
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--t-fault", type=float, default=10.0)
    args = ap.parse_args(argv)
    try:
        lines, failures = study(args.out, duration=args.duration, t_fault=args.t_fault)
    except ValueError as exc:
        ap.error(f"--t-fault/--duration: {exc}")
    print("\n".join(lines))
    if args.out is not None:
        print(f"\nwrote {args.out}/fault_*.png")
    if failures:
        print("FAILED:")
        for f in failures:
            print("  -", f)
        return 1
    return 0
