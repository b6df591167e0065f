"""omrctl.core.machine: the machine line of benchmark and soak reports, from lscpu or, where
there is none, from the platform module."""

from __future__ import annotations

import os
import subprocess
from typing import Any

import pytest

from omrctl.core import machine

LSCPU = "Architecture:  x86_64\nCPU(s):  2\nModel name:   AMD EPYC 7B13\nThread(s) per core: 2\n"


def _lscpu(stdout: str) -> Any:
    def run(argv: list[str], **kwargs: Any) -> subprocess.CompletedProcess[str]:
        assert argv == ["lscpu"] and kwargs["check"] is True
        return subprocess.CompletedProcess(argv, 0, stdout=stdout, stderr="")

    return run


def test_the_model_name_comes_from_lscpu(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(machine.subprocess, "run", _lscpu(LSCPU))
    monkeypatch.setattr(machine.os, "cpu_count", lambda: 2)
    assert machine.machine_name() == "AMD EPYC 7B13, nproc 2"


@pytest.mark.parametrize("failure", ["missing", "fails", "no model line"])
def test_without_a_usable_lscpu_the_platform_names_the_cpu(failure: str, monkeypatch: pytest.MonkeyPatch) -> None:
    def run(argv: list[str], **kwargs: Any) -> subprocess.CompletedProcess[str]:
        if failure == "missing":
            raise FileNotFoundError("lscpu")
        if failure == "fails":
            raise subprocess.CalledProcessError(1, argv)
        return _lscpu("Architecture:  x86_64\n")(argv, **kwargs)  # type: ignore[no-any-return]

    monkeypatch.setattr(machine.subprocess, "run", run)
    monkeypatch.setattr(machine.os, "cpu_count", lambda: 8)
    monkeypatch.setattr(machine.platform, "processor", lambda: "")
    monkeypatch.setattr(machine.platform, "machine", lambda: "aarch64")
    assert machine.machine_name() == "aarch64, nproc 8"
    monkeypatch.setattr(machine.platform, "processor", lambda: "x86_64")
    assert machine.machine_name() == "x86_64, nproc 8"


def test_on_this_machine_it_ends_with_the_cpu_count() -> None:
    name = machine.machine_name()
    assert name.endswith(f", nproc {os.cpu_count()}") and len(name) > len(f", nproc {os.cpu_count()}")
