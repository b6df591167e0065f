"""Top-view animation of a recorded run, and MuJoCo's rendered clip."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import omrctl
from omrctl.view.animate import animate, ffmpeg_available, frame_indices, robot_outline, write_video
from omrctl.world.plant import PHI, PlantParams
from omrctl.loop import SimResult

_GL_PROBE = (
    "import omrctl.world.mujoco, mujoco; "
    "mujoco.Renderer(mujoco.MjModel.from_xml_string('<mujoco/>'), 8, 8).close()"
)


def _require(missing: str | None) -> None:
    """Skip with the reason where a system dependency is missing, except under
    OMRCTL_REQUIRE_SYSTEM_DEPS=1 (scripts/test installs them and sets it), where it fails."""
    if missing is None:
        return
    if os.environ.get("OMRCTL_REQUIRE_SYSTEM_DEPS") == "1":
        pytest.fail(missing)
    pytest.skip(missing)


@pytest.fixture(scope="module")
def offscreen_gl() -> None:
    """An offscreen OpenGL context can be opened (probed once, in a child process).

    Errors of the renderer itself are never turned into skips: only this probe decides.
    """
    probe = subprocess.run([sys.executable, "-c", _GL_PROBE], capture_output=True, text=True, timeout=120)
    why = "no offscreen OpenGL here: " + (probe.stderr.strip().splitlines() or ["?"])[-1]
    _require(None if probe.returncode == 0 else why)


@pytest.fixture(scope="module")
def run() -> SimResult:
    return omrctl.simulate(omrctl.Controller(omrctl.Params.paper(1)), xi0=(0.1, 0.1, 0.1), duration=1.0,
                           progress=False, label="Case 1")


def test_frame_indices_follow_the_clock() -> None:
    t = np.arange(1001) * 1e-3
    idx = frame_indices(t, fps=10.0)
    assert idx.tolist() == list(range(0, 1001, 100))
    fast = frame_indices(t, fps=10.0, speed=2.0)
    assert fast.tolist() == [0, 200, 400, 600, 800, 1000]
    odd = frame_indices(np.arange(1050) * 1e-3, fps=10.0)
    assert odd[-1] == 1049  # the last sample is always shown
    with pytest.raises(ValueError, match="fps"):
        frame_indices(t, fps=0.0)


def test_robot_outline_puts_the_wheels_at_phi_along_t_i() -> None:
    robot = PlantParams()
    centre, wheels, head = robot_outline((1.0, 2.0, 0.5), robot)
    assert centre.tolist() == [1.0, 2.0]
    for poly, phi in zip(wheels, PHI):
        a = 0.5 + phi
        mid = poly.mean(axis=0)
        np.testing.assert_allclose(mid, [1.0 + 0.4 * math.cos(a), 2.0 + 0.4 * math.sin(a)], atol=1e-12)
        long_side = poly[0] - poly[1]  # 2 r along the rolling direction t_i
        np.testing.assert_allclose(long_side, 2 * 0.05 * np.array([-math.sin(a), math.cos(a)]), atol=1e-12)
    np.testing.assert_allclose(head[1] - head[0], 0.24 * np.array([math.cos(0.5), math.sin(0.5)]), atol=1e-12)


def test_gif_has_one_frame_per_tick_and_shows_the_robot_moving(run: SimResult, tmp_path: Path) -> None:
    path = animate(run, tmp_path / "run.gif", fps=10.0, dpi=50, progress=False)
    with Image.open(path) as im:
        assert im.n_frames == 11
        assert im.info["duration"] == 100
        im.seek(0)
        first = np.asarray(im.convert("RGB"), dtype=float)
        im.seek(10)
        last = np.asarray(im.convert("RGB"), dtype=float)
    assert np.abs(first - last).mean() > 0.5  # the robot and the cursor moved


def test_bad_paths_and_settings_are_refused(run: SimResult, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="gif or .mp4"):
        animate(run, tmp_path / "run.avi")
    with pytest.raises(ValueError, match="dpi"):
        animate(run, tmp_path / "run.gif", dpi=0)
    with pytest.raises(ValueError, match="no frames"):
        write_video(iter([]), tmp_path / "empty.gif", 10.0)



def test_mp4_without_ffmpeg_says_so(run: SimResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(omrctl.view.animate, "ffmpeg_available", lambda: False)
    with pytest.raises(RuntimeError, match="ffmpeg"):
        animate(run, tmp_path / "run.mp4")
    assert not (tmp_path / "run.mp4").exists()


def test_mp4_when_ffmpeg_is_there(run: SimResult, tmp_path: Path) -> None:
    _require(None if ffmpeg_available() else "ffmpeg is not on PATH (needed for .mp4)")
    path = animate(run, tmp_path / "run.mp4", fps=10.0, dpi=50, progress=False)
    assert path.stat().st_size > 1000


@pytest.mark.usefixtures("offscreen_gl")
def test_mujoco_clip_renders_the_recorded_poses(tmp_path: Path) -> None:
    from omrctl.world.mujoco import MujocoPlant
    from omrctl.view.render import render_clip

    plant = MujocoPlant(record_every=0.1)
    omrctl.simulate(omrctl.Controller(omrctl.Params.paper(1)), plant=plant.single(),  # type: ignore[arg-type]
                    xi0=(0.1, 0.1, 0.1), duration=1.0, progress=False)
    assert len(plant.recorded_t) == 11
    path = render_clip(plant, tmp_path / "clip.gif", width=160, height=120, progress=False,
                       reference_xy=[[0.5, 0.0], [0.0, 0.5]])
    with Image.open(path) as im:
        assert im.n_frames == 11 and im.size == (160, 120)
        im.seek(0)
        first = np.asarray(im.convert("RGB"), dtype=float)
        im.seek(10)
        last = np.asarray(im.convert("RGB"), dtype=float)
    assert first.std() > 5.0  # a scene, not a blank image
    assert np.abs(first - last).mean() > 0.5
    with pytest.raises(ValueError, match="record"):
        render_clip(MujocoPlant(), tmp_path / "none.gif")


def _cli(argv: list[str]) -> int:
    import argparse

    from omrctl.app.animate_command import add_arguments, run_command

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return run_command(parser.parse_args(argv))


def test_command_animates_a_saved_run_or_runs_a_case(run: SimResult, tmp_path: Path) -> None:
    saved = run.to_npz(tmp_path / "run.npz")
    assert _cli([str(saved), "--out", str(tmp_path / "saved.gif"), "--fps", "5", "--no-progress"]) == 0
    with Image.open(tmp_path / "saved.gif") as im:
        assert im.n_frames == 6
    assert _cli(["--case", "2", "--duration", "0.5", "--fps", "4", "--out", str(tmp_path / "case2.gif"),
                 "--no-progress"]) == 0
    with Image.open(tmp_path / "case2.gif") as im:
        assert im.n_frames == 3
    with pytest.raises(ValueError, match="--render"):
        _cli(["--render", str(tmp_path / "clip.gif")])
    with pytest.raises(ValueError, match="--fps"):
        _cli(["--fps", "0"])


@pytest.mark.usefixtures("offscreen_gl")
def test_command_runs_and_renders_on_mujoco(tmp_path: Path) -> None:
    argv = ["--plant", "mujoco", "--duration", "0.5", "--fps", "4", "--out", str(tmp_path / "top.gif"),
            "--render", str(tmp_path / "clip.gif"), "--no-progress"]
    assert _cli(argv) == 0
    for name in ("top.gif", "clip.gif"):
        with Image.open(tmp_path / name) as im:
            assert im.n_frames == 3
