"""Deprecated import paths, kept for one release.

``omrctl.simulate`` is the function :func:`omrctl.loop.simulate`; the module of that name
is now :mod:`omrctl.loop`.  So that ``from omrctl.simulate import SimResult, simulate``
keeps working without the module hiding the function (or the function the module), the
old path is registered here as an alias module that forwards to :mod:`omrctl.loop` with a
``DeprecationWarning``; ``omrctl.simulate`` itself stays the function.  ``omrctl.evaluate``
(the evaluation suite's old module) forwards to :mod:`omrctl.studies.eval` the same way.
"""

from __future__ import annotations

import sys
import types
import warnings
from importlib import import_module
from typing import Any

__all__ = ["register"]


class _Alias(types.ModuleType):
    """A module that forwards attribute reads to ``target`` and warns."""

    def __init__(self, name: str, target: str) -> None:
        super().__init__(name, f"Deprecated alias of {target}.")
        self._target = target

    def __getattr__(self, attr: str) -> Any:
        if attr.startswith("__"):
            raise AttributeError(attr)
        warnings.warn(
            f"importing from the module {self.__name__} is deprecated and will be removed in the "
            f"next release: import from {self._target}",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(import_module(self._target), attr)


def register() -> None:
    """Registers the deprecated module paths."""
    for old, new in (("omrctl.simulate", "omrctl.loop"), ("omrctl.evaluate", "omrctl.studies.eval")):
        sys.modules.setdefault(old, _Alias(old, new))
