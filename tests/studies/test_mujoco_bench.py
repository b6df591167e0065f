"""omrctl.studies.mujoco_bench: the benchmark's medians and real-time factors, on a fake
clock (no wall-clock figure is asserted), and its command line."""

from __future__ import annotations

import importlib
import json
import os
import platform
from pathlib import Path
from types import SimpleNamespace

import pytest

pytest.importorskip("mujoco", minversion="4", reason="mujoco >= 4 is not installed (pip install 'omrctl[mujoco]')")

bench = importlib.import_module("omrctl.studies.mujoco_bench")


def test_the_machine_line_names_cpus_os_and_python() -> None:
    line = bench.machine()
    assert f", {os.cpu_count()} CPUs, {platform.system()} " in line
    assert line.endswith(f", Python {platform.python_version()}")


def test_the_timing_is_the_median_of_the_repeats(monkeypatch: pytest.MonkeyPatch) -> None:
    clock = iter([0.0, 5.0, 10.0, 11.0, 20.0, 23.0])  # walls 5, 1, 3: the median is 3
    monkeypatch.setattr(bench, "time", SimpleNamespace(perf_counter=lambda: next(clock)))  # the bench's clock only
    calls: list[int] = []
    assert bench._median_wall(lambda: calls.append(1), 3) == 3.0
    assert len(calls) == 3


def test_a_run_reports_the_three_timings_and_their_real_time_factors(monkeypatch: pytest.MonkeyPatch) -> None:
    ticks = iter(range(0, 1000, 2))  # every timed call takes 2 fake seconds
    monkeypatch.setattr(bench, "time", SimpleNamespace(perf_counter=lambda: float(next(ticks))))
    res = bench.run(duration=0.02, rate_hz=500.0, repeat=1)
    assert list(res["wall_s"]) == ["plant", "closed loop", "closed loop, plant (11)"]
    assert res["wall_s"] == dict.fromkeys(res["wall_s"], 2.0)
    assert res["real_time_factor"] == dict.fromkeys(res["wall_s"], 0.01)
    assert (res["duration_s"], res["rate_hz"], res["repeat"]) == (0.02, 500.0, 1)
    assert res["mujoco"].split(".")[0] >= "4"


def test_the_command_line_checks_its_options_and_writes_the_json(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for bad in (["--duration", "0"], ["--rate", "-1"], ["--repeat", "0"]):
        with pytest.raises(SystemExit):
            bench.main(bad)
        assert "--duration and --rate must be > 0, --repeat >= 1" in capsys.readouterr().err
    fake = {"machine": "m", "mujoco": "4.0", "wall_s": {"plant": 0.5}, "real_time_factor": {"plant": 4.0}}
    monkeypatch.setattr(bench, "run", lambda *a: fake | {"args": list(a)})
    assert bench.main(["--duration", "2", "--rate", "100", "--repeat", "2", "--json", str(tmp_path / "b.json")]) == 0
    out = capsys.readouterr().out
    assert "mujoco 4.0; 2 s at 100 Hz, one robot, median of 2" in out and "real-time factor     4.0" in out
    assert json.loads((tmp_path / "b.json").read_text())["args"] == [2.0, 100.0, 2]
