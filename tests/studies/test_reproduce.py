"""The paper reproduction: acceptance at 200 Hz, 1 kHz and 5 kHz for both cases, and the
``omrctl reproduce`` command writing Figures 3-8 and metrics.json."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from omrctl.studies.reproduce import run_case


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
        [
            sys.executable,
            "-m",
            "omrctl",
            "reproduce",
            "--out",
            str(out),
            "--rates",
            "",
            "--duration",
            "10",
            "--no-progress",
            "--check",
        ],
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
    extra = [
        "fig5_model_start.png",
        "learning_paper.png",
        "learning_recommended.png",
        "recommended_fig4.png",
        "recommended_fig7.png",
        "recommended_fig6.png",
    ]
    assert report["figures"] == [f"fig{k}.png" for k in range(3, 9)] + extra
    for name in extra:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    # The paper's law started at the model hands over as Section 4 describes (Case 1).
    assert report["model_start"]["switch_at_0"] == [1.0, 1.0]
    assert 1.0 < report["model_start"]["switch_first_below_half_s"][0] < 5.0
    assert all(r["passed"] for r in report["recommended"]["runs"])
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


def test_the_recommended_preset_learns_what_the_paper_preset_does_not() -> None:
    """After 5 s of the Case 1 circle: the paper preset's B̂ is ~99 % wrong and its η̂ misses
    η on the heading axis; the recommended preset's B̂ is within 5 % and η̂ within 20 % of η
    on every axis (measured 0.9 %, and 9 %, 8 %, 0.7 %)."""
    from omrctl.studies.reproduce import learning_trace

    paper = learning_trace("paper", 1).summary()
    rec = learning_trace("recommended", 1).summary()
    assert paper["median_b_rel_error"] > 0.9
    assert paper["rms_eta_error"][2] > 0.8 * paper["rms_eta"][2]
    assert rec["median_b_rel_error"] < 0.05
    for err, ref in zip(rec["rms_eta_error"], rec["rms_eta"], strict=True):
        assert err < 0.2 * ref
