"""The one closed loop (omrctl.loop): rows and blocks, failures, hooks, plants, the
streaming metrics, and the package's promise of the deprecated paths."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings
from typing import Any

import numpy as np
import pytest

import omrctl
from omrctl.loop import Accumulate, Delayed, Held, Noisy, Recorder, SupplyLimit, run, simulate
from omrctl.loop.baselines import PID, Funnel, PIDBank, PIDGains
from omrctl.loop.metrics import MetricsAccumulator, compute_metrics
from omrctl.world.plant import Plant, PlantBank, PlantParams, SensorNoise
from omrctl.world.references import Circle


def _rows_run(blocks: Any, plant: Any, xi0: np.ndarray, **kw: Any) -> tuple[Any, dict[str, np.ndarray]]:
    n = xi0.shape[0]
    acc = MetricsAccumulator(n, t_end=2.0, tail_window=0.5, period=1e-3)
    rec = Recorder(("t", "xi", "u_plant", "alive"))
    loop = run(
        blocks,
        plant,
        Circle(),
        rate_hz=1000.0,
        duration=2.0,
        xi0=xi0,
        observers=[Accumulate(acc, Funnel().rho), rec],
        **kw,
    )
    return loop, {"summary": acc.summary(), **rec.arrays()}  # type: ignore[dict-item]


def test_banks_on_row_slices_are_the_single_runs_bit_for_bit() -> None:
    """A ControllerBank of two rows and a PID bank of one, on a PlantBank of three,
    against each controller alone on the scalar plant (the same numbers in both
    backends, since numpy's sin/cos are math's here; to round-off in any case)."""
    params = [omrctl.Params.paper(1, seed=s) for s in (3, 4)]
    xi0 = np.array([[0.1, 0.1, 0.1], [0.15, 0.05, 0.0], [0.12, 0.1, 0.05]])
    blocks = [(omrctl.ControllerBank(params), slice(0, 2)), (PIDBank(PIDGains.from_bandwidth(5.0), 1), slice(2, 3))]
    loop, rows = _rows_run(blocks, PlantBank(n=3), xi0)
    assert loop.alive.all() and loop.errors == [None] * 3
    singles = [omrctl.Controller(params[0]), omrctl.Controller(params[1]), PID(PIDGains.from_bandwidth(5.0))]
    for i, ctrl in enumerate(singles):
        res = simulate(ctrl, xi0=xi0[i], duration=2.0, progress=False)
        np.testing.assert_allclose(rows["xi"][:, i], res.xi, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(rows["u_plant"][:, i], res.u, rtol=1e-12, atol=1e-14)


def test_the_block_size_does_not_change_a_number() -> None:
    xi0 = np.array([[0.1, 0.1, 0.1], [0.15, 0.05, 0.0]])
    out = []
    for size in (1, 7, 256, 5000):
        bank = omrctl.ControllerBank(omrctl.Params.paper(1), n=2)
        out.append(_rows_run(bank, PlantBank(n=2), xi0, block_size=size)[1]["summary"])
    for other in out[1:]:
        for k in out[0]:
            np.testing.assert_array_equal(other[k], out[0][k], err_msg=k)


class _BreaksRow:
    """A bank that returns a NaN voltage for one row from t >= t_bad on."""

    def __init__(self, n: int, row: int, t_bad: float) -> None:
        self.bank = omrctl.ControllerBank(omrctl.Params.paper(1), n=n)
        self.row, self.t_bad = row, t_bad

    def __len__(self) -> int:
        return len(self.bank)

    def step(self, t: float, *args: Any) -> Any:
        out = self.bank.step(t, *args)
        if t >= self.t_bad:
            out.u[self.row] = np.nan
        return out


def test_a_failed_row_is_parked_and_the_others_go_on() -> None:
    xi0 = np.array([[0.1, 0.1, 0.1], [0.15, 0.05, 0.0], [0.12, 0.1, 0.05]])
    loop, rows = _rows_run(_BreaksRow(3, 1, 0.5), PlantBank(n=3), xi0)
    assert loop.alive.tolist() == [True, False, True]
    assert loop.errors == [None, "voltage not finite", None]
    assert loop.fail_time[1] == 0.5 and np.isnan(loop.fail_time[[0, 2]]).all()
    k = round(0.5 * 1000)
    assert not rows["alive"][k:, 1].any() and rows["alive"][:k, 1].all()
    assert (rows["u_plant"][k:, 1] == 0.0).all()  # parked: no voltage, on the reference
    ok_loop, ok = _rows_run(omrctl.ControllerBank(omrctl.Params.paper(1), n=3), PlantBank(n=3), xi0)
    for i in (0, 2):
        np.testing.assert_array_equal(rows["xi"][:, i], ok["xi"][:, i])
    assert ok_loop.alive.all()


class _RejectsLate:
    """A controller whose steps from t >= 0.3 s are rejected."""

    def __init__(self) -> None:
        self.inner = omrctl.Controller(omrctl.Params.paper(1))

    def step(self, t: float, *args: Any) -> Any:
        if t >= 0.3:
            raise omrctl.StepError("input `xi[0]` is not finite")
        return self.inner.step(t, *args)


def test_one_row_stops_at_a_rejected_step_and_keeps_the_message() -> None:
    res = simulate(_RejectsLate(), duration=1.0, progress=False)
    assert not res.completed and res.error == "input `xi[0]` is not finite"
    assert res.n_samples == 301 and np.isnan(res.u[-1]).all() and np.isfinite(res.u[:-1]).all()
    assert np.isfinite(res.xi).all()  # the state of the last sample is kept


def test_sensors_compose_and_the_supply_limits_what_the_plant_gets() -> None:
    ctrl_a = omrctl.Controller(omrctl.Params.paper(1))
    ctrl_b = omrctl.Controller(omrctl.Params.paper(1))
    a = simulate(ctrl_a, duration=0.5, progress=False, noise=SensorNoise(1e-3, 1e-2, seed=2), delay_steps=2)
    rec = Recorder(("t", "xi", "u_plant"))
    run(
        ctrl_b,
        Plant(),
        Circle(),
        rate_hz=1000.0,
        duration=0.5,
        xi0=(0.1, 0.1, 0.1),
        sensor=Delayed(2, Noisy(SensorNoise(1e-3, 1e-2, seed=2))),
        observers=[rec],
    )
    np.testing.assert_array_equal(rec.arrays()["xi"][:, 0], a.xi)

    held = Held(0.1, 0.05)
    seen: list[Any] = []

    class Spy:
        def __init__(self) -> None:
            self.inner = omrctl.Controller(omrctl.Params.paper(1))

        def step(self, t: float, xi: Any, *rest: Any) -> Any:
            seen.append(tuple(xi))
            return self.inner.step(t, xi, *rest)

    rec2 = Recorder(("t", "u", "u_plant", "limited"))
    run(
        Spy(),
        Plant(),
        Circle(),
        rate_hz=1000.0,
        duration=0.3,
        xi0=(0.1, 0.1, 0.1),
        sensor=held,
        actuator=SupplyLimit(3.0),
        observers=[rec2],
    )
    assert len(set(seen[100:150])) == 1 and seen[99] != seen[100] != seen[152]  # stale for 50 ms
    r = rec2.arrays()
    assert np.abs(r["u_plant"]).max() <= 3.0 < np.abs(r["u"]).max()
    assert r["limited"][:, 0].any()


def test_a_plant_of_one_row_of_arrays_drives_a_single_controller() -> None:
    a = simulate(omrctl.Controller(omrctl.Params.paper(2)), duration=1.0, progress=False)
    b = simulate(omrctl.Controller(omrctl.Params.paper(2)), plant=PlantBank(n=1), duration=1.0, progress=False)
    np.testing.assert_allclose(b.xi, a.xi, rtol=1e-12, atol=1e-14)
    c = simulate(
        omrctl.Controller(omrctl.Params.paper(2)),
        plant=Plant(PlantParams()),
        disturbance=lambda t: (5.0, 0.0, 0.0),
        duration=1.0,
        progress=False,
    )
    assert np.abs(c.xi - a.xi).max() > 1e-4  # the disturbance reached the copy of the plant


def test_the_streaming_metrics_are_compute_metrics_in_blocks() -> None:
    rng = np.random.default_rng(0)
    n = 3001
    t = np.arange(n) * 1e-3
    e = rng.normal(size=(n, 3)) * 0.01
    rho = np.full((n, 3), 0.05)
    u = rng.normal(size=(n, 3))
    q = rng.uniform(0, 1, n)
    want = compute_metrics(t, e, rho, u, q, tail_window=1.0)
    acc = MetricsAccumulator(1, t_end=t[-1], tail_window=1.0)
    for s in range(0, n, 333):
        acc.update(
            t[s : s + 333], e[s : s + 333, None], rho[s : s + 333, None], u[s : s + 333, None], q[s : s + 333, None]
        )
    assert acc.metrics(0) == want
    summ = acc.summary()
    assert summ["iae"][0] == pytest.approx(sum(want.iae), rel=1e-12)
    assert summ["rms"][0] == pytest.approx(math.sqrt(sum(r * r for r in want.rms)), rel=1e-12)
    assert summ["chatter"][0] == max(want.chattering_index)
    assert summ["switch_share"][0] == want.switch_share <= 1.0


def test_the_old_module_path_still_works_with_a_warning() -> None:
    assert callable(omrctl.simulate)
    import omrctl.loop as m

    assert m.simulate is omrctl.simulate
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        from omrctl.simulate import SimResult
        from omrctl.simulate import simulate as old_simulate

        assert old_simulate is omrctl.simulate and SimResult is omrctl.SimResult
    assert any(issubclass(x.category, DeprecationWarning) and "omrctl.loop" in str(x.message) for x in w)
    assert callable(omrctl.simulate)  # importing the old path did not replace the function
    code = "import warnings; warnings.simplefilter('error'); from omrctl.evaluate import evaluate"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode != 0 and "omrctl.studies.eval" in proc.stderr
    code = "from omrctl.evaluate import evaluate; import omrctl.studies.eval as e; print(evaluate is e.evaluate)"
    proc = subprocess.run([sys.executable, "-W", "ignore", "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.strip() == "True", proc.stderr
