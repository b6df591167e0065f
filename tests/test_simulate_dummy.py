"""Closed-loop runner with a dummy controller; progress bar; paper figures."""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from omrctl.world.plant import PHI, Plant, PlantParams, SensorNoise, Vec3
from omrctl.core.progress import Progress, format_seconds
from omrctl.world.references import Circle, FigureEight, sample_reference
from omrctl.loop import SimResult, simulate


@dataclass
class DummyOut:
    u: Vec3
    u_a: Vec3
    u_s: Vec3
    switch: float
    s: Vec3
    eps: Vec3
    e: Vec3
    rho: Vec3
    det: float
    s_hat: Vec3
    eta_hat: Vec3
    saturated: bool
    funnel_violated: bool
    gain_capped: bool
    force_scale: float = 1.0
    traction_limited: bool = False


class ComputedTorquePD:
    """World-frame PD plus model feed-forward, mapped to voltages through H^-T.

    Wanted generalised force F = M (xi_d_ddot - kp e - kd e_dot) + r^-2 H^T I_b H xi_dot
    (h is ignored); wheel forces f = H^-T F from (7); voltages u_i = (r f_i + b_i w_i)/a_i
    from (9)-(10).  rho follows (15) with Case 1's constants so the funnel is checked.
    """

    def __init__(self, p: PlantParams | None = None, kp: float = 25.0, kd: float = 10.0,
                 nan_after: float | None = None) -> None:
        self.p = p if p is not None else PlantParams()
        self.kp, self.kd = kp, kd
        self.nan_after = nan_after
        self.seen: list[tuple[Vec3, Vec3]] = []

    def step(self, t: float, xi: Vec3, xi_dot: Vec3, xi_d: Vec3, xi_d_dot: Vec3,
             xi_d_ddot: Vec3) -> DummyOut:
        p = self.p
        self.seen.append((xi, xi_dot))
        e = (xi[0] - xi_d[0], xi[1] - xi_d[1], xi[2] - xi_d[2])
        ed = (xi_dot[0] - xi_d_dot[0], xi_dot[1] - xi_d_dot[1], xi_dot[2] - xi_d_dot[2])
        acc = [xi_d_ddot[i] - self.kp * e[i] - self.kd * ed[i] for i in range(3)]
        F = (p.m * acc[0], p.m * acc[1], p.J * acc[2])
        u = []
        for i, ph in enumerate(PHI):
            s, c = math.sin(xi[2] + ph), math.cos(xi[2] + ph)
            f = (2.0 / 3.0) * (-s * F[0] + c * F[1] + F[2] / (2.0 * p.l))
            om = (-s * xi_dot[0] + c * xi_dot[1] + p.l * xi_dot[2]) / p.r
            u.append((p.r * f + p.b[i] * om) / p.a[i])
        if self.nan_after is not None and t > self.nan_after:
            u[1] = float("nan")
        r = 0.45 * math.exp(-0.5 * t) + 0.05
        rho = (r, r, r)
        viol = any(abs(x) >= r for x in e)
        uu = (u[0], u[1], u[2])
        z = (0.0, 0.0, 0.0)
        return DummyOut(uu, uu, z, 1.0, ed, e, e, rho, 4.0, z, z, False, viol, False)


def test_tracks_the_paper_circle_and_fills_arrays() -> None:
    res = simulate(ComputedTorquePD(), duration=20.0, rate_hz=1000.0, progress=False)
    n = 20001
    assert res.completed and res.n_samples == n
    for name in ("xi", "xi_dot", "xi_d", "xi_d_dot", "xi_d_ddot", "u", "u_a", "u_s", "s",
                 "eps", "e", "rho", "s_hat"):
        arr = getattr(res, name)
        assert arr.shape == (n, 3), name
        assert np.isfinite(arr).all(), name
    for name in ("t", "switch", "det", "saturated", "funnel_violated"):
        assert getattr(res, name).shape == (n,), name
    np.testing.assert_allclose(np.diff(res.t), 1e-3, rtol=1e-9)
    assert res.t[-1] == pytest.approx(20.0)
    p, v, a = sample_reference(Circle(), res.t[::997])
    np.testing.assert_allclose(res.xi_d[::997], p, atol=1e-15)
    np.testing.assert_allclose(res.xi_d_ddot[::997], a, atol=1e-15)
    np.testing.assert_array_equal(res.xi[0], [0.1, 0.1, 0.1])
    np.testing.assert_allclose(res.e, res.tracking_error, atol=1e-15)  # no noise/delay
    m = res.metrics
    assert m.funnel_held and not res.funnel_violated.any()
    assert max(m.tail_max_abs_e) < 5e-3
    assert 0.8 <= m.max_ratio[0] < 0.85  # e_1(0) / rho(0) = 0.4 / 0.5
    assert m.switch_share == 1.0 and m.finite
    # with the unknown h left uncompensated, the tail error is small but not zero
    assert m.tail_max_abs_e[1] > 1e-5


def test_a_paper_length_run_records_every_step() -> None:
    # the loop's speed is measured by benches/compare_python.py, not asserted here
    res = simulate(ComputedTorquePD(), duration=20.0, rate_hz=1000.0, progress=False)
    assert res.completed and res.n_samples == 20001 and res.wall_time > 0.0


def test_recorded_u_is_what_the_plant_received() -> None:
    res = simulate(ComputedTorquePD(), duration=1.0, rate_hz=200.0, progress=False)
    replay = Plant(xi0=(0.1, 0.1, 0.1))
    for k in range(res.n_samples - 1):  # last sample's u is not applied
        np.testing.assert_allclose(replay.xi, res.xi[k], atol=1e-14)
        replay.advance(res.u[k].tolist(), 1.0 / 200.0)
    np.testing.assert_allclose(replay.xi, res.xi[-1], atol=1e-14)
    # at 200 Hz each ZOH interval is split into 5 RK4 steps of 1 ms
    assert replay.t == pytest.approx(1.0)


def test_nonfinite_output_stops_and_truncates() -> None:
    res = simulate(ComputedTorquePD(nan_after=0.5), duration=2.0, rate_hz=100.0,
                   progress=False)
    assert not res.completed
    assert res.n_samples == 52  # t = 0 .. 0.51; the NaN sample is kept
    assert math.isnan(res.u[-1, 1]) and not res.metrics.finite
    d = res.metrics.to_dict()
    assert d["max_abs_u"][1] is None
    # the NaN u was never applied, so the ZOH energy over [0, t_end] stays finite
    assert d["control_energy"] is not None and d["control_energy"] > 0.0


def test_measurement_delay_and_noise() -> None:
    ctl = ComputedTorquePD()
    res = simulate(ctl, duration=0.5, rate_hz=100.0, delay_steps=3, progress=False)
    seen = np.array([s[0] for s in ctl.seen])
    np.testing.assert_array_equal(seen[3:], res.xi[:-3])
    np.testing.assert_array_equal(seen[:3], np.repeat(res.xi[:1], 3, axis=0))

    ctl2 = ComputedTorquePD()
    noisy = simulate(ctl2, duration=2.0, rate_hz=200.0, progress=False,
                     noise=SensorNoise(sigma_xi=1e-3, sigma_xi_dot=1e-2, seed=1))
    diff = noisy.e - noisy.tracking_error  # controller's view vs truth
    assert 5e-4 < diff.std() < 2e-3
    assert noisy.metrics.funnel_held


def test_disturbance_and_other_reference() -> None:
    d = (2.0, -1.0, 0.2)
    ref = FigureEight(a=0.4, omega=0.5)
    res = simulate(ComputedTorquePD(), reference=ref, xi0=(0.0, 0.0, 0.0), duration=6.0,
                   rate_hz=500.0, disturbance=lambda t: d, progress=False)
    plain = simulate(ComputedTorquePD(), reference=ref, xi0=(0.0, 0.0, 0.0), duration=6.0,
                     rate_hz=500.0, progress=False)
    # an unmodelled constant force leaves a PD steady-state offset ~ d / (m kp)
    tail = res.t > 4.0
    offset = res.tracking_error[tail].mean(axis=0) - plain.tracking_error[tail].mean(axis=0)
    np.testing.assert_allclose(offset, [2.0 / 250.0, -1.0 / 250.0, 0.2 / 12.5], rtol=0.15)


def test_npz_roundtrip(tmp_path: Path) -> None:
    res = simulate(ComputedTorquePD(), duration=0.5, rate_hz=100.0, progress=False,
                   label="case 1")
    path = res.to_npz(tmp_path / "run.npz")
    back = SimResult.from_npz(path)
    for name in ("t", "xi", "u", "rho", "switch", "saturated", "det", "s_hat"):
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name))
    assert back.metrics == res.metrics
    assert back.label == "case 1" and back.rate_hz == 100.0 and back.completed
    assert back.meta["duration"] == 0.5


def test_progress_bar_modes(capsys: pytest.CaptureFixture[str]) -> None:
    buf = io.StringIO()
    bar = Progress(1000, enabled=True, stream=buf, refresh=0.0)
    for k in range(0, 1001, 100):
        bar.update(k)
    bar.close()
    out = buf.getvalue()
    assert "100.0%" in out and "ETA" in out and out.endswith("\n")

    quiet = io.StringIO()  # not a TTY -> automatic mode stays silent
    bar = Progress(1000, enabled=None, stream=quiet)
    assert bar.next_check > 1000
    bar.update(500)
    bar.close()
    assert quiet.getvalue() == ""

    off = io.StringIO()
    bar = Progress(10, enabled=False, stream=off)
    bar.update(5)
    bar.close()
    assert off.getvalue() == ""
    assert format_seconds(75.2) == "1:15" and format_seconds(3725) == "1:02:05"

    simulate(ComputedTorquePD(), duration=0.2, rate_hz=1000.0, progress=True)
    assert "100.0%" in capsys.readouterr().err
    simulate(ComputedTorquePD(), duration=0.2, rate_hz=1000.0)
    assert capsys.readouterr().err == ""


def test_paper_figures_are_written(tmp_path: Path) -> None:
    from omrctl.view.plots import paper_figures

    c1 = simulate(ComputedTorquePD(), duration=2.0, rate_hz=200.0, progress=False,
                  label="case 1")
    c2 = simulate(ComputedTorquePD(kp=64.0, kd=16.0), duration=2.0, rate_hz=200.0,
                  progress=False, label="case 2")
    paths = paper_figures(c1, c2, tmp_path / "figs", dpi=60)
    assert [p.name for p in paths] == [f"fig{i}.png" for i in range(3, 9)]
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
