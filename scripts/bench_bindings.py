"""Per-call cost of the Python bindings: Controller.step() and ControllerBank.step().

    python scripts/bench_bindings.py [--repeats 51] [--number 5000]

Prints the median (and the fastest) over repeats (timeit) of one Controller.step() call
with lists, tuples and float64 arrays as inputs, and the per-controller cost of
ControllerBank.step() for a few bank sizes; at N in the tens that is close to the core's
own cost per step, so the difference to Controller.step is the boundary's. Build with `maturin develop --release` (or
`pip install .`) first: a debug build is ~20x slower.
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import timeit

import numpy as np

import omrctl


def median_us(stmt, number: int, repeats: int) -> float:
    times = timeit.repeat(stmt, number=number, repeat=repeats)
    LAST_MIN[0] = min(times) / number * 1e6
    return statistics.median(times) / number * 1e6


# The fastest repeat of the last measurement: on a loaded machine the median drifts with
# the load, the minimum much less.
LAST_MIN = [math.nan]


def bench_single(dtype: str, number: int, repeats: int) -> None:
    ctrl = omrctl.Controller(omrctl.Params.paper(1), dtype=dtype)
    state = {"t": 0.0}
    dt = 1e-3

    def make(kind):
        xi, xd, r, rd, rdd = [0.1, 0.1, 0.1], [0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.2, 0.0], [-0.08, 0.0, 0.0]
        if kind == "tuple":
            xi, xd, r, rd, rdd = map(tuple, (xi, xd, r, rd, rdd))
        elif kind == "ndarray":
            xi, xd, r, rd, rdd = (np.array(v) for v in (xi, xd, r, rd, rdd))
        step = ctrl.step

        def run():
            state["t"] += dt
            step(state["t"], xi, xd, r, rd, rdd)

        return run

    # Python-side floor: the closure and the time update alone.
    def floor():
        state["t"] += dt

    base = median_us(floor, number, repeats)
    for kind in ("list", "tuple", "ndarray"):
        us = median_us(make(kind), number, repeats)
        print(f"  Controller.step [{dtype}, {kind:7s}]: median {us:6.3f} us/call, "
              f"min {LAST_MIN[0]:6.3f} (loop overhead {base:.3f} us included)")
    # Reading one output array as well.
    xi = [0.1, 0.1, 0.1]
    z = [0.0, 0.0, 0.0]

    def with_u():
        state["t"] += dt
        ctrl.step(state["t"], xi, z, xi, z, z).u

    us = median_us(with_u, number, repeats)
    print(f"  Controller.step + out.u [{dtype}, list]: median {us:6.3f} us/call, min {LAST_MIN[0]:6.3f}")


def bench_bank(n: int, dtype: str, repeats: int) -> None:
    bank = omrctl.ControllerBank(omrctl.Params.paper(1), n=n, dtype=dtype)
    rng = np.random.default_rng(0)
    xi = rng.uniform(-0.3, 0.3, (n, 3))
    xd = rng.uniform(-0.3, 0.3, (n, 3))
    r = rng.uniform(-0.3, 0.3, (n, 3))
    z = np.zeros((n, 3))
    state = {"t": 0.0}

    def run():
        state["t"] += 1e-3
        bank.step(state["t"], xi, xd, r, z, z)

    number = max(1, 20000 // n)
    us = median_us(run, number, repeats)
    print(f"  ControllerBank.step [{dtype}, N={n:6d}]: median {us:9.1f} us/call, "
          f"{us / n * 1e3:7.1f} ns per controller (min {LAST_MIN[0] / n * 1e3:7.1f})")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=51)
    ap.add_argument("--number", type=int, default=5000)
    a = ap.parse_args()
    print(f"omrctl {omrctl.__version__}, Python {platform.python_version()}, numpy {np.__version__}")
    for dtype in ("float64", "float32"):
        bench_single(dtype, a.number, a.repeats)
    for dtype in ("float64", "float32"):
        for n in (1, 16, 64, 256, 4096, 65536):
            bench_bank(n, dtype, a.repeats)


if __name__ == "__main__":
    main()
