"""What one control step costs from Python: the Rust step through the bindings, the batched
bank, and the same step written in numpy — all measured in one run.

    python benches/compare_python.py [--repeats 15] [--target-ms 25]
        [--plot docs/benchmarks/bank_scaling.png] [--json docs/benchmarks/python.json]

Measured, with the repeats of all of them interleaved (round-robin) so that a change in
the machine's load hits every method alike, and the median over repeats reported:

* ``Controller.step`` — one Rust controller called from Python with lists (µs per call);
* ``ControllerBank.step`` at N = 1, 4, 16, 64, 256, 1024, 4096 — one call steps N
  controllers; reported per controller (call time / N);
* ``NumpyController.step`` (benches/numpy_step.py) — the same law in numpy on
  3-vectors, the baseline a Python user would otherwise write;
* ``NumpyBank.step`` — the numpy law vectorised over N controllers, per controller;
* one 20 s paper-case simulation at 1 kHz (``omrctl.simulate.simulate``, Python plant),
  wall time, Case 1 and Case 2.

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
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import omrctl
from omrctl.plant import Plant
from omrctl.references import Circle

sys.path.insert(0, str(Path(__file__).resolve().parent))
from numpy_step import NumpyBank, NumpyController  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
BANK_SIZES = (1, 4, 16, 64, 256, 1024, 4096)
REPORTED = (1, 16, 256, 4096)


def machine() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        model = next(line.split(":", 1)[1].strip() for line in out.splitlines()
                     if line.startswith("Model name"))
    except Exception:  # noqa: BLE001
        model = platform.processor() or platform.machine()
    return f"{model}, nproc {os.cpu_count()}"


def recorded_inputs(n: int = 2000) -> list[tuple[list[float], ...]]:
    """(xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot) of a Case 1 closed loop, as lists."""
    ctrl = omrctl.Controller(omrctl.Params.paper(1))
    plant = Plant()
    plant.reset((0.1, 0.1, 0.1), (0.0, 0.0, 0.0))
    ref = Circle()
    rows = []
    for k in range(n):
        t = k * 1e-3
        r = ref(t)
        xi, xd = plant.xi, plant.xi_dot
        rows.append((list(xi), list(xd), list(r[0]), list(r[1]), list(r[2])))
        plant.advance(ctrl.step(t, xi, xd, *r).u.tolist(), 1e-3)
    return rows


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


def single_rust(rows: list, params: omrctl.Params) -> Bench:
    ctrl = omrctl.Controller(params)
    clock = [0.0]
    m = len(rows)

    def block(number: int) -> float:
        step = ctrl.step
        t = clock[0]
        t0 = time.perf_counter()
        for i in range(number):
            t += 1e-3
            a = rows[i % m]
            step(t, a[0], a[1], a[2], a[3], a[4])
        dt = time.perf_counter() - t0
        clock[0] = t
        return dt

    return Bench("Controller.step (Rust via Python)", 1, block)


def single_numpy(rows: list, params: omrctl.Params) -> Bench:
    ctrl = NumpyController(params)
    clock = [0.0]
    m = len(rows)

    def block(number: int) -> float:
        step = ctrl.step
        t = clock[0]
        t0 = time.perf_counter()
        for i in range(number):
            t += 1e-3
            a = rows[i % m]
            step(t, a[0], a[1], a[2], a[3], a[4])
        dt = time.perf_counter() - t0
        clock[0] = t
        return dt

    return Bench("NumpyController.step (numpy)", 1, block)


def bank_inputs(rows: list, n: int, sets: int = 8) -> list[list[np.ndarray]]:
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


def bank_rust(rows: list, params: omrctl.Params, n: int) -> Bench:
    bank = omrctl.ControllerBank(params, n=n)
    inputs = bank_inputs(rows, n)
    clock = [0.0]

    def block(number: int) -> float:
        step = bank.step
        t = clock[0]
        t0 = time.perf_counter()
        for i in range(number):
            t += 1e-3
            a = inputs[i % len(inputs)]
            step(t, a[0], a[1], a[2], a[3], a[4])
        dt = time.perf_counter() - t0
        clock[0] = t
        return dt

    return Bench(f"ControllerBank.step N={n}", n, block)


def bank_numpy(rows: list, params: omrctl.Params, n: int) -> Bench:
    bank = NumpyBank(params, n)
    inputs = bank_inputs(rows, n)
    clock = [0.0]

    def block(number: int) -> float:
        step = bank.step
        t = clock[0]
        t0 = time.perf_counter()
        for i in range(number):
            t += 1e-3
            a = inputs[i % len(inputs)]
            step(t, a[0], a[1], a[2], a[3], a[4])
        dt = time.perf_counter() - t0
        clock[0] = t
        return dt

    return Bench(f"NumpyBank.step N={n}", n, block)


def simulation_wall(case: int, repeats: int) -> list[float]:
    from omrctl.simulate import simulate

    walls = []
    for _ in range(repeats):
        res = simulate(omrctl.Controller(omrctl.Params.paper(case)), duration=20.0,
                       rate_hz=1000.0, progress=False)
        assert res.completed
        walls.append(res.wall_time)
    return walls


def plot(results: dict, path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 4.8), layout="constrained")
    FigureCanvasAgg(fig)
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
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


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
    benches = [single_rust(rows, params), single_numpy(rows, params)]
    rust_banks = [bank_rust(rows, params, n) for n in BANK_SIZES]
    numpy_banks = [bank_numpy(rows, params, n) for n in BANK_SIZES]
    allb = benches + rust_banks + numpy_banks
    load0 = os.getloadavg()
    wall0 = time.perf_counter()
    for b in allb:
        b.calibrate(args.target_ms * 1e-3)
    for _ in range(args.repeats):
        for b in allb:
            b.sample()
    sims = {case: simulation_wall(case, args.sim_repeats) for case in (1, 2)}
    wall = time.perf_counter() - wall0
    load1 = os.getloadavg()

    rs, npy = benches
    results = {
        "machine": machine(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "omrctl": omrctl.__version__,
        "repeats": args.repeats,
        "loadavg_before_after": [round(load0[0], 2), round(load1[0], 2)],
        "rust_single_us": rs.median_us,
        "rust_single_min_us": rs.min_us,
        "numpy_single_us": npy.median_us,
        "numpy_single_min_us": npy.min_us,
        "bank_sizes": list(BANK_SIZES),
        "rust_bank_call_us": [b.median_us for b in rust_banks],
        "rust_bank_per_controller_us": [b.per_controller_us for b in rust_banks],
        "numpy_bank_call_us": [b.median_us for b in numpy_banks],
        "numpy_bank_per_controller_us": [b.per_controller_us for b in numpy_banks],
        "simulate_20s_1kHz_wall_s": {f"case{c}": statistics.median(w) for c, w in sims.items()},
        "benchmark_wall_s": wall,
    }

    print(f"machine: {results['machine']}; Python {results['python']}, numpy "
          f"{results['numpy']}, omrctl {results['omrctl']}; load average "
          f"{load0[0]:.2f} -> {load1[0]:.2f}; {args.repeats} interleaved repeats, "
          f"{wall:.0f} s")
    print()
    print("| method | median per call [µs] | fastest repeat [µs] | per controller [µs] |")
    print("|---|---|---|---|")
    for b in allb:
        print(f"| {b.name} | {b.median_us:,.2f} | {b.min_us:,.2f} | {b.per_controller_us:,.3f} |")
    print()
    r = results
    print("Ratios (medians):")
    print(f"  numpy step / Rust step via Python: {r['numpy_single_us'] / r['rust_single_us']:.0f}x")
    for n, rb, nb in zip(BANK_SIZES, rust_banks, numpy_banks):
        if n in REPORTED:
            print(f"  N = {n:5d}: Rust step via Python / bank per controller "
                  f"{rs.median_us / rb.per_controller_us:6.1f}x;  numpy step / bank per "
                  f"controller {npy.median_us / rb.per_controller_us:7.0f}x;  numpy bank / "
                  f"Rust bank {nb.per_controller_us / rb.per_controller_us:6.0f}x")
    for c in (1, 2):
        w = sims[c]
        print(f"  simulate(), Case {c}, 20 s at 1 kHz (20,001 steps, Python plant): "
              f"median {statistics.median(w):.2f} s wall over {len(w)} runs "
              f"({statistics.median(w) / 20001 * 1e6:.1f} µs per step incl. plant and recording)")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(results, indent=2) + "\n")
    plot(results, args.plot)
    print(f"wrote {args.plot} and {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
