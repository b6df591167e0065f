"""What one control step and one closed-loop run cost from Python, all measured in one run.

    python benches/compare_python.py [--repeats 15] [--target-ms 25]
        [--plot docs/benchmarks/bank_scaling.png] [--json docs/benchmarks/python.json]

Measured, with the repeats of all of them interleaved (round-robin) so that a change in
the machine's load hits every method alike, and the median over repeats reported:

* ``Controller.step``: one Rust controller called from Python (µs per call), float64
  with lists, tuples and float64 arrays as inputs, float32 with lists, and float64 with
  the output ``u`` read as well;
* ``ControllerBank.step`` at N = 1, 4, 16, 64, 256, 1024, 4096: one call steps N
  controllers; reported per controller (call time / N), in float64 and float32;
* ``NumpyController.step`` (:mod:`omrctl.core.numpy_step`): the same law in numpy on 3-vectors,
  the baseline a Python user would otherwise write;
* ``NumpyBank.step``: the numpy law vectorised over N controllers, per controller;
* the closed loop (:mod:`omrctl.loop`): one 20 s paper-case run at 1 kHz with
  ``omrctl.simulate`` (Python plant, every signal recorded), wall time, Case 1 and Case 2,
  and the plant alone (20 000 RK4 steps of the scalar plant).

The inputs are a recorded Case 1 closed loop (the step's cost barely depends on them);
every timed call is a real step with a strictly increasing t. Build the bindings in
release mode first (``pip install -e .`` does; a debug build is ~20x slower).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import omrctl
from omrctl.core.defaults import PAPER_XI0
from omrctl.core.machine import machine_name
from omrctl.core.numpy_step import NumpyBank, NumpyController
from omrctl.world.plant import Plant

ROOT = Path(__file__).resolve().parents[1]
BANK_SIZES = (1, 4, 16, 64, 256, 1024, 4096)
REPORTED = (1, 16, 256, 4096)

Row = tuple[list[float], list[float], list[float], list[float], list[float]]


def recorded_inputs(n: int = 2000) -> list[Row]:
    """(xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot) of a Case 1 closed loop, as lists."""
    res = omrctl.simulate(omrctl.Controller(omrctl.Params.paper(1)), duration=(n - 1) * 1e-3,
                          rate_hz=1000.0, progress=False)
    cols = (res.xi, res.xi_dot, res.xi_d, res.xi_d_dot, res.xi_d_ddot)
    return [(cols[0][k].tolist(), cols[1][k].tolist(), cols[2][k].tolist(), cols[3][k].tolist(),
             cols[4][k].tolist()) for k in range(n)]


class Bench:
    """A timed operation: ``block(number)`` runs it ``number`` times and returns seconds."""

    def __init__(self, name: str, per: int, block: Callable[[int], float]) -> None:
        self.name = name
        self.per = per  # controllers stepped per call
        self.block = block
        self.number = 1
        self.samples: list[float] = []  # seconds per call

    def calibrate(self, target: float) -> None:
        """Choose ``number`` so that one block takes about ``target`` seconds."""
        n = 1
        while True:
            t = self.block(n)
            if t >= target / 5 or n >= 1 << 20:
                break
            n *= 4
        self.number = max(1, int(round(target * n / t)))

    def sample(self) -> None:
        self.samples.append(self.block(self.number) / self.number)

    @property
    def median_us(self) -> float:
        return statistics.median(self.samples) * 1e6

    @property
    def min_us(self) -> float:
        return min(self.samples) * 1e6

    @property
    def per_controller_us(self) -> float:
        return self.median_us / self.per


def stepping(name: str, step: Callable[..., Any], inputs: Sequence[Sequence[Any]], per: int,
             read_u: bool = False) -> Bench:
    """A bench calling ``step(t, *inputs[i % len])`` with t increasing by 1 ms."""
    clock = [0.0]
    m = len(inputs)

    def block(number: int) -> float:
        t = clock[0]
        t0 = time.perf_counter()
        for i in range(number):
            t += 1e-3
            a = inputs[i % m]
            out = step(t, a[0], a[1], a[2], a[3], a[4])
            if read_u:
                out.u  # noqa: B018 - reading the output is what is timed
        dt = time.perf_counter() - t0
        clock[0] = t
        return dt

    return Bench(name, per, block)


def stepping_into(name: str, ctrl: omrctl.Controller, rows: Sequence[Row]) -> Bench:
    """A bench of ``ctrl.step_into(t, inputs, out)``: the inputs as preallocated (5, 3)
    float64 arrays, one flat output buffer reused (``out[:3]`` is u)."""
    clock = [0.0]
    inputs = [np.array(r, dtype=np.float64) for r in rows]
    out = np.empty(omrctl.Output.SIZE)
    m = len(inputs)

    def block(number: int) -> float:
        t = clock[0]
        t0 = time.perf_counter()
        for i in range(number):
            t += 1e-3
            ctrl.step_into(t, inputs[i % m], out)
        dt = time.perf_counter() - t0
        clock[0] = t
        return dt

    return Bench(name, 1, block)


def bank_inputs(rows: list[Row], n: int, sets: int = 8) -> list[list[np.ndarray]]:
    rng = np.random.default_rng(n)
    out = []
    for s in range(sets):
        base = rows[(s * 97) % len(rows)]
        arrs = []
        for v in base:
            a = np.tile(np.asarray(v, dtype=np.float64), (n, 1))
            a += rng.normal(0.0, 1e-3, a.shape)
            arrs.append(a)
        out.append(arrs)
    return out


def single_benches(rows: list[Row], params: omrctl.Params) -> list[Bench]:
    tuples = [tuple(tuple(v) for v in r) for r in rows]
    arrays = [tuple(np.array(v) for v in r) for r in rows]
    c64 = omrctl.Controller(params)
    return [
        stepping("Controller.step (Rust via Python)", c64.step, rows, 1),
        stepping("Controller.step, tuples", omrctl.Controller(params).step, tuples, 1),
        stepping("Controller.step, float64 arrays", omrctl.Controller(params).step, arrays, 1),
        stepping("Controller.step, float32 controller", omrctl.Controller(params, dtype="float32").step, rows, 1),
        stepping("Controller.step + out.u", omrctl.Controller(params).step, rows, 1, read_u=True),
        stepping_into("Controller.step_into (preallocated arrays)", omrctl.Controller(params), rows),
        stepping("NumpyController.step (numpy)", NumpyController(params).step, rows, 1),
    ]


def bank_benches(rows: list[Row], params: omrctl.Params) -> tuple[list[Bench], list[Bench], list[Bench]]:
    rust, rust32, numpy_ = [], [], []
    for n in BANK_SIZES:
        inputs = bank_inputs(rows, n)
        rust.append(stepping(f"ControllerBank.step N={n}", omrctl.ControllerBank(params, n=n).step, inputs, n))
        rust32.append(stepping(f"ControllerBank.step float32 N={n}",
                               omrctl.ControllerBank(params, n=n, dtype="float32").step, inputs, n))
        numpy_.append(stepping(f"NumpyBank.step N={n}", NumpyBank(params, n).step, inputs, n))
    return rust, rust32, numpy_


def loop_walls(repeats: int) -> dict[str, list[float]]:
    """Wall times of the single-row closed loop: simulate() per case, and the plant alone."""
    walls: dict[str, list[float]] = {"case1": [], "case2": [], "plant": []}
    for _ in range(repeats):
        for case in (1, 2):
            res = omrctl.simulate(omrctl.Controller(omrctl.Params.paper(case)), duration=20.0,
                                  rate_hz=1000.0, progress=False)
            assert res.completed
            walls[f"case{case}"].append(res.wall_time)
        plant = Plant(xi0=PAPER_XI0)
        u = [1.0, -0.5, 0.3]
        t0 = time.perf_counter()
        for _ in range(20000):
            plant.advance(u, 1e-3)
        walls["plant"].append(time.perf_counter() - t0)
    return walls


def plot(results: dict[str, Any], path: Path) -> None:
    from omrctl.view._plotting import new_figure, save_figure

    fig = new_figure(7.5, 4.8, what="the benchmark plot")
    ax = fig.subplots()
    ns = results["bank_sizes"]
    ax.loglog(ns, results["rust_bank_per_controller_us"], "o-", label="ControllerBank.step (Rust), per controller")
    ax.loglog(ns, results["numpy_bank_per_controller_us"], "s-", label="NumpyBank.step (numpy), per controller")
    ax.axhline(results["rust_single_us"], color="C0", ls="--", lw=1,
               label=f"Controller.step (Rust via Python): {results['rust_single_us']:.2f} µs")
    ax.axhline(results["numpy_single_us"], color="C1", ls="--", lw=1,
               label=f"NumpyController.step (numpy): {results['numpy_single_us']:.0f} µs")
    ax.set_xlabel("bank size N (controllers stepped per call)")
    ax.set_ylabel("cost per controller step [µs]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(f"One control step from Python — {results['machine']}", fontsize=9)
    save_figure(fig, path, 120)


def report(results: dict[str, Any], allb: list[Bench], singles: list[Bench], rust_banks: list[Bench],
           numpy_banks: list[Bench]) -> None:
    r = results
    print(f"machine: {r['machine']}; Python {r['python']}, numpy {r['numpy']}, omrctl {r['omrctl']}; load "
          f"average {r['loadavg_before_after'][0]:.2f} -> {r['loadavg_before_after'][1]:.2f}; {r['repeats']} "
          f"interleaved repeats, {r['benchmark_wall_s']:.0f} s")
    print()
    print("| method | median per call [µs] | fastest repeat [µs] | per controller [µs] |")
    print("|---|---|---|---|")
    for b in allb:
        print(f"| {b.name} | {b.median_us:,.2f} | {b.min_us:,.2f} | {b.per_controller_us:,.3f} |")
    print()
    rs, npy = singles[0], singles[-1]
    print("Ratios (medians):")
    print(f"  numpy step / Rust step via Python: {r['numpy_single_us'] / r['rust_single_us']:.0f}x")
    for n, rb, nb in zip(BANK_SIZES, rust_banks, numpy_banks):
        if n in REPORTED:
            print(f"  N = {n:5d}: Rust step via Python / bank per controller "
                  f"{rs.median_us / rb.per_controller_us:6.1f}x;  numpy step / bank per "
                  f"controller {npy.median_us / rb.per_controller_us:7.0f}x;  numpy bank / "
                  f"Rust bank {nb.per_controller_us / rb.per_controller_us:6.0f}x")
    for c in (1, 2):
        w = r["simulate_20s_1kHz_wall_s"][f"case{c}"]
        print(f"  simulate(), Case {c}, 20 s at 1 kHz (20,001 steps, Python plant): median {w:.3f} s wall "
              f"({w / 20001 * 1e6:.1f} µs per step incl. plant and recording)")
    print(f"  the scalar plant alone, 20 000 RK4 steps of 1 ms: median {r['plant_20000_steps_wall_s']:.3f} s")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--target-ms", type=float, default=25.0, help="time per timed block")
    ap.add_argument("--sim-repeats", type=int, default=3)
    ap.add_argument("--plot", type=Path, default=ROOT / "docs" / "benchmarks" / "bank_scaling.png")
    ap.add_argument("--json", type=Path, default=ROOT / "docs" / "benchmarks" / "python.json")
    args = ap.parse_args(argv)

    params = omrctl.Params.paper(1)
    rows = recorded_inputs()
    singles = single_benches(rows, params)
    rust_banks, rust32_banks, numpy_banks = bank_benches(rows, params)
    allb = singles + rust_banks + rust32_banks + numpy_banks
    load0 = os.getloadavg()
    wall0 = time.perf_counter()
    for b in allb:
        b.calibrate(args.target_ms * 1e-3)
    for _ in range(args.repeats):
        for b in allb:
            b.sample()
    walls = loop_walls(args.sim_repeats)
    load1 = os.getloadavg()
    results = {
        "machine": machine_name(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "omrctl": omrctl.__version__,
        "repeats": args.repeats,
        "loadavg_before_after": [round(load0[0], 2), round(load1[0], 2)],
        "rust_single_us": singles[0].median_us,
        "rust_single_min_us": singles[0].min_us,
        "single_variants_us": {b.name: b.median_us for b in singles},
        "numpy_single_us": singles[-1].median_us,
        "numpy_single_min_us": singles[-1].min_us,
        "bank_sizes": list(BANK_SIZES),
        "rust_bank_call_us": [b.median_us for b in rust_banks],
        "rust_bank_per_controller_us": [b.per_controller_us for b in rust_banks],
        "rust_bank_f32_per_controller_us": [b.per_controller_us for b in rust32_banks],
        "numpy_bank_call_us": [b.median_us for b in numpy_banks],
        "numpy_bank_per_controller_us": [b.per_controller_us for b in numpy_banks],
        "simulate_20s_1kHz_wall_s": {k: statistics.median(walls[k]) for k in ("case1", "case2")},
        "plant_20000_steps_wall_s": statistics.median(walls["plant"]),
        "benchmark_wall_s": time.perf_counter() - wall0,
    }
    report(results, allb, singles, rust_banks, numpy_banks)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(results, indent=2) + "\n")
    plot(results, args.plot)
    print(f"wrote {args.plot} and {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
