"""Identification: the fit recovers a known robot on plant (11) through the sensor models,
the modulated integral resists coarse encoders, the condition number flags poor
excitation, the plan keeps its bounds, the grip shows where the log slips, and the
commands chain (plan -> simulate --play -> fit, simulate -> plot)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import omrctl
from omrctl.studies.identify import COND_WARN, PlanSpec, fit, plan, simulate_profile, wheel_force_limit
from omrctl.studies.identify.study import differentiated_fit
from omrctl.loop.log import Log, LogError, Playback, RawTap, SensorSpec, log_of_run, read_log, read_profile
from omrctl.world.plant import Plant, PlantParams

ROBOT = PlantParams(m=6.0, J=0.21, r=0.04, l=0.25, a=(0.15, 0.12, 0.18), b=(0.006, 0.009, 0.005))
"""A robot that is not the paper's."""


def _log(robot: PlantParams, t: np.ndarray, u: np.ndarray, spec: SensorSpec | None = None, seed: int = 1) -> Log:
    tap = RawTap(spec or SensorSpec(), 1000.0, seed=seed)
    res = omrctl.simulate(
        Playback(t, u), plant=Plant(robot, h=None), xi0=(0.0, 0.0, 0.0), duration=float(t[-1]), sensor=tap,
        progress=False,
    )  # fmt: skip
    return log_of_run(tap, res, closed_loop=False)


@pytest.fixture(scope="module")
def profile() -> tuple[np.ndarray, np.ndarray]:
    t, u, _ = plan(ROBOT, PlanSpec(duration=10.0))
    return t, u


def _rel(fitted: PlantParams, truth: PlantParams) -> dict[str, float]:
    pairs = {"J": (fitted.J, truth.J)}
    pairs |= {f"a{i + 1}": (fitted.a[i], truth.a[i]) for i in range(3)}
    pairs |= {f"b{i + 1}": (fitted.b[i], truth.b[i]) for i in range(3)}
    return {k: abs(f / t - 1.0) for k, (f, t) in pairs.items()}


def test_fit_recovers_a_known_robot_on_plant_11(profile: tuple[np.ndarray, np.ndarray]) -> None:
    res = fit(_log(ROBOT, *profile), r=ROBOT.r, l=ROBOT.l, m=ROBOT.m, bootstrap=50)
    assert max(_rel(res.robot, ROBOT).values()) < 0.005
    assert res.cond < COND_WARN and not res.warnings
    for name, (lo, hi) in res.ci.items():
        assert lo < res.values()[name] < hi and hi - lo < 0.05 * res.values()[name]


def test_only_ratios_are_identified_m_sets_the_scale(profile: tuple[np.ndarray, np.ndarray]) -> None:
    """Doubling the given m doubles every fitted constant: the log fixes a_i / m etc."""
    log = _log(ROBOT, *profile)
    one = fit(log, r=ROBOT.r, l=ROBOT.l, m=ROBOT.m, bootstrap=0)
    two = fit(log, r=ROBOT.r, l=ROBOT.l, m=2.0 * ROBOT.m, bootstrap=0)
    for k, v in one.values().items():
        assert two.values()[k] == pytest.approx(2.0 * v, rel=1e-9)


def test_the_modulated_integral_resists_coarse_encoders(profile: tuple[np.ndarray, np.ndarray]) -> None:
    """Ablation: at 256 counts/rev the fit (no derivative) stays within 1 %; the end-velocity
    form (one derivative) and the acceleration form (two) are each worse."""
    log = _log(ROBOT, *profile, spec=SensorSpec(counts_per_rev=256))
    mod = max(_rel(fit(log, r=ROBOT.r, l=ROBOT.l, m=ROBOT.m, bootstrap=0).robot, ROBOT).values())
    ends = max(_rel(fit(log, r=ROBOT.r, l=ROBOT.l, m=ROBOT.m, bootstrap=0, form="endpoints").robot, ROBOT).values())
    d = differentiated_fit(log, ROBOT.r, ROBOT.l, ROBOT.m)
    diff = max(
        abs(d[k] / v - 1.0) for k, v in {"J": ROBOT.J, "a1": ROBOT.a[0], "b1": ROBOT.b[0], "b2": ROBOT.b[1]}.items()
    )
    assert mod < 0.01
    assert ends > 2.0 * mod and diff > 2.0 * mod


def test_poor_excitation_is_flagged() -> None:
    """The same voltage on every wheel of a robot whose wheels are almost alike mostly
    turns it: a_i and b_i are barely separated, and the fit says so; the plan's own
    signals (one per wheel) separate them.  With identical wheels the same voltage only
    turns the robot, the scale m is lost and the log is refused."""
    near = PlantParams(m=6.0, J=0.21, r=0.04, l=0.25, a=(0.15, 0.152, 0.148), b=(0.006,) * 3)
    t, u, _ = plan(near, PlanSpec(duration=10.0))
    same = np.repeat(u[:, :1], 3, axis=1)
    poor = fit(_log(near, t, same), r=near.r, l=near.l, m=near.m, bootstrap=0)
    good = fit(_log(near, t, u), r=near.r, l=near.l, m=near.m, bootstrap=0)
    assert poor.cond > COND_WARN and "poor excitation" in poor.warnings[0]
    assert good.cond < COND_WARN and good.warnings == []
    alike = PlantParams(m=6.0, J=0.21, r=0.04, l=0.25, a=(0.15,) * 3, b=(0.006,) * 3)
    with pytest.raises(LogError, match="poor excitation"):
        fit(_log(alike, t, same), r=alike.r, l=alike.l, m=alike.m, bootstrap=0)


@pytest.mark.parametrize("kind", ["multisine", "prbs"])
def test_the_plan_keeps_the_traction_and_workspace_bounds(kind: str) -> None:
    tight = PlanSpec(kind=kind, mu=0.3, radius=0.5)  # type: ignore[arg-type]
    loose = PlanSpec(kind=kind, mu=3.0, radius=50.0)  # type: ignore[arg-type]
    t, u, rep = plan(ROBOT, tight)
    xi, force = simulate_profile(ROBOT, t, u)
    limit = wheel_force_limit(ROBOT, tight.mu)
    assert np.abs(force).max() <= tight.margin * limit * (1 + 1e-9)
    assert np.hypot(xi[:, 0], xi[:, 1]).max() <= tight.radius
    assert abs(u.mean(axis=0)).max() < 1e-9 and np.abs(u[[0, -1]]).max() < 1e-9
    # ablation: planned for a grippy floor, the profile would exceed the slippery floor's limit
    t2, u2, _ = plan(ROBOT, loose)
    assert np.abs(simulate_profile(ROBOT, t2, u2)[1]).max() > limit
    assert rep.amplitude < np.abs(u2).max()


def test_the_workspace_bound_shrinks_the_profile() -> None:
    """Ablation: a 5 cm radius binds (the robot reaches it, and no farther); without it the
    same profile goes beyond 5 cm."""
    small, free = PlanSpec(radius=0.05), PlanSpec(radius=50.0)
    t, u, _ = plan(ROBOT, small)
    reach = np.hypot(*simulate_profile(ROBOT, t, u)[0][:, :2].T).max()
    assert 0.9 * small.radius < reach <= small.radius
    t2, u2, _ = plan(ROBOT, free)
    assert np.hypot(*simulate_profile(ROBOT, t2, u2)[0][:, :2].T).max() > 2.0 * small.radius


def test_pose_fixes_take_out_the_gyro_bias(profile: tuple[np.ndarray, np.ndarray]) -> None:
    """A 0.05 rad/s gyro bias: with pose fixes the fit estimates it and stays within 0.05 %;
    without fixes the heading drifts by 0.5 rad and the error grows (the isotropic M keeps
    it small: a slowly turning frame leaves the x-y equations nearly unchanged)."""
    import dataclasses

    log = _log(ROBOT, *profile, spec=SensorSpec(gyro_bias=0.05))
    with_fixes = fit(log, r=ROBOT.r, l=ROBOT.l, m=ROBOT.m, bootstrap=0)
    without = fit(dataclasses.replace(log, pose=None), r=ROBOT.r, l=ROBOT.l, m=ROBOT.m, bootstrap=0)
    assert with_fixes.signals is not None and with_fixes.signals.gyro_bias == pytest.approx(0.05, rel=0.01)
    e_with, e_without = max(_rel(with_fixes.robot, ROBOT).values()), max(_rel(without.robot, ROBOT).values())
    assert e_with < 5e-4 and e_without > 3.0 * e_with


def _run(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "omrctl", *argv], capture_output=True, text=True, timeout=300, check=False
    )


def test_plan_play_fit_from_the_command_line(tmp_path: Path) -> None:
    (tmp_path / "robot.toml").write_text(
        "[model]\nm = 6.0\nJ = 0.21\nr = 0.04\nl = 0.25\na = [0.15, 0.12, 0.18]\nb = [0.006, 0.009, 0.005]\n"
    )
    p = _run("identify", "plan", "--params", str(tmp_path / "robot.toml"), "--duration", "6", "--band", "0.5,3",
             "--out", str(tmp_path / "plan.csv"))  # fmt: skip
    assert p.returncode == 0, p.stderr
    s = _run("simulate", "--params", str(tmp_path / "robot.toml"), "--play", str(tmp_path / "plan.csv"),
             "--out", str(tmp_path / "run"), "--no-animation", "--no-progress")  # fmt: skip
    assert s.returncode == 0, s.stderr
    _, u, meta = read_profile(tmp_path / "plan.csv")
    log = read_log(tmp_path / "run" / "log.csv")
    assert meta["band_hz"] == "0.5-3" and log.reference is None and not log.outputs
    np.testing.assert_allclose(log.u, u[: log.n], atol=1e-9)
    f = _run("identify", "fit", str(tmp_path / "run" / "log.csv"), "--r", "0.04", "--l", "0.25", "--m", "6",
             "--bootstrap", "20", "--figure", str(tmp_path / "fit.png"))  # fmt: skip
    assert f.returncode == 0, f.stderr
    assert (tmp_path / "fit.png").stat().st_size > 0 and "[model]" in f.stdout


def test_plan_refuses_impossible_settings_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from omrctl.app.cli import main

    out = ["--out", str(tmp_path / "p.csv")]
    assert main(["identify", "plan", "--band", "3,1", *out]) == 2
    assert "band must satisfy 0 < f_lo < f_hi" in capsys.readouterr().err
    assert main(["identify", "plan", "--radius", "0.0001", *out]) == 2
    assert "no safe amplitude" in capsys.readouterr().err
    assert not (tmp_path / "p.csv").exists()
    assert main(["identify", "plan", *out]) == 0
    assert main(["identify", "fit", out[1], "--r", "0.05", "--l", "0.4", "--m", "10"]) == 2
    assert "a voltage profile" in capsys.readouterr().err


def test_plot_draws_a_closed_loop_log_and_an_open_loop_one(tmp_path: Path) -> None:
    s = _run("simulate", "--rate", "200", "--duration", "1", "--out", str(tmp_path / "run"), "--no-animation",
             "--no-progress")  # fmt: skip
    assert s.returncode == 0, s.stderr
    p = _run("plot", str(tmp_path / "run" / "log.csv"), "--out", str(tmp_path / "plots"))
    assert p.returncode == 0, p.stderr
    assert {f.name for f in (tmp_path / "plots").iterdir()} == {
        "trajectory.png",
        "control.png",
        "errors.png",
        "switch.png",
    }
    t = np.arange(2001) / 1000.0
    u = np.column_stack([np.sin(3 * t), np.cos(2 * t), -np.sin(t)])
    from omrctl.loop.log import write_log

    write_log(tmp_path / "open.csv", _log(ROBOT, t, u))
    q = _run("plot", str(tmp_path / "open.csv"), "--out", str(tmp_path / "open"))
    assert q.returncode == 0, q.stderr
    assert {f.name for f in (tmp_path / "open").iterdir()} == {"trajectory.png", "control.png"}


def test_no_slip_on_plant_11_gives_a_lower_bound(profile: tuple[np.ndarray, np.ndarray]) -> None:
    res = fit(_log(ROBOT, *profile), r=ROBOT.r, l=ROBOT.l, m=ROBOT.m, bootstrap=0)
    assert res.grip is not None and not res.grip.slipped
    assert res.grip.mu == pytest.approx(res.grip.max_force / wheel_force_limit(ROBOT, 1.0))


def test_slip_on_mujoco_shows_and_estimates_the_grip() -> None:
    """A profile planned for mu = 2 on a floor of mu = 0.3 slips: the fit says so, and the
    grip estimated with the constants of a log without slip is near 0.3; on a floor of
    mu = 2 the same profile does not slip and gives a lower bound below 2 (both sides)."""
    pytest.importorskip("mujoco", minversion="4", reason="mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')")
    from omrctl.studies.identify import estimate_grip
    from omrctl.loop.log.signals import signals_of
    from omrctl.studies.identify.study import excite, noisy_log
    from omrctl.world.mujoco.model import ModelOptions

    clean = fit(noisy_log(*excite(PlanSpec(duration=4.0, band=(0.5, 3.0))), 0), r=0.05, l=0.4, m=10.0, bootstrap=0)
    assert clean.grip is not None and not clean.grip.slipped and clean.warnings == []
    strong = PlanSpec(duration=4.0, mu=2.0, radius=3.0, band=(0.5, 3.0))
    out = {}
    for mu in (0.3, 2.0):
        log = noisy_log(*excite(strong, ModelOptions(mu=mu)), 0)
        out[mu] = estimate_grip(log, signals_of(log, 0.05, 0.4), clean.robot)
        if mu == 0.3:
            assert any("slip" in w for w in fit(log, r=0.05, l=0.4, m=10.0, bootstrap=0).warnings)
    assert out[0.3].slipped and 0.2 < out[0.3].mu < 0.5
    assert not out[2.0].slipped and 0.5 < out[2.0].mu < 2.0
