"""omrctl.studies.eval.report: the report and results.json of an evaluation.

``omrctl evaluate --quick`` runs end to end here (every part of the report: claims,
targets, tables, figures)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from omrctl.studies.eval import SCENARIOS, Evaluation, SuiteConfig
from omrctl.studies.eval.report import command, results_dict


def test_quick_evaluation_writes_the_report_and_both_presets_hold_the_funnel(
    tmp_path: Path,
) -> None:
    out = tmp_path / "report" / "EVALUATION.md"
    proc = subprocess.run(
        [sys.executable, "-m", "omrctl", "evaluate", "--quick", "--out", str(out), "--no-progress"],
        capture_output=True,
        text=True,
        timeout=1500,  # under 200 s at load ≈ 4 on a 2-core machine; the margin is for a loaded one
    )
    assert proc.returncode == 0, proc.stderr
    text = out.read_text()
    for heading in (
        "## The paper's claims, measured",
        "## The recommended preset's targets",
        "### Baseline tuning",
        "### Push recovery",
        "### Control-rate sweep",
        "### Failures",
        "## ±30 % Monte Carlo at 200 Hz",
        "## MuJoCo plant",
    ):
        assert heading in text
    for claim in ("**(i)", "**(ii)", "**(iii)", "**(iv)"):
        assert claim in text
    figs = out.parent / "evaluation"
    for name in (
        "tuning",
        "success",
        "mc_boxplots",
        "exact_boxplots",
        "traces_circle1",
        "push_sweep",
        "push_traces",
        "rate_sweep",
    ):
        png = figs / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
        assert f"evaluation/{name}.png" in text
    results = json.loads((figs / "results.json").read_text())
    assert results["command"] == "omrctl evaluate --quick"
    assert results["workers"] >= 1
    groups = {j["group"] for j in results["jobs"]}
    assert groups == {"main", "sweep", "push", "plant", "lowrate", "mujoco", "sensing", "traction", "size"}
    assert "## Sensing on MuJoCo" in text and "### Targets with the estimator in the loop" in text
    sensing = {j["condition"] for j in results["jobs"] if j["group"] == "sensing"}
    assert sensing == {f"sn_{e}{m}" for e in ("", "stall_") for m in ("true", "fixes", "none", "odometry")}
    assert "shipped" not in text
    nominal = [j for j in results["jobs"] if j["group"] == "main" and j["condition"] in ("exact", "mc")]
    assert {j["scenario"] for j in nominal} == set(SCENARIOS)
    for j in nominal:
        for preset in ("paper", "recommended"):
            c = j["controllers"][preset]
            assert c["runs"] == SuiteConfig.quick().n_runs
            assert c["success"] == c["runs"], (preset, j["scenario"], j["condition"], c)
            assert c["max_ratio"]["max"] < 1.0
        assert set(j["controllers"]) >= {
            "paper",
            "recommended",
            "literal",
            "no_composite",
            "no_pp",
            "no_switch",
            "pid",
            "ct",
            "no_fuzzy",
            "rec_no_adapt",
            "rec_no_composite",
            "rec_no_fuzzy",
            "ct_no_eta",
        }
        # The mechanism the claims rest on (docs/derivation.md §4, §9): the paper preset's
        # b_max cap binds on every step but the first on the circles and the line (share
        # 1 - 1/6000 on 6 s at 1 kHz) and on >= 99.7 % of the steps of the figure-eight; the
        # recommended preset's adaptive law is in charge after the first second (least
        # share in a run measured 0.984, Case 2 circle). Margins: 0.7 points and 8 points.
        paper, rec = j["controllers"]["paper"], j["controllers"]["recommended"]
        assert paper["cap_share"]["min"] > 0.99, (j["scenario"], paper["cap_share"])
        assert rec["late_switch_share"]["min"] > 0.9, (j["scenario"], rec["late_switch_share"])
        assert paper["switch_share"]["median"] < 0.1 < rec["switch_share"]["median"]
    assert "## Harder unknown dynamics" in text
    assert (figs / "plant_harder_boxplots.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    harder = [j for j in results["jobs"] if j["group"] == "plant"]
    assert [j["condition"] for j in harder] == ["harder"]
    # the paper's plant in the main group is not the harder one: the paper preset's tail error differs
    mc = next(j for j in nominal if j["scenario"] == "circle1" and j["condition"] == "mc")
    tail = [j["controllers"]["paper"]["tail_max_e"]["median"] for j in (harder[0], mc)]
    ratio = tail[0] / tail[1]
    assert ratio > 2.0, ratio
    mj = [j for j in results["jobs"] if j["group"] == "mujoco"]
    assert mj and set(mj[0]["controllers"]) == {"paper", "recommended", "pid", "ct"}
    # every MuJoCo row records its wheel slip (the spin-up at the start slips by metres per second)
    assert all(c["max_slip"]["min"] > 0.0 for c in mj[0]["controllers"].values())
    assert "| target | measured (recommended preset) | verdict |" in text
    # the traction and size axes in their reduced form: the recommended preset with the model's grip
    assert "## Traction on MuJoCo" in text and "## Robot size" in text and "every robot of the size axis" in text
    tr = [j for j in results["jobs"] if j["group"] == "traction"]
    assert [j["condition"] for j in tr] == list(SuiteConfig.quick().traction_conditions)
    assert all(j["condition_spec"]["model_mu"] is not None for j in tr)
    assert all(
        c["slip_time"] is not None and c["max_slip_late"] is not None for j in tr for c in j["controllers"].values()
    )


def test_results_dict_is_json_and_has_every_job_and_controller(tiny_evaluation: Evaluation) -> None:
    ev = tiny_evaluation
    d = json.loads(json.dumps(results_dict(ev)))  # plain JSON: no numpy scalar, no NaN or inf left raw
    assert d["command"] == command(ev.config) == "omrctl evaluate --runs 2"  # not quick: the full suite's flags
    assert (
        command(SuiteConfig.quick()) == "omrctl evaluate --quick" and command(SuiteConfig.full()) == "omrctl evaluate"
    )
    assert [(j["group"], j["scenario"], j["condition"]) for j in d["jobs"]] == [
        (r.job.group, r.job.scenario, r.job.condition.key) for r in ev.results
    ]
    for j, r in zip(d["jobs"], ev.results, strict=True):
        assert list(j["controllers"]) == list(r.runs)
        for key, c in j["controllers"].items():
            assert c["runs"] == r.runs[key].metrics["completed"].size
            assert c["success"] == int(r.runs[key].metrics["success"].sum())
    assert set(d["tuning"]) == {"pid", "ct"}
