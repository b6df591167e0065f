"""The cross-language golden file tests/golden/plant11.json, written by the Rust test bed
(crates/omrctl-testbed/tests/golden.rs, which checks it to the byte; ``scripts/codegen``
rewrites it) and checked here against the Python plant, reference, metrics and loop.

Tolerances, and why:

* metrics of the file's own samples (IAE, control energy, tail): bitwise.  Both languages
  run the same operations in the same order on the same numbers (``omrctl.loop.metrics`` and
  ``omrctl_testbed::Integrals``: trapezoid for the error, left Riemann for the held
  voltage, sums in sample order).
* the circle at the file's times: bitwise (both call the C library's cos and sin once).
* the Python plant (11) under the file's voltages: 1e-12 relative to the state's scale.
  numpy and nalgebra group the RK4 sums and the matrix products differently, so the two
  integrators differ by rounding (measured: at most 1.5e-16 over the 100 steps).
* the closed loop (the Rust controller on each side's plant, 6 s at 1 kHz): 1e-9
  relative.  The two plants' rounding differences pass through the feedback loop
  (measured: at most 2.6e-13, the IAE; the tail and the ratio agree to the bit).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

import omrctl
from omrctl.loop.metrics import MetricsAccumulator

GOLDEN = Path(__file__).resolve().parent / "golden" / "plant11.json"


def _golden() -> dict[str, Any]:
    data: dict[str, Any] = json.loads(GOLDEN.read_text(encoding="utf-8"))
    return data


def _metrics_of(t: np.ndarray, e: np.ndarray, u: np.ndarray, dt: float, window: float) -> dict[str, np.ndarray]:
    n = t.size
    acc = MetricsAccumulator(1, t_end=float(t[-1]), tail_window=window)
    acc.update(t, e[:, None, :], np.full((n, 1, 3), math.inf), u[:, None, :], np.zeros((n, 1)), dt=dt)
    return acc.summary()


def test_metrics_of_the_samples_are_bitwise_the_rust_ones() -> None:
    g = _golden()["plant"]
    t, e, u = np.array(g["t"]), np.array(g["e"]), np.array(g["u"])
    s = _metrics_of(t, e, u, g["dt"], g["tail_window"])
    assert float(s["iae"][0]) == g["iae"]
    assert float(s["energy"][0]) == g["energy"]
    assert float(s["tail_max_e"][0]) == g["tail_max_e"]
    # not vacuous: the left Riemann sum the Rust test bed used before differs
    left = float((np.abs(e[:-1]).sum(axis=1) * g["dt"]).sum())
    assert left != g["iae"] and abs(left / g["iae"] - 1.0) > 1e-3


def test_the_circle_is_bitwise_the_rust_one() -> None:
    g = _golden()["plant"]
    circle = omrctl.Circle()
    for tk, xk, ek in zip(g["t"], g["xi"], g["e"], strict=False):
        xi_d = circle(tk)[0]
        assert [x - d for x, d in zip(xk, xi_d, strict=True)] == ek


def test_the_python_plant_follows_the_rust_trajectory() -> None:
    g = _golden()["plant"]
    plant = omrctl.Plant()
    plant.reset(g["xi0"], (0.0, 0.0, 0.0))
    xi, xi_dot = [list(plant.xi)], [list(plant.xi_dot)]
    for uk in g["u"]:
        plant.advance(tuple(uk), g["dt"])
        xi.append(list(plant.xi))
        xi_dot.append(list(plant.xi_dot))
    want_xi, want_xd = np.array(g["xi"]), np.array(g["xi_dot"])
    assert np.max(np.abs(np.array(xi) - want_xi)) <= 1e-12 * np.max(np.abs(want_xi))
    assert np.max(np.abs(np.array(xi_dot) - want_xd)) <= 1e-12 * np.max(np.abs(want_xd))
    # not vacuous: the trajectory moves far from its start
    assert np.max(np.abs(want_xi[-1] - want_xi[0])) > 0.1


def test_the_closed_loop_figures_agree() -> None:
    g = _golden()["closed_loop"]
    assert g["preset"] == "paper"
    res = omrctl.simulate(
        omrctl.Controller(omrctl.Params.paper(case=g["case"])),
        duration=g["duration"],
        rate_hz=g["rate_hz"],
    )
    # the Rust run's samples: t = 0 .. duration - 1/rate (the Python run also records t = duration)
    n = g["samples"]
    assert res.t.size >= n
    m = omrctl.compute_metrics(res.t[:n], res.e[:n], res.rho[:n], res.u[:n], res.switch[:n])
    got = {
        "iae": sum(m.iae),
        "energy": m.control_energy,
        "tail_max_e": max(m.tail_max_abs_e),
        "max_ratio": max(m.max_ratio),
    }
    for name, value in got.items():
        assert abs(value / g[name] - 1.0) <= 1e-9, (name, value, g[name])
