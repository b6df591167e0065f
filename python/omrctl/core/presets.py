"""The parameter presets, registered once: every front end (parameter files, the
reproduction, the evaluation, the fault study) builds a preset's :class:`Params` here.

A preset is ``make(case, seed, model) -> Params``: ``seed`` draws the paper preset's random
initial estimates (None: :data:`PAPER_SEED`, ``Params.paper``'s default) and is ignored by a
preset that is not random; ``model`` is the robot the recommended preset takes its prior
from (None: Section 4's, :meth:`RobotModel.paper`) and is ignored by the others.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal, get_args

from .._omrctl import ParamError, Params, RobotModel

__all__ = ["FILE_PRESETS", "FilePreset", "PRESETS", "PresetFn", "preset_params"]

PresetFn = Callable[[int, "int | None", "RobotModel | None"], Params]
"""``make(case, seed, model) -> Params``."""


def _paper(case: int, seed: int | None, model: RobotModel | None) -> Params:
    return Params.paper(case, seed=seed)


def _recommended(case: int, seed: int | None, model: RobotModel | None) -> Params:
    return Params.recommended(case, model if model is not None else RobotModel.paper())


def _model_start(case: int, seed: int | None, model: RobotModel | None) -> Params:
    return _paper(case, seed, model).replace(theta_a_hat_0=RobotModel.paper().theta_a)


PRESETS: dict[str, PresetFn] = {
    "paper": _paper,
    "recommended": _recommended,
    "model start": _model_start,
}
"""The presets by name: ``"paper"`` (:meth:`Params.paper`, the paper's gains and random
start ϑ̂(0) ~ U[0, 0.2)), ``"recommended"`` (:meth:`Params.recommended`, docs/derivation.md
§9) and ``"model start"`` (the paper's law started at the model, ϑ̂_a(0) = ϑ_a,nom,
docs/derivation.md §6).  A study may register a variant of its own under a new name."""

FilePreset = Literal["paper", "recommended"]
"""The presets a parameter file (and ``omrctl simulate --preset``) can start from."""

FILE_PRESETS: tuple[FilePreset, ...] = get_args(FilePreset)
""":data:`FilePreset`'s names, in order."""


def preset_params(name: str, case: int = 1, *, seed: int | None = None, model: RobotModel | None = None) -> Params:
    """The parameters of preset ``name`` for paper case ``case`` (see the module)."""
    try:
        make = PRESETS[name]
    except KeyError:
        raise ParamError(f"`preset` must be one of {', '.join(PRESETS)}, got {name!r}") from None
    return make(case, seed, model)
