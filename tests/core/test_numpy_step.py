"""The numpy transcription of the step (omrctl.core.numpy_step) against the Rust core.

Two independent implementations of docs/derivation.md agreeing is the point: the numpy
one is the benchmark baseline, and this test also cross-checks the core.

* One step from the same state: the numpy step is re-synchronised to the Rust snapshot
  after every step of a closed loop, so each comparison is of one step's arithmetic
  (agreement 1e-14 to 1e-11 inside the funnel, asserted 1e-10; from a start outside
  the funnel ~5e-10, asserted 1e-8, because there det B̂ cancels nine orders of
  magnitude).
* A free-running closed loop from the paper's start: the two controllers keep their own
  state, and the plant is driven by the Rust voltage (asserted 1e-9). From some starts
  the loop amplifies rounding differences (to ~1e-8 after 2 s), so the free run uses the
  paper's start, where it does not.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import omrctl
from omrctl.core.numpy_step import NumpyBank, NumpyController, NumpyOutput
from omrctl.world.plant import Plant, PlantBank
from omrctl.world.references import Circle

ROOT = Path(__file__).resolve().parents[2]

# the outputs by kind, from the core's output table (the bindings' Output.schema())
OUTPUTS = omrctl.Output.schema()
VECS = tuple(name for name, kind, _ in OUTPUTS if kind == "vec3")
SCALARS = tuple(name for name, kind, _ in OUTPUTS if kind == "scalar")
FLAGS = tuple(name for name, kind, _ in OUTPUTS if kind == "flag")


def rel_err(a: object, b: object) -> float:
    x = np.asarray(a, dtype=np.float64)
    y = np.asarray(b, dtype=np.float64)
    return float(np.max(np.abs(x - y) / (1.0 + np.abs(x))))


def compare(a: object, b: object) -> float:
    for f in FLAGS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    return max(rel_err(getattr(a, f), getattr(b, f)) for f in VECS + SCALARS)


def test_the_numpy_output_has_every_field_of_the_table() -> None:
    assert [f.name for f in dataclasses.fields(NumpyOutput)] == [name for name, _, _ in OUTPUTS]
    assert VECS and SCALARS and "gain_capped" in FLAGS


@pytest.mark.parametrize("b_max", [8.0, 0.05])
def test_the_gain_cap_flag_agrees(b_max: float) -> None:
    # the cap 1/(dt b_max max|G⁻¹|²) of (D4): with the paper preset's b_max = 8 it cuts the
    # gain on this run from the second step on; with b_max = 0.05 it is 160x looser and never does
    p = omrctl.Params.paper(1).replace(b_max=b_max)
    rc, nc = omrctl.Controller(p), NumpyController(p)
    plant = Plant()
    plant.reset((0.1, 0.1, 0.1), (0.0, 0.0, 0.0))
    ref = Circle()
    capped = []
    for k in range(300):
        t = k * 1e-3
        r = ref(t)
        a = rc.step(t, plant.xi, plant.xi_dot, *r)
        assert compare(a, nc.step(t, plant.xi, plant.xi_dot, *r)) < 1e-9
        capped.append(a.gain_capped)
        sync(nc, rc.snapshot())
        plant.advance(a.u.tolist(), 1e-3)
    assert any(capped) == (b_max > 1.0)


def test_a_finite_traction_limit_is_refused() -> None:
    p = omrctl.Params.recommended(1, omrctl.RobotModel.paper().replace(mu=0.6))
    with pytest.raises(ValueError, match="f_max"):
        NumpyController(p)
    with pytest.raises(ValueError, match="f_max"):
        NumpyBank(p, 2)


def sync(nc: NumpyController, snap: omrctl.Snapshot) -> None:
    d = snap.to_dict()
    nc.theta_a_hat = np.array(d["theta_a_hat"])
    nc.theta_b_hat = np.array(d["theta_b_hat"])
    nc.s_hat = np.array(d["s_hat"])
    nc.u_prev = np.array(d["u_prev"])
    nc.q_u_a_prev = np.array(d["q_u_a_prev"])


@pytest.mark.parametrize("case", [1, 2])
@pytest.mark.parametrize("realisation", ["implicit", "forward_euler"])
@pytest.mark.parametrize("start", [(0.1, 0.1, 0.1), (0.02, 0.19, 0.17), (1.2, -0.3, 0.4)])
def test_one_step_from_the_same_state_agrees(case: int, realisation: str, start: tuple) -> None:
    p = omrctl.Params.paper(case).replace(realisation=realisation)
    rc, nc = omrctl.Controller(p), NumpyController(p)
    plant = Plant()
    plant.reset(start, (0.0, 0.0, 0.0))
    ref = Circle()
    worst = 0.0
    saw_sat = saw_violation = False
    for k in range(800):
        t = k * 1e-3
        r = ref(t)
        a = rc.step(t, plant.xi, plant.xi_dot, *r)
        b = nc.step(t, plant.xi, plant.xi_dot, *r)
        worst = max(worst, compare(a, b))
        saw_sat |= a.saturated
        saw_violation |= a.funnel_violated
        sync(nc, rc.snapshot())
        plant.advance(a.u.tolist(), 1e-3)
    if start == (1.2, -0.3, 0.4):  # starts outside the funnel: the clamp and the limit act
        assert saw_violation and saw_sat
        # On the wall G⁻¹ ~ 10³ and the first adaptations make B̂'s entries ~10³ while
        # det B̂ ~ 0.1: det and u_a cancel nine orders of magnitude, so summation order
        # shows at ~5e-10.
        assert worst < 1e-8, worst
    else:
        assert worst < 1e-10, worst


@pytest.mark.parametrize("case", [1, 2])
def test_free_running_closed_loop_agrees(case: int) -> None:
    p = omrctl.Params.paper(case)
    rc, nc = omrctl.Controller(p), NumpyController(p)
    plant = Plant()
    plant.reset((0.1, 0.1, 0.1), (0.0, 0.0, 0.0))
    ref = Circle()
    worst = 0.0
    for k in range(3001):
        t = k * 1e-3
        r = ref(t)
        a = rc.step(t, plant.xi, plant.xi_dot, *r)
        worst = max(worst, compare(a, nc.step(t, plant.xi, plant.xi_dot, *r)))
        plant.advance(a.u.tolist(), 1e-3)
    assert worst < 1e-9, worst
    snap = rc.snapshot().to_dict()
    for key in ("theta_a_hat", "theta_b_hat", "s_hat", "u_prev", "q_u_a_prev"):
        assert rel_err(snap[key], nc.snapshot()[key]) < 1e-9, key


def test_numpy_bank_agrees_with_the_rust_bank() -> None:
    n = 6
    p = omrctl.Params.paper(1)
    rb, nb = omrctl.ControllerBank(p, n=n), NumpyBank(p, n)
    plants = PlantBank(n=n)
    starts = np.array([[0.1, 0.1, 0.1]] * n) + np.linspace(0.0, 0.05, n)[:, None]
    plants.reset(starts, 0.0)
    ref = Circle()
    worst = 0.0
    for k in range(1500):
        t = k * 1e-3
        r = [np.broadcast_to(np.asarray(v), (n, 3)) for v in ref(t)]
        a = rb.step(t, plants.xi, plants.xi_dot, *r)
        b = nb.step(t, plants.xi, plants.xi_dot, *r)
        assert a.ok.all() and nb.ok.all()
        for f in FLAGS:
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
        worst = max(worst, max(rel_err(getattr(a, f), getattr(b, f)) for f in VECS + SCALARS))
        plants.advance(a.u, 1e-3)
    assert worst < 1e-9, worst


def test_numpy_baseline_rejects_like_the_core() -> None:
    p = omrctl.Params.paper(1)
    nc = NumpyController(p)
    z = [0.0, 0.0, 0.0]
    nc.step(0.0, [0.1, 0.1, 0.1], z, [0.5, 0.0, 0.0], z, z)
    before = nc.snapshot()
    for bad in ([np.nan, 0, 0], [0, np.inf, 0]):
        with pytest.raises(ValueError, match="not finite"):
            nc.step(0.001, bad, z, z, z, z)
    with pytest.raises(ValueError, match="must increase"):
        nc.step(0.0, z, z, z, z, z)
    after = nc.snapshot()
    for k in before:
        np.testing.assert_array_equal(before[k], after[k])
    nb = NumpyBank(p, 3)
    x = np.zeros((3, 3))
    x[1, 0] = np.nan
    out = nb.step(0.0, x, np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3)))
    assert out.u.shape == (3, 3)
    np.testing.assert_array_equal(nb.ok, [True, False, True])
    assert np.isnan(out.u[1]).all() and np.isfinite(out.u[[0, 2]]).all()


def test_compare_python_runs_end_to_end(tmp_path: Path) -> None:
    """benches/compare_python.py with minimal repeats: it runs and writes its outputs."""
    pytest.importorskip("matplotlib")
    plot, out = tmp_path / "scaling.png", tmp_path / "python.json"
    proc = subprocess.run(
        [
            sys.executable,
            str(ROOT / "benches" / "compare_python.py"),
            "--repeats",
            "1",
            "--target-ms",
            "1",
            "--sim-repeats",
            "1",
            "--plot",
            str(plot),
            "--json",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    r = json.loads(out.read_text())
    assert plot.stat().st_size > 0
    assert len(r["rust_bank_per_controller_us"]) == len(r["bank_sizes"])
    assert r["numpy_single_us"] > r["rust_single_us"] > 0
