"""The paper's constants and the run conventions every study shares, written once.

Each name here is a number the paper states or a convention the reproduction, the
evaluation, the fault study, the MuJoCo studies and the command line all follow; a
module that needs one imports it from here.
"""

from __future__ import annotations

__all__ = ["PAPER_XI0"]

PAPER_XI0: tuple[float, float, float] = (0.1, 0.1, 0.1)
"""Initial pose ξ(0) of Section 4's runs, strictly inside the funnel (docs/derivation.md §8)."""
