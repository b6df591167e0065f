"""Every Python list of the controller's outputs is the core's output table
(``Output.schema()``): the generated blocks are up to date, and each class that holds
the outputs has exactly the table's fields, in its order."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

import omrctl
from omrctl.core.numpy_step import NumpyOutput
from omrctl.loop import OUTPUTS, VECTOR_OUTPUTS, SimResult
from omrctl.loop.baselines import BaselineBankOutput, BaselineOutput, Funnel, PIDBank, PIDGains
from omrctl.loop.protocols import BankOutputLike, StepOutput

ROOT = Path(__file__).resolve().parents[1]
TABLE = [name for name, _, _ in omrctl.Output.schema()]


def _properties(protocol: Any) -> list[str]:
    return [k for k, v in vars(protocol).items() if isinstance(v, property)]


def test_the_generated_blocks_are_up_to_date() -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "gen-outputs"), "--check"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0, proc.stderr


def test_a_stale_block_is_found(tmp_path: Path) -> None:
    # the check on a copy of the package whose numpy output lost a field
    pkg = tmp_path / "python" / "omrctl"
    for rel in ("loop/result.py", "loop/protocols.py", "loop/baselines.py", "core/numpy_step.py"):
        (pkg / rel).parent.mkdir(parents=True, exist_ok=True)
        (pkg / rel).write_text((ROOT / "python" / "omrctl" / rel).read_text())
    p = pkg / "core" / "numpy_step.py"
    p.write_text(p.read_text().replace("    gain_capped: Any\n", ""))
    (tmp_path / "scripts").mkdir()
    script = tmp_path / "scripts" / "gen-outputs"
    script.write_text((ROOT / "scripts" / "gen-outputs").read_text())
    proc = subprocess.run([sys.executable, str(script), "--check"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1 and "numpy_step.py is stale" in proc.stderr
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and "    gain_capped: Any\n" in p.read_text()


def test_every_output_class_has_the_table_s_fields() -> None:
    fields = {c: [f.name for f in dataclasses.fields(c)] for c in (SimResult, BaselineBankOutput, BaselineOutput)}
    assert [f for f in fields[SimResult] if f in TABLE] == [n for n in TABLE if n != "dt"]
    assert fields[BaselineBankOutput][: len(TABLE)] == TABLE
    assert fields[BaselineOutput] == TABLE
    assert [f.name for f in dataclasses.fields(NumpyOutput)] == TABLE
    assert _properties(StepOutput) == TABLE == _properties(BankOutputLike)
    assert sorted(OUTPUTS) == sorted(n for n in TABLE if n != "dt")
    assert set(VECTOR_OUTPUTS) == {n for n, k, _ in omrctl.Output.schema() if k == "vec3"}


def test_a_baseline_bank_row_has_the_core_output_s_types_and_the_row_s_values() -> None:
    bank = PIDBank(PIDGains.from_bandwidth(3.0), 2, funnel=Funnel.of(omrctl.Params.paper(1)))
    xi = np.array([[0.1, 0.1, 0.1], [0.0, 0.2, -0.1]])
    ref = [np.broadcast_to(np.asarray(v, dtype=np.float64), (2, 3)) for v in omrctl.Circle()(0.0)]
    row = bank.step(0.0, xi, np.zeros((2, 3)), *ref).row(1)
    core = omrctl.Controller(omrctl.Params.paper(1)).step(0.0, xi[1], np.zeros(3), *(r[1] for r in ref))
    b = bank.step(1e-3, xi, np.zeros((2, 3)), *ref)
    for name, _, _ in omrctl.Output.schema():
        assert type(getattr(row, name)) is type(getattr(core, name)), name
        np.testing.assert_array_equal(getattr(b.row(1), name), getattr(b, name)[1], err_msg=name)
