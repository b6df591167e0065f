"""The machine a measurement ran on, for benchmark and soak reports."""

from __future__ import annotations

import os
import platform
import subprocess

__all__ = ["machine_name"]


def machine_name() -> str:
    """CPU model (from ``lscpu`` where there is one) and the number of CPUs."""
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True, timeout=10).stdout
        model = next(line.split(":", 1)[1].strip() for line in out.splitlines() if line.startswith("Model name"))
    except (OSError, subprocess.SubprocessError, StopIteration):
        model = platform.processor() or platform.machine()
    return f"{model}, nproc {os.cpu_count()}"
