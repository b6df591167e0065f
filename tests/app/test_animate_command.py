"""omrctl.app.animate_command: ``omrctl animate``, of a saved run, of a case it runs, and
on MuJoCo with the rendered clip."""

from __future__ import annotations

from pathlib import Path

import pytest
from PIL import Image

from omrctl.loop import SimResult


def _cli(argv: list[str]) -> int:
    import argparse

    from omrctl.app.animate_command import add_arguments, run_command

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return run_command(parser.parse_args(argv))


def test_command_animates_a_saved_run_or_runs_a_case(case1_run: SimResult, tmp_path: Path) -> None:
    saved = case1_run.to_npz(tmp_path / "run.npz")
    assert _cli([str(saved), "--out", str(tmp_path / "saved.gif"), "--fps", "5", "--no-progress"]) == 0
    with Image.open(tmp_path / "saved.gif") as im:
        assert im.n_frames == 6
    assert (
        _cli(["--case", "2", "--duration", "0.5", "--fps", "4", "--out", str(tmp_path / "case2.gif"), "--no-progress"])
        == 0
    )
    with Image.open(tmp_path / "case2.gif") as im:
        assert im.n_frames == 3
    with pytest.raises(ValueError, match="--render"):
        _cli(["--render", str(tmp_path / "clip.gif")])
    with pytest.raises(ValueError, match="--fps"):
        _cli(["--fps", "0"])


@pytest.mark.usefixtures("offscreen_gl")
def test_command_runs_and_renders_on_mujoco(tmp_path: Path) -> None:
    argv = [
        "--plant",
        "mujoco",
        "--duration",
        "0.5",
        "--fps",
        "4",
        "--out",
        str(tmp_path / "top.gif"),
        "--render",
        str(tmp_path / "clip.gif"),
        "--no-progress",
    ]
    assert _cli(argv) == 0
    for name in ("top.gif", "clip.gif"):
        with Image.open(tmp_path / name) as im:
            assert im.n_frames == 3
