"""Link and power faults of a firmware-in-the-loop run, injected on SENSOR frames only
(never on TICK): dropped frames, corrupted bytes, stalls of the link and resets.

:class:`FaultPlan` says what happens (seeded); :class:`Injector` applies it frame by
frame and says what it did to each (:class:`Fate`), which the verdict reads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import Literal

import numpy as np

__all__ = ["Fate", "FaultPlan", "Injector", "ResetKind"]

ResetKind = Literal["warm", "cold"]


class Fate(IntEnum):
    """What the injector did to one period's SENSOR frame."""

    SENT = 0
    DROPPED = 1
    CORRUPTED = 2
    STALLED = 3


@dataclass(frozen=True)
class FaultPlan:
    """The faults of one run.

    Attributes:
        drop: probability that a SENSOR frame is not written at all.
        corrupt: probability that one byte of a SENSOR frame (not its delimiter) is
            XORed with a random nonzero byte.
        stalls: (start [s], length [s]) windows in which no SENSOR frame is written.
        resets: (time [s], "warm" | "cold") resets of the firmware before that period;
            a cold one is preceded by the COMMAND that forgets the snapshot.
        seed: seed of the injector's own random stream.
    """

    drop: float = 0.0
    corrupt: float = 0.0
    stalls: tuple[tuple[float, float], ...] = ()
    resets: tuple[tuple[float, ResetKind], ...] = ()
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("drop", "corrupt"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{name} must lie in [0, 1], got {v!r}")
        for start, length in self.stalls:
            if not (math.isfinite(start) and start >= 0.0 and math.isfinite(length) and length > 0.0):
                raise ValueError(f"stalls: need start >= 0 and length > 0, got ({start!r}, {length!r})")
        for at, kind in self.resets:
            if not (math.isfinite(at) and at > 0.0) or kind not in ("warm", "cold"):
                raise ValueError(f"resets: need time > 0 and 'warm' or 'cold', got ({at!r}, {kind!r})")

    @property
    def any(self) -> bool:
        """Whether the plan injects anything."""
        return bool(self.drop or self.corrupt or self.stalls or self.resets)

    def describe(self) -> str:
        """A short text for labels and metrics.json."""
        parts = []
        if self.drop:
            parts.append(f"{100 * self.drop:g} % dropped")
        if self.corrupt:
            parts.append(f"{100 * self.corrupt:g} % corrupted")
        parts += [f"{1e3 * n:g} ms stall at {s:g} s" for s, n in self.stalls]
        parts += [f"{k} reset at {s:g} s" for s, k in self.resets]
        return ", ".join(parts) if parts else "no faults"


class Injector:
    """Applies a :class:`FaultPlan` at the control rate ``rate_hz``."""

    def __init__(self, plan: FaultPlan, rate_hz: float) -> None:
        self.plan = plan
        self.dt = 1.0 / rate_hz
        self._rng = np.random.default_rng(plan.seed)
        self._stalls = [(round(s * rate_hz), round((s + n) * rate_hz)) for s, n in plan.stalls]
        self._resets = {round(at * rate_hz): kind for at, kind in plan.resets}
        if 0 in self._resets:
            raise ValueError(f"resets: the first reset must come at least one period ({self.dt:g} s) after the start")

    def reset_at(self, k: int) -> ResetKind | None:
        """The reset planned before period k, if any."""
        return self._resets.get(k)

    def stalled(self, k: int) -> bool:
        return any(a <= k < b for a, b in self._stalls)

    def apply(self, k: int, frame: bytes) -> tuple[bytes, Fate]:
        """Period k's SENSOR frame (its bytes, delimiter included) as it goes on the wire.
        Both random draws are made every period, so the stream of one fault does not
        depend on whether the other is on."""
        u_drop, u_corrupt = self._rng.random(2)
        pos = int(self._rng.integers(0, max(1, len(frame) - 1)))
        mask = int(self._rng.integers(1, 256))
        if self.stalled(k):
            return b"", Fate.STALLED
        if u_drop < self.plan.drop:
            return b"", Fate.DROPPED
        if u_corrupt < self.plan.corrupt:
            out = bytearray(frame)
            out[pos] ^= mask
            return bytes(out), Fate.CORRUPTED
        return frame, Fate.SENT
