"""The hand-written stubs (python/omrctl/_omrctl.pyi) match the compiled module.

`mypy.stubtest` imports omrctl._omrctl and compares every name, signature, property and
class flag with the stub, so the two cannot drift apart. The stubs are taken from this
source tree (MYPYPATH), the module from wherever `import omrctl` finds it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from importlib.util import find_spec
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYTHON_DIR = ROOT / "python"

pytestmark = pytest.mark.skipif(
    find_spec("mypy") is None,
    reason="mypy is not installed (pip install '.[test]' brings it)",
)


def run_mypy(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    env["MYPYPATH"] = str(PYTHON_DIR)
    if find_spec("omrctl") is None:  # source checkout with the module built in place
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(PYTHON_DIR), env.get("PYTHONPATH")]))
    return subprocess.run(
        [sys.executable, "-m", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_stubtest_passes(tmp_path: Path) -> None:
    r = run_mypy("mypy.stubtest", "omrctl._omrctl", "--mypy-config-file", os.devnull, cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr


def test_stubs_type_check_a_typical_use(tmp_path: Path) -> None:
    """Strict mypy accepts ordinary use and catches a wrong one through the stubs."""
    good = tmp_path / "good.py"
    good.write_text(
        textwrap.dedent(
            """
        import pickle
        import numpy as np
        import numpy.typing as npt
        import omrctl

        p = omrctl.Params.paper(case=1, seed=3).replace(k_s=2.0, rho_inf=[0.05, 0.05, 0.05])
        ctrl = omrctl.Controller(p, dtype="float32")
        out = ctrl.step(0.0, [0.1, 0.1, 0.1], (0.0, 0.0, 0.0), np.zeros(3), [0.0] * 3, [0.0] * 3)
        u: npt.NDArray[np.float64] = out.u
        q: float = out.switch
        flag: bool = out.saturated
        snap = pickle.loads(pickle.dumps(ctrl.snapshot()))
        assert isinstance(snap, omrctl.Snapshot)
        ctrl.restore(snap.astype(ctrl.dtype))
        bank = omrctl.ControllerBank(p, n=4)
        b = bank.step(0.0, np.zeros((4, 3)), np.zeros((4, 3)), np.zeros((4, 3)),
                      np.zeros((4, 3)), np.zeros((4, 3)))
        errors: list[str | None] = b.error
        try:
            ctrl.step(0.0, [0.0] * 3, [0.0] * 3, [0.0] * 3, [0.0] * 3, [0.0] * 3)
        except omrctl.StepError as e:
            message: str = str(e)
        """
        )
    )
    r = run_mypy("mypy", "--strict", "--no-incremental", "--config-file", os.devnull, str(good), cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr

    bad = tmp_path / "bad.py"
    bad.write_text(
        "import omrctl\nomrctl.Params.paper(1).replace(realisation='rk4')\n"
        "x: str = omrctl.Controller(omrctl.Params.paper()).step(0.0, [0.0]*3, [0.0]*3, [0.0]*3, [0.0]*3, [0.0]*3).det\n"
    )
    r = run_mypy("mypy", "--strict", "--no-incremental", "--config-file", os.devnull, str(bad), cwd=tmp_path)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "realisation" in r.stdout and "bad.py:3" in r.stdout, r.stdout
