"""The robot in the MuJoCo physics engine (the optional extra ``pip install 'omrctl[mujoco]'``).

* :mod:`omrctl.world.mujoco.model` -- the MJCF model from the robot's constants (no mujoco
  needed): :func:`mjcf`, :class:`ModelOptions`, :func:`equivalent_params`, and the shipped
  golden file ``omr_paper.xml``.
* :mod:`omrctl.world.mujoco.plant` -- :class:`MujocoPlant`, N robots behind the interface of
  :class:`omrctl.world.plant.PlantBank`, and :class:`SingleRobot`, one of them as a scalar plant
  for :func:`omrctl.simulate`.
* :mod:`omrctl.view.render` -- offscreen clips of a recorded run.
* ``python -m omrctl.studies.mujoco_bench`` -- the real-time factor of a 20 s closed-loop run.
* ``python -m omrctl.studies.mujoco_study`` -- the measurements and figures of docs/mujoco.md.

The core package never imports this one, and this one imports :mod:`mujoco` only when a
name that needs it is used.  On a Linux machine without a display it sets
``MUJOCO_GL=egl`` (unless already set) so that offscreen rendering works.
"""

from __future__ import annotations

import os
import sys
from typing import TYPE_CHECKING, Any

if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
    # headless: MuJoCo's default (GLFW) needs a display; EGL renders offscreen.  MuJoCo
    # reads the variable once, when it is first imported; a value already set wins.
    os.environ.setdefault("MUJOCO_GL", "egl")

from .model import (
    ModelOptions,
    engine_variants,
    equivalent_params,
    golden_xml,
    mass_properties,
    mjcf,
    roller_geometry,
)

if TYPE_CHECKING:
    from .plant import MujocoPlant, SingleRobot

__all__ = [
    "ModelOptions",
    "MujocoPlant",
    "SingleRobot",
    "engine_variants",
    "equivalent_params",
    "golden_xml",
    "mass_properties",
    "mjcf",
    "require_mujoco",
    "roller_geometry",
]

INSTALL_HINT = "omrctl.world.mujoco needs the 'mujoco' package (>= 4): pip install 'omrctl[mujoco]'"


def require_mujoco() -> Any:
    """Import and return :mod:`mujoco`, or raise ImportError saying how to install it."""
    try:
        import mujoco  # type: ignore[import-untyped]
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(INSTALL_HINT) from exc
    major = int(str(mujoco.__version__).split(".")[0])
    if major < 4:  # pragma: no cover
        raise ImportError(f"{INSTALL_HINT}; found mujoco {mujoco.__version__}")
    return mujoco


def __getattr__(name: str) -> Any:
    if name in ("MujocoPlant", "SingleRobot"):
        require_mujoco()
        from . import plant

        return getattr(plant, name)
    raise AttributeError(f"module 'omrctl.world.mujoco' has no attribute {name!r}")
