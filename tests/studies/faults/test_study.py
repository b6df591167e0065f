"""omrctl.studies.faults.study: the table rows, the failures the study reports and its
command line (scripts/faults.py); the whole study, shortened, is marked slow."""

from __future__ import annotations

import importlib
import math
import re
from pathlib import Path
from typing import Any

import pytest

import omrctl
from omrctl.studies.faults.study import HEADER, PRESETS, _failures, fmt_row, main, study

study_module = importlib.import_module("omrctl.studies.faults.study")  # the package's `study` is the function


def _summary(**kw: Any) -> dict[str, Any]:
    base = {"name": "push", "peak_ratio": 1.234, "time_outside": 0.5, "reenter": 1.5, "recover": 2.25,
            "sat_share": 0.125, "peak_u": 11.96, "peak_switch": 0.000123, "tail_e": 2e-3, "nominal_tail_e": 1e-3,
            "rejected": 0, "finite": True, "u_ok": True, "intact": True, "snapshot_rejected": None,
            "duration_after": 20.0, "tail": 5.0}  # fmt: skip
    return base | kw


def _cells(row: str) -> list[str]:
    return [c.strip() for c in re.split(r"(?<!\\)\|", row)[1:-1]]


def test_a_row_has_the_headers_columns_in_their_order() -> None:
    row = fmt_row(_summary())
    assert _cells(row) == ["push", "1.23", "0.500", "1.500", "2.25", "0.12", "12.0", "1.2e-04",
                           "2.00e-03 (2.00x)", "0", "recovered within 1.50 s"]  # fmt: skip
    head = HEADER.splitlines()
    assert len(_cells(head[0])) == len(_cells(row)) == head[1].count("---") == 11
    assert _cells(head[0])[0] == "fault" and _cells(head[0])[-1] == "verdict"


def test_the_failures_name_the_preset_the_fault_and_what_went_wrong() -> None:
    ok = {"push": _summary(), "reboot_corrupt": _summary(snapshot_rejected="bad `checksum`")}
    assert _failures("paper", ok) == []
    bad = {"push": _summary(finite=False, u_ok=False, intact=False), "reboot_corrupt": _summary()}
    assert _failures("recommended", bad) == [
        "recommended push: not finite",
        "recommended push: |u| > u_max",
        "recommended push: a rejected step changed the state",
        "recommended reboot_corrupt: the corrupted snapshot was restored",
    ]


def test_the_study_runs_both_file_presets_of_case_1() -> None:
    assert list(PRESETS) == ["paper", "recommended"]
    assert PRESETS["paper"]() == omrctl.Params.paper(1)
    assert PRESETS["recommended"]() == omrctl.Params.recommended(1)


def test_the_command_line_prints_the_lines_and_fails_on_a_failure(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    calls: list[tuple[Path | None, float, float]] = []

    def fake(out: Path | None, *, duration: float, t_fault: float) -> tuple[list[str], list[str]]:
        calls.append((out, duration, t_fault))
        return ["line one", "line two"], (["paper push: not finite"] if duration < 20 else [])

    monkeypatch.setattr(study_module, "study", fake)
    assert main([]) == 0
    assert calls[-1] == (None, 30.0, 10.0)
    assert capsys.readouterr().out == "line one\nline two\n"
    assert main(["--duration", "12", "--t-fault", "6", "--out", str(tmp_path)]) == 1
    assert calls[-1] == (tmp_path, 12.0, 6.0)
    out = capsys.readouterr().out
    assert f"wrote {tmp_path}/fault_*.png" in out and out.endswith("FAILED:\n  - paper push: not finite\n")
    main([], default_out=tmp_path)
    assert calls[-1][0] == tmp_path


@pytest.mark.parametrize(("duration", "t_fault"), [(5.0, 10.0), (10.0, 10.0), (30.0, 0.0), (math.inf, 10.0)])
def test_a_fault_time_outside_the_run_is_refused_before_any_run(
    duration: float, t_fault: float, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A fault at or after the run's end (or at its start) has no 'after': the study names
    both settings instead of failing on an empty slice, and it runs nothing first."""
    monkeypatch.setattr(study_module, "run", lambda *a, **k: pytest.fail("a run started"))
    with pytest.raises(ValueError, match=r"t_fault = .* must lie inside the run, 0 < t_fault < duration"):
        study(None, duration=duration, t_fault=t_fault)
    with pytest.raises(SystemExit) as exc:
        main(["--duration", str(duration), "--t-fault", str(t_fault)])
    assert exc.value.code == 2 and "--t-fault/--duration: t_fault = " in capsys.readouterr().err


@pytest.mark.slow
def test_the_shortened_study_has_no_failure_and_a_row_per_fault() -> None:  # pragma: no cover
    lines, failures = study(None, duration=12.0, t_fault=6.0)
    assert failures == []
    for preset in PRESETS:
        assert f"## {preset}: Params.{preset}(1)" in lines
    assert sum(1 for line in lines if line == "warm restart bitwise identical to the uninterrupted run: True") == 2
    rows = [line for line in lines if line.startswith("| ") and not line.startswith("| fault")]
    assert len(rows) == 2 * 20 and lines[-1].startswith("42 runs of 12 s in ")
