"""The verdict of a firmware-in-the-loop run, from what the host saw.

* **funnel held** -- MuJoCo's true pose against the prescribed bound (15) of the
  controller's parameters, ``|xi_i - xi_d,i| < rho_i(t)`` at every period (t from the
  run's start, whatever resets happened);
* **watchdog** -- in every gap of at least ``limit`` periods without an intact SENSOR
  frame (stalls, drops, corruption), the duties are exactly zero from ``limit`` periods
  after the last intact frame to the end of the gap;
* **wire** -- every ACTUATOR frame sane: duties within +-32767, ``xi_ratio`` finite;
* **alive** -- an ACTUATOR frame for every period and a HELLO after every reset;
* **replay** -- the replay tool regenerated the firmware's bytes bit for bit (None when
  it was not run).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from ... import _omrctl
from ...core.funnel import Funnel
from .codec import DUTY_FULL
from .driver import FilTrace

__all__ = ["WATCHDOG_LIMIT", "Gap", "Verdict", "gaps", "judge", "true_ratio"]

WATCHDOG_LIMIT = 50
"""Periods after the last valid SENSOR frame by which the outputs must be zero."""


@dataclass(frozen=True)
class Gap:
    """Periods ``first .. last`` without an intact SENSOR frame, after the intact one at
    ``first - 1``; ``zero_at`` is the first period of the gap from which every duty of
    the gap is zero (None if they never all are)."""

    first: int
    last: int
    zero_at: int | None

    @property
    def length(self) -> int:
        return self.last - self.first + 1

    def watchdog_ok(self, limit: int = WATCHDOG_LIMIT) -> bool:
        """Zero from ``limit`` periods after the last intact frame (trivially true for a
        gap shorter than ``limit``)."""
        if self.length < limit:
            return True
        return self.zero_at is not None and self.zero_at - (self.first - 1) <= limit


def gaps(valid: npt.NDArray[np.bool_], duty: npt.NDArray[np.int64]) -> list[Gap]:
    """Every gap after an intact frame (periods before the first intact frame have no
    last valid frame to count from and are not gaps)."""
    out: list[Gap] = []
    k, n = 0, int(valid.size)
    seen = False
    while k < n:
        if valid[k]:
            seen, k = True, k + 1
            continue
        first = k
        while k < n and not valid[k]:
            k += 1
        if not seen:
            continue
        zero = ~np.any(duty[first:k] != 0, axis=1)
        # the first period from which the rest of the gap is all zero
        nonzero = np.flatnonzero(~zero)
        zero_at = first if nonzero.size == 0 else int(nonzero[-1]) + first + 1
        out.append(Gap(first, k - 1, zero_at if zero_at <= k - 1 else None))
    return out


def true_ratio(trace: FilTrace, params: _omrctl.Params) -> npt.NDArray[np.float64]:
    """``|xi_i - xi_d,i| / rho_i(t)`` from MuJoCo's true pose, (n, 3)."""
    rho = Funnel.of(params).rho(trace.t)
    out: npt.NDArray[np.float64] = np.abs(trace.xi - trace.xi_d) / rho
    return out


@dataclass(frozen=True)
class Verdict:
    """The verdict of one run (module docstring); :attr:`passed` is all of them."""

    funnel_held: bool
    max_ratio: float
    watchdog_ok: bool
    gaps_checked: int
    wire_ok: bool
    alive: bool
    replay_identical: bool | None
    replay_line: str = ""
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def passed(self) -> bool:
        return bool(
            self.funnel_held and self.watchdog_ok and self.wire_ok and self.alive and self.replay_identical is not False
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "passed": self.passed,
            "funnel_held": self.funnel_held,
            "max_true_ratio": self.max_ratio,
            "watchdog_ok": self.watchdog_ok,
            "watchdog_gaps_checked": self.gaps_checked,
            "wire_ok": self.wire_ok,
            "firmware_alive": self.alive,
            "replay_identical": self.replay_identical,
            "replay": self.replay_line,
            "notes": list(self.notes),
        }


def judge(
    trace: FilTrace,
    params: _omrctl.Params,
    *,
    periods: int,
    replay: tuple[bool, str] | None = None,
    limit: int = WATCHDOG_LIMIT,
) -> Verdict:
    """The :class:`Verdict` of ``trace`` (a run of ``periods`` periods)."""
    notes: list[str] = []
    ratio = true_ratio(trace, params)
    finite = bool(np.isfinite(ratio).all()) and trace.t.size > 0
    max_ratio = float(np.max(ratio)) if trace.t.size else float("nan")
    held = finite and max_ratio < 1.0
    all_gaps = gaps(trace.valid, trace.duty)
    long_gaps = [g for g in all_gaps if g.length >= limit]
    bad = [g for g in long_gaps if not g.watchdog_ok(limit)]
    for g in bad:
        when = "never all zero" if g.zero_at is None else f"zero only {g.zero_at - g.first + 1} periods after"
        notes.append(f"gap at periods {g.first}..{g.last}: outputs {when} the last valid frame (limit {limit})")
    in_range = bool(np.all(np.abs(trace.duty) <= DUTY_FULL))
    ratio_ok = bool(np.all(np.isfinite(trace.xi_ratio)) and np.all(trace.xi_ratio >= 0.0))
    if not in_range:
        notes.append("a duty outside +-32767 on the wire")
    if not ratio_ok:
        notes.append("a NaN, infinite or negative xi_ratio on the wire")
    alive = trace.completed and trace.t.size == periods
    if trace.error:
        notes.append(trace.error)
    return Verdict(
        funnel_held=held,
        max_ratio=max_ratio,
        watchdog_ok=not bad,
        gaps_checked=len(long_gaps),
        wire_ok=in_range and ratio_ok,
        alive=alive,
        replay_identical=None if replay is None else replay[0],
        replay_line="" if replay is None else replay[1],
        notes=tuple(notes),
    )
