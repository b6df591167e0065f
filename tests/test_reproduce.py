"""The paper reproduction: acceptance at 200 Hz, 1 kHz and 5 kHz for both cases, and the
``omrctl reproduce`` command writing Figures 3-8 and metrics.json."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from omrctl.reproduce import run_case


@pytest.mark.parametrize("case", [1, 2])
@pytest.mark.parametrize("rate", [200.0, 1000.0, 5000.0])
def test_paper_case_acceptance(case: int, rate: float) -> None:
    run = run_case(case, rate, duration=20.0, progress=False)
    res, m = run.result, run.result.metrics
    assert res.completed and m.finite
    # Inside the funnel at every sample, every axis (14).
    ratio = abs(res.xi - res.xi_d) / res.rho
    assert float(ratio.max()) < 1.0
    assert m.funnel_held
    # Tail (last 5 s) at most rho_inf, and the voltage limit holds.
    assert max(m.tail_max_abs_e) <= run.rho_inf
    assert float(abs(res.u).max()) <= run.u_max
    assert run.passed, run.checks


def test_reproduce_command_writes_figures_and_metrics(tmp_path: Path) -> None:
    out = tmp_path / "figs"
    proc = subprocess.run(
        [sys.executable, "-m", "omrctl", "reproduce", "--out", str(out), "--rates", "", "--duration", "10", "--no-progress", "--check"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "max|e|/rho" in proc.stdout
    for k in range(3, 9):
        png = out / f"fig{k}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
    report = json.loads((out / "metrics.json").read_text())
    assert report["figures"] == [f"fig{k}.png" for k in range(3, 9)]
    assert [r["case"] for r in report["runs"]] == [1, 2]
    for r in report["runs"]:
        assert set(r["checks"]) == {"finite", "funnel_held", "tail_below_rho_inf", "u_within_u_max"}
        assert all(math.isfinite(x) for x in r["metrics"]["max_ratio"])


def test_cli_rejects_bad_arguments() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "omrctl", "reproduce", "--rates", "200,abc"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 2
    assert "--rates" in proc.stderr
