"""Faults with the robot in the loop: what the controller does, and whether tracking recovers.

    python scripts/faults.py [--out docs/reliability] [--duration 30] [--t-fault 10]

The study is :mod:`omrctl.studies.faults` (its docstring says what runs and what is reported);
this script runs it with the figures going to docs/reliability/ of this checkout.
"""

from __future__ import annotations

import sys
from pathlib import Path

from omrctl.studies.faults import main

if __name__ == "__main__":
    sys.exit(main(default_out=Path(__file__).resolve().parents[1] / "docs" / "reliability"))
