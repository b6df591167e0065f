"""Observers of the closed loop: a trace recorder and the streaming metrics."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..core._typing import FloatArray
from .engine import OUTPUTS, Block, Loop
from .metrics import MetricsAccumulator

__all__ = ["Recorder", "Accumulate", "STATE_FIELDS"]

STATE_FIELDS = ("t", "xi", "xi_dot", "ref", "u_plant", "alive", "limited")
"""What the loop records besides the controller outputs."""


class Recorder:
    """Keeps copies of ``fields`` (:data:`STATE_FIELDS` and :data:`~omrctl.loop.engine.OUTPUTS`)
    for the given ``rows`` (default all) at every ``every``-th sample (sample index
    ``k % every == 0``).  :meth:`arrays` returns them concatenated, rows as the second
    axis."""

    def __init__(
        self, fields: Sequence[str] = STATE_FIELDS + OUTPUTS, *, rows: Sequence[int] | None = None, every: int = 1
    ) -> None:
        unknown = set(fields) - set(STATE_FIELDS) - set(OUTPUTS)
        if unknown:
            raise ValueError(f"Recorder: unknown fields {sorted(unknown)}")
        self.fields = tuple(fields)
        self.outputs = tuple(f for f in self.fields if f in OUTPUTS)
        self.rows = None if rows is None else list(rows)
        self.every = max(1, int(every))
        self._parts: dict[str, list[Any]] = {f: [] for f in self.fields}

    def update(self, block: Block, loop: Loop) -> None:
        k = np.arange(block.k0, block.k0 + block.m)
        keep = np.flatnonzero(k % self.every == 0)
        if keep.size == 0:
            return
        for name in self.fields:
            a = block.view(name)[keep]
            if self.rows is not None and name not in ("t", "ref"):
                a = a[:, self.rows]
            self._parts[name].append(np.array(a, copy=True))

    def arrays(self) -> dict[str, Any]:
        """Every recorded field, concatenated over the blocks."""
        return {name: np.concatenate(p) if p else np.zeros((0,)) for name, p in self._parts.items()}


class Accumulate:
    """Feeds a :class:`~omrctl.loop.metrics.MetricsAccumulator`: the true error ``xi - xi_d``,
    the applied voltages, varrho, det(B_hat), the limit flag, the b_max cap flag and the
    rows still alive.
    ``funnel(t) -> rho`` ((m,) -> (m, 3)) is the bound the runs are judged against;
    without it, the controller's own rho."""

    def __init__(self, acc: MetricsAccumulator, funnel: Callable[[FloatArray], FloatArray] | None = None) -> None:
        self.acc = acc
        self.funnel = funnel
        self.outputs = ("switch", "det", "saturated", "gain_capped") + (() if funnel is not None else ("rho",))

    def update(self, block: Block, loop: Loop) -> None:
        t = block.view("t")
        if self.funnel is not None:
            rho = np.broadcast_to(self.funnel(t)[:, None, :], block.xi[: block.m].shape)
        else:
            rho = block.view("rho")
        self.acc.update(
            t,
            block.error,
            rho,
            block.view("u_plant"),
            block.view("switch"),
            dt=loop.dt,
            det=block.view("det"),
            saturated=block.view("limited"),
            alive=block.view("alive"),
            capped=block.view("gain_capped"),
        )
