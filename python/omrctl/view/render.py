"""Offscreen clips of a MuJoCo run, from the poses a :class:`MujocoPlant` recorded.

Make the plant with ``record_every=1/fps``, run it, then ``render_clip(plant, "run.gif")``.
Every recorded generalised position of the row is put back into a scratch
:class:`mujoco.MjData`, drawn by MuJoCo's own renderer from the model's ``overview``
camera, with the reference path (black) and the robot's trail (blue) drawn on the floor.

Headless machines need an offscreen OpenGL: ``MUJOCO_GL=egl`` (Debian: ``libegl1``) or
``MUJOCO_GL=osmesa`` (Debian: ``libosmesa6``), set before :mod:`mujoco` is first
imported.  :mod:`omrctl.world.mujoco` picks ``egl`` itself when no display is set.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ..world.mujoco.plant import MujocoPlant
from .animate import write_video

# isort: split
# after omrctl.world.mujoco (imported above) has chosen the GL backend
import mujoco  # type: ignore[import-untyped]

__all__ = ["render_clip", "render_frames"]

FloatArray = npt.NDArray[np.float64]

_REF_RGBA = np.array([0.05, 0.05, 0.05, 1.0], dtype=np.float32)
_TRAIL_RGBA = np.array([0.12, 0.40, 0.85, 1.0], dtype=np.float32)


def _renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    try:
        return mujoco.Renderer(model, height, width)
    except Exception as exc:  # the GL backend's errors have no common type
        raise RuntimeError(
            "MuJoCo could not open an offscreen OpenGL context; on a headless machine set "
            "MUJOCO_GL=egl (Debian package libegl1) or MUJOCO_GL=osmesa (libosmesa6) before "
            f"mujoco is imported ({type(exc).__name__}: {exc})"
        ) from exc


def _polyline(scene: mujoco.MjvScene, xy: FloatArray, rgba: npt.NDArray[np.float32], width: float) -> None:
    """Thin capsules on the floor between consecutive points, as far as the scene has room."""
    eye = np.eye(3).reshape(9)
    for k in range(xy.shape[0] - 1):
        if scene.ngeom >= scene.maxgeom:
            return
        a = np.array([xy[k, 0], xy[k, 1], 0.002])
        b = np.array([xy[k + 1, 0], xy[k + 1, 1], 0.002])
        if not (np.isfinite(a).all() and np.isfinite(b).all()) or np.allclose(a, b):
            continue
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), eye, rgba)
        mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, width, a, b)
        scene.ngeom += 1


def _thin(xy: FloatArray, spacing: float) -> FloatArray:
    """Points at least ``spacing`` apart along the path (first and last kept)."""
    if xy.shape[0] < 3:
        return xy
    keep = [0]
    for k in range(1, xy.shape[0]):
        if float(np.hypot(*(xy[k] - xy[keep[-1]]))) >= spacing:
            keep.append(k)
    if keep[-1] != xy.shape[0] - 1:
        keep.append(xy.shape[0] - 1)
    return xy[keep]


def render_frames(
    plant: MujocoPlant,
    row: int = 0,
    *,
    reference_xy: npt.ArrayLike | None = None,
    width: int = 480,
    height: int = 320,
    camera: str = "overview",
) -> Iterator[npt.NDArray[np.uint8]]:
    """RGB frames (height, width, 3) of row ``row``'s recorded poses.

    Args:
        plant: a plant made with ``record_every`` and run.
        row: which robot.
        reference_xy: the reference path (K, 2) to draw on the floor, or None.
        width, height: image size [px] (at most the model's 1280 x 720 offscreen buffer).
        camera: a camera of the model (``overview``: fixed, 45 degrees from above).
    """
    if not plant.recorded_t:
        raise ValueError("plant recorded nothing: make it with record_every=... and run it")
    if not 0 <= row < plant.n:
        raise ValueError(f"row must be in [0, {plant.n}), got {row}")
    model = plant.model(row)
    if not (0 < width <= model.vis.global_.offwidth and 0 < height <= model.vis.global_.offheight):
        raise ValueError(
            f"width x height must be within the model's offscreen buffer "
            f"{model.vis.global_.offwidth} x {model.vis.global_.offheight}, got {width} x {height}"
        )
    ref = None if reference_xy is None else _thin(np.asarray(reference_xy, dtype=np.float64)[:, :2], 0.01)
    qpos = plant.recorded_qpos[row]
    data = mujoco.MjData(model)
    renderer = _renderer(model, height, width)
    try:
        for k, q in enumerate(qpos):
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            mujoco.mj_camlight(model, data)
            renderer.update_scene(data, camera=camera)
            if ref is not None:
                _polyline(renderer.scene, ref, _REF_RGBA, 0.003)
            trail = np.array([p[0:2] for p in qpos[: k + 1]])
            _polyline(renderer.scene, _thin(trail, 0.01), _TRAIL_RGBA, 0.004)
            yield renderer.render().copy()
    finally:
        renderer.close()


def render_clip(
    plant: MujocoPlant,
    path: str | Path,
    *,
    row: int = 0,
    reference_xy: npt.ArrayLike | None = None,
    fps: float | None = None,
    width: int = 480,
    height: int = 320,
    progress: bool | None = None,
) -> Path:
    """Write row ``row``'s recorded run as a ``.gif`` (or ``.mp4`` with ffmpeg), one
    frame per recorded pose; ``fps`` defaults to real time, ``1 / record_every``."""
    if fps is None:
        if plant.record_every is None:
            raise ValueError("fps: the plant has no record_every to take the frame rate from")
        fps = 1.0 / plant.record_every
    if not (fps > 0.0 and math.isfinite(fps)):
        raise ValueError(f"fps must be positive, got {fps!r}")
    frames = render_frames(plant, row, reference_xy=reference_xy, width=width, height=height)
    return write_video(frames, path, fps, total=len(plant.recorded_t), progress=progress, label="render")
