"""The evaluation on a Dask distributed cluster (the optional extra
``omrctl[distributed]``): ``omrctl evaluate --scheduler ADDRESS``.

The cluster's workers need the same omrctl (and numpy) as the client.  Jobs are sent as
they are, and each job's draws are seeded by its own (seed, run index), so the results
are the local run's bit for bit.
"""

from __future__ import annotations

from typing import Any

__all__ = ["DISTRIBUTED_EXTRA", "connect"]

DISTRIBUTED_EXTRA = "pip install 'omrctl[distributed]'"


def connect(address: str, timeout: float = 30.0) -> Any:
    """A :class:`dask.distributed.Client` of the scheduler at ``address``; its
    ``get_executor()`` is the :class:`concurrent.futures.Executor` the runner takes."""
    try:
        from dask.distributed import Client
    except ModuleNotFoundError as exc:
        raise ModuleNotFoundError(
            f"running on a Dask cluster needs dask.distributed, the optional extra 'distributed' of "
            f"omrctl: {DISTRIBUTED_EXTRA}"
        ) from exc
    return Client(address, timeout=timeout)  # type: ignore[no-untyped-call]
