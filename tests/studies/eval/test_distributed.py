"""omrctl.studies.eval.distributed: the evaluation on a Dask cluster gives the local
numbers; without dask the option names the extra."""

from __future__ import annotations

import subprocess
import sys

import pytest

from omrctl.studies.eval import Evaluation, evaluate
from omrctl.studies.eval.distributed import DISTRIBUTED_EXTRA, connect
from tests.eval_helpers import numbers, tiny


def test_a_dask_cluster_gives_the_local_numbers(tiny_evaluation: Evaluation) -> None:
    """The reduced configuration (tiny: every group, 2 runs of 1 s) on a LocalCluster of 2
    worker processes, reached by connect() at its address, against the same jobs in this
    process."""
    distributed = pytest.importorskip("dask.distributed")
    local = tiny_evaluation
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        connect(cluster.scheduler_address) as client,
    ):
        remote = evaluate(tiny(), workers=2, progress=False, executor=client.get_executor())
    assert remote.meta["executor"] != local.meta["executor"]
    assert numbers(remote) == numbers(local)
    assert len(remote.results) == len(local.results) == 10


def test_scheduler_option_without_dask_names_the_extra() -> None:
    code = (
        "import sys; sys.modules['dask'] = None; sys.modules['dask.distributed'] = None\n"
        "from omrctl.app.cli import main; sys.exit(main(['evaluate', '--scheduler', 'tcp://127.0.0.1:1',"
        " '--no-progress']))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "omrctl[distributed]" in proc.stderr


def test_connect_without_dask_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    with pytest.raises(ModuleNotFoundError, match="optional extra 'distributed'") as info:
        connect("tcp://127.0.0.1:1")
    assert DISTRIBUTED_EXTRA in str(info.value) and DISTRIBUTED_EXTRA == "pip install 'omrctl[distributed]'"
