"""omrctl.view.render: MuJoCo's rendered clip of a recorded run (needs an offscreen OpenGL
context: tests/conftest.py's offscreen_gl)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import omrctl


@pytest.mark.usefixtures("offscreen_gl")
def test_mujoco_clip_renders_the_recorded_poses(tmp_path: Path) -> None:
    from omrctl.view.render import render_clip
    from omrctl.world.mujoco import MujocoPlant

    plant = MujocoPlant(record_every=0.1)
    omrctl.simulate(
        omrctl.Controller(omrctl.Params.paper(1)),
        plant=plant.single(),  # type: ignore[arg-type]
        xi0=(0.1, 0.1, 0.1),
        duration=1.0,
        progress=False,
    )
    assert len(plant.recorded_t) == 11
    path = render_clip(
        plant, tmp_path / "clip.gif", width=160, height=120, progress=False, reference_xy=[[0.5, 0.0], [0.0, 0.5]]
    )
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
