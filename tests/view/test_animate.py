"""omrctl.view.animate: the top-view animation of a recorded run."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import omrctl
from omrctl.loop import SimResult
from omrctl.view.animate import animate, ffmpeg_available, frame_indices, robot_outline, write_video
from omrctl.world.plant import PHI, PlantParams
from tests.system_deps import require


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
    for poly, phi in zip(wheels, PHI, strict=True):
        a = 0.5 + phi
        mid = poly.mean(axis=0)
        np.testing.assert_allclose(mid, [1.0 + 0.4 * math.cos(a), 2.0 + 0.4 * math.sin(a)], atol=1e-12)
        long_side = poly[0] - poly[1]  # 2 r along the rolling direction t_i
        np.testing.assert_allclose(long_side, 2 * 0.05 * np.array([-math.sin(a), math.cos(a)]), atol=1e-12)
    np.testing.assert_allclose(head[1] - head[0], 0.24 * np.array([math.cos(0.5), math.sin(0.5)]), atol=1e-12)


def test_gif_has_one_frame_per_tick_and_shows_the_robot_moving(case1_run: SimResult, tmp_path: Path) -> None:
    path = animate(case1_run, tmp_path / "run.gif", fps=10.0, dpi=50, progress=False)
    with Image.open(path) as im:
        assert im.n_frames == 11
        assert im.info["duration"] == 100
        im.seek(0)
        first = np.asarray(im.convert("RGB"), dtype=float)
        im.seek(10)
        last = np.asarray(im.convert("RGB"), dtype=float)
    assert np.abs(first - last).mean() > 0.5  # the robot and the cursor moved


def test_bad_paths_and_settings_are_refused(case1_run: SimResult, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"gif or \.mp4"):
        animate(case1_run, tmp_path / "run.avi")
    with pytest.raises(ValueError, match="dpi"):
        animate(case1_run, tmp_path / "run.gif", dpi=0)
    with pytest.raises(ValueError, match="no frames"):
        write_video(iter([]), tmp_path / "empty.gif", 10.0)


def test_mp4_without_ffmpeg_says_so(case1_run: SimResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(omrctl.view.animate, "ffmpeg_available", lambda: False)
    with pytest.raises(RuntimeError, match="ffmpeg"):
        animate(case1_run, tmp_path / "run.mp4")
    assert not (tmp_path / "run.mp4").exists()


def test_mp4_when_ffmpeg_is_there(case1_run: SimResult, tmp_path: Path) -> None:
    require(None if ffmpeg_available() else "ffmpeg is not on PATH (needed for .mp4)")
    path = animate(case1_run, tmp_path / "run.mp4", fps=10.0, dpi=50, progress=False)
    assert path.stat().st_size > 1000
