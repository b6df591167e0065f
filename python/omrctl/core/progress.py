"""Tiny dependency-free progress bar for long simulation runs (writes to stderr).

Usage::

    bar = Progress(total=20_000, enabled=None)   # None: automatic
    for k in range(total):
        ...
        if k >= bar.next_check:
            bar.update(k)
    bar.close()

``enabled=None`` (automatic) shows the bar only if the stream is a TTY *and* the run
is projected, from the rate measured so far, to take longer than ``min_seconds``.
``enabled=True`` forces it (even to a non-TTY, e.g. a log file); ``False`` silences
it.  The caller compares against ``next_check`` so the per-iteration cost is a
single integer comparison.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress", "format_seconds"]


def format_seconds(seconds: float) -> str:
    """``75.2`` -> ``'1:15'``; ``3725`` -> ``'1:02:05'``."""
    s = max(0, round(seconds))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


class Progress:
    """Progress bar with percentage, elapsed time and ETA.

    Args:
        total: number of iterations.
        enabled: True to force, False to silence, None for automatic (see module doc).
        stream: output stream, default ``sys.stderr``.
        min_seconds: automatic mode shows the bar only for runs projected longer.
        label: text printed before the bar.
        width: bar width in characters.
        refresh: minimum seconds between redraws.
    """

    def __init__(
        self,
        total: int,
        *,
        enabled: bool | None = None,
        stream: TextIO | None = None,
        min_seconds: float = 2.0,
        label: str = "simulate",
        width: int = 30,
        refresh: float = 0.2,
    ) -> None:
        self.total = max(int(total), 1)
        self.stream: TextIO = stream if stream is not None else sys.stderr
        self.forced = enabled is True
        self.label = label
        self.width = int(width)
        self.refresh = float(refresh)
        self.min_seconds = float(min_seconds)
        self._start = time.perf_counter()
        self._last_draw = -1.0e9
        self._drawn = False
        isatty = getattr(self.stream, "isatty", None)
        tty = bool(isatty()) if callable(isatty) else False
        self.active = enabled is True or (enabled is None and tty)
        # probe about every 1 % of the run (at least every 50 iterations)
        self._stride = max(min(self.total // 100, 1000), 50)
        self.next_check: int = self._stride if self.active else self.total + 1

    def update(self, done: int) -> None:
        """Report ``done`` iterations finished; redraws at most every ``refresh`` s."""
        self.next_check = done + self._stride
        if not self.active:
            self.next_check = self.total + 1
            return
        now = time.perf_counter()
        elapsed = now - self._start
        frac = min(max(done / self.total, 0.0), 1.0)
        if not self.forced and not self._drawn:
            # automatic mode: decide once there is a rate estimate
            if frac > 0.0 and elapsed > 0.05:
                if elapsed / frac < self.min_seconds:
                    self.active = False
                    self.next_check = self.total + 1
                    return
            else:
                return
        if now - self._last_draw < self.refresh and done < self.total:
            return
        self._last_draw = now
        self._draw(frac, elapsed)

    def _draw(self, frac: float, elapsed: float) -> None:
        filled = round(frac * self.width)
        bar = "#" * filled + "-" * (self.width - filled)
        eta = elapsed * (1.0 - frac) / frac if frac > 0.0 else float("nan")
        eta_txt = format_seconds(eta) if frac > 0.0 else "?"
        self.stream.write(
            f"\r{self.label} [{bar}] {100.0 * frac:5.1f}%  {format_seconds(elapsed)} elapsed, ETA {eta_txt}"
        )
        self.stream.flush()
        self._drawn = True

    def close(self, done: int | None = None) -> None:
        """Draw the final line (100 %, or ``done``/total if the run stopped early) if
        the bar was shown, and end it with a newline."""
        if self._drawn:
            frac = 1.0 if done is None else min(max(done / self.total, 0.0), 1.0)
            self._draw(frac, time.perf_counter() - self._start)
            self.stream.write("\n")
            self.stream.flush()
        self.active = False
        self.next_check = self.total + 1
