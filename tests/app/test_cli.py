"""The command line: ``omrctl params dump/check``, ``omrctl simulate`` and ``omrctl animate``,
called through :func:`omrctl.app.cli.main`."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import omrctl
from omrctl.app.cli import main
from omrctl.core.params_io import load_params
from omrctl.loop import SimResult

HEADLINE = {
    "command", "preset", "case", "seed", "params_file", "overrides", "plant", "rate_hz", "duration_s", "completed",
    "error", "funnel_held", "max_ratio", "tail_max_abs_e", "tail_window_s", "iae", "control_energy",
    "chattering_index", "switch_share", "switch_threshold", "max_abs_u", "wall_time_s", "metrics",
}  # fmt: skip


@pytest.mark.parametrize("fmt", ["toml", "json"])
@pytest.mark.parametrize("case", [1, 2])
@pytest.mark.parametrize("preset", ["paper", "recommended"])
def test_params_dump_then_check_round_trips(
    preset: str, case: int, fmt: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["params", "dump", "--preset", preset, "--case", str(case), "--format", fmt]) == 0
    path = tmp_path / f"mine.{fmt}"
    path.write_text(capsys.readouterr().out)
    expected = omrctl.Params.paper(case) if preset == "paper" else omrctl.Params.recommended(case)
    got = load_params(path).params.to_dict()
    for k, v in expected.to_dict().items():
        assert np.asarray(got[k]).tobytes() == np.asarray(v).tobytes(), k
    assert main(["params", "check", str(path)]) == 0
    out = capsys.readouterr().out.strip()
    assert (
        out.startswith(f"{path}: ok: {preset} preset, Case {case}")
        and f"0 of {len(omrctl.Params.FIELDS)} parameters differ" in out
    )
    assert "\n" not in out


def test_params_check_names_the_file_and_the_field(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "robot.toml"
    path.write_text('preset = "recommended"\n[params]\nk_s = -2.0\n')
    assert main(["params", "check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"omrctl: {path}: [params]: invalid parameter `k_s`"), err
    path.write_text("[params]\nlambda = 1.0\n")
    assert main(["params", "check", str(path)]) == 2
    assert "unknown key `lambda` (did you mean `lambda_s`?)" in capsys.readouterr().err
    assert main(["params", "check", str(tmp_path / "missing.toml")]) == 2
    assert "missing.toml" in capsys.readouterr().err


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One 1 s run at 200 Hz on plant (11) from a file that changes the robot and a gain."""
    d = tmp_path_factory.mktemp("simulate")
    (d / "robot.toml").write_text('preset = "recommended"\ncase = 2\n[model]\nm = 12.0\n[params]\nk_s = 25.0\n')
    argv = ["simulate", "--params", str(d / "robot.toml"), "--plant", "model", "--rate", "200", "--duration", "1",
            "--out", str(d / "run"), "--no-animation", "--no-progress", "--check"]  # fmt: skip
    assert main(argv) == 0
    return d


def test_simulate_writes_the_metrics_and_holds_the_funnel(run_dir: Path) -> None:
    report = json.loads((run_dir / "run" / "metrics.json").read_text())
    assert set(report) == HEADLINE
    assert (report["preset"], report["case"], report["plant"]) == ("recommended", 2, "model")
    assert (report["rate_hz"], report["duration_s"], report["overrides"]) == (200.0, 1.0, ["k_s"])
    assert report["completed"] and report["funnel_held"]
    assert max(report["max_ratio"]) < 1.0
    assert report["metrics"]["n_samples"] == 201
    assert 0.0 <= report["switch_share"] <= 1.0 and report["control_energy"] > 0.0
    names = {p.name for p in (run_dir / "run").iterdir()}
    assert names == {"metrics.json", "params.toml", "result.npz", "log.csv", "errors.png", "control.png", "switch.png",
                     "trajectory.png"}  # fmt: skip


def test_simulate_uses_the_files_robot_for_the_prior_and_the_plant(run_dir: Path) -> None:
    used = load_params(run_dir / "run" / "params.toml")
    model = omrctl.RobotModel.paper().replace(m=12.0)
    assert used.model == model and used.params.k_s == 25.0
    # the prior is the model's, not the paper robot's ...
    np.testing.assert_array_equal(used.params.theta_a_prior, model.theta_a)
    assert used.changed() == ("k_s",)
    # ... and so is the plant that was simulated
    res = SimResult.from_npz(run_dir / "run" / "result.npz")
    assert res.meta["plant_params"].startswith("PlantParams(m=12.0, J=0.5")


def test_simulate_check_fails_a_run_that_leaves_the_funnel(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """0.2 V cannot follow the circle: the x error outgrows rho(t) within the second, and
    --check says so (the run_dir fixture's run, which holds, passes --check with status 0)."""
    (tmp_path / "weak.json").write_text('{"preset": "recommended", "case": 2, "params": {"u_max": 0.2}}')
    argv = ["simulate", "--params", str(tmp_path / "weak.json"), "--rate", "200", "--duration", "1",
            "--out", str(tmp_path / "run"), "--no-animation", "--no-progress"]  # fmt: skip
    assert main([*argv, "--check"]) == 1
    assert "funnel NOT held" in capsys.readouterr().out
    report = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert report["funnel_held"] is False and max(report["max_ratio"]) >= 1.0


def test_simulate_refuses_bad_settings(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "c2.toml").write_text("case = 2\n")
    out = ["--out", str(tmp_path / "run"), "--no-progress"]
    assert main(["simulate", "--params", str(tmp_path / "c2.toml"), "--case", "1", *out]) == 2
    assert "`case` is 2 in the file but 1 was asked for" in capsys.readouterr().err
    for flag, value in (("--rate", "0"), ("--duration", "0"), ("--rate", "inf"), ("--duration", "nan")):
        with pytest.raises(SystemExit):
            main(["simulate", flag, value, *out])
        assert f"{flag} must be > 0 and finite" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()  # nothing was written
    (tmp_path / "taken").write_text("a file, not a directory")
    assert main(["simulate", "--duration", "0.1", "--out", str(tmp_path / "taken"), "--no-progress"]) == 2
    assert f"cannot write into {tmp_path / 'taken'}" in capsys.readouterr().err


def test_simulate_names_the_extras_it_misses(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    out = ["--duration", "0.1", "--rate", "200", "--out", str(tmp_path / "run"), "--no-progress"]
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco raises ImportError
    assert main(["simulate", "--plant", "mujoco", *out]) == 2
    assert "pip install 'omrctl[mujoco]'" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    assert main(["simulate", *out]) == 2
    assert "optional extra 'plot'" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_simulate_on_mujoco_with_the_animation(tmp_path: Path) -> None:
    if _no_mujoco():
        pytest.skip("mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')")
    argv = ["simulate", "--preset", "paper", "--case", "1", "--plant", "mujoco", "--rate", "200",
            "--duration", "0.5", "--out", str(tmp_path / "run"), "--no-progress", "--check"]  # fmt: skip
    assert main(argv) == 0
    report = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert report["plant"] == "mujoco" and report["completed"] and report["funnel_held"]
    assert report["seed"] == omrctl.PAPER_SEED and report["metrics"]["n_samples"] == 101
    from PIL import Image

    with Image.open(tmp_path / "run" / "run.gif") as gif:
        assert gif.n_frames == 7  # 12 frames a second over 0.5 s: t = 0, 1/12, ..., 0.5


def _no_mujoco() -> bool:
    try:
        from omrctl.world.mujoco import require_mujoco

        require_mujoco()
    except ImportError:
        return True
    return False


def test_animate_is_a_subcommand(run_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    gif = run_dir / "saved.gif"
    assert main(["animate", str(run_dir / "run" / "result.npz"), "--out", str(gif), "--fps", "4", "--no-progress"]) == 0
    assert gif.stat().st_size > 0 and str(gif) in capsys.readouterr().out
    assert main(["animate", "--fps", "0"]) == 2
    assert "--fps must be > 0" in capsys.readouterr().err


def test_params_without_a_subcommand_prints_its_help(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["params"]) == 2
    assert "{dump,check}" in capsys.readouterr().out
