"""The paper's constants and the run conventions every study shares, written once.

Each name here is a number the paper states or a convention the reproduction, the
evaluation, the fault study, the MuJoCo studies and the command line all follow; a
module that needs one imports it from here.
"""

from __future__ import annotations

__all__ = ["PAPER_XI0", "RATE_HZ", "RUN_SECONDS", "TAIL_WINDOW", "SWITCH_THRESHOLD"]

PAPER_XI0: tuple[float, float, float] = (0.1, 0.1, 0.1)
"""Initial pose ξ(0) of Section 4's runs, strictly inside the funnel (docs/derivation.md §8)."""

RUN_SECONDS: float = 20.0
"""Length of a run (s): Section 4's simulations last 20 s, and every study and command runs as long by default."""

RATE_HZ: float = 1000.0
"""Control rate (Hz) of a run by default: the paper's 1 ms sampling period, a 1 kHz loop."""

TAIL_WINDOW: float = 5.0
"""The tail of a run (s): the steady-state error is the largest |e_i| over its last 5 s."""

SWITCH_THRESHOLD: float = 0.5
"""A sample counts as switched to the sliding-mode term when ϱ exceeds this (32)."""
