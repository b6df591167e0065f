"""Running the suite's jobs: in this process, on a local process pool, or on any
:class:`concurrent.futures.Executor` (a Dask cluster, ``omrctl evaluate --scheduler``).

Every job's draws are seeded by (seed, run index) alone, so its results do not depend on
where or in which order it runs: a run on a cluster gives the local numbers exactly.
The progress bar follows every job's steps in this process and on the local pool
(workers report through a queue); on another executor it advances as jobs finish.
"""

from __future__ import annotations

import functools
import multiprocessing as mp
import os
import platform
import shutil
import subprocess
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..._omrctl import __version__
from ...core.progress import Progress
from .jobs import Job, JobResult, TuneJob, TuneResult, build_jobs, run_job, tune_bandwidth
from .spec import SuiteConfig

__all__ = ["run_jobs", "run_one", "Evaluation", "evaluate", "push_force", "source_commit"]

Result = JobResult | TuneResult

_QUEUE: Any = None


def _init_worker(q: Any) -> None:
    global _QUEUE
    _QUEUE = q


def run_one(job: Job | TuneJob, tick: Callable[[int], None] | None = None) -> Result:
    """Runs one job of either kind in this process."""
    if isinstance(job, TuneJob):
        return tune_bandwidth(job, tick)
    return run_job(job, tick)


def _pool_worker(index: int, job: Job | TuneJob) -> Result:
    q = _QUEUE

    def tick(k: int) -> None:
        q.put((index, k))

    return run_one(job, tick)


def _collect(
    pending: dict[Future[Result], int],
    results: list[Result | None],
    poll: Callable[[], None],
    done_job: Callable[[int], None],
) -> None:
    while pending:
        finished, _ = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
        poll()
        for f in finished:
            i = pending.pop(f)
            results[i] = f.result()
            done_job(i)
    poll()


def run_jobs(
    jobs: Sequence[Job | TuneJob],
    *,
    workers: int = 1,
    executor: Executor | None = None,
    progress: bool | None = None,
    label: str = "evaluate",
) -> list[Result]:
    """Runs ``jobs``, longest first, with a progress bar on stderr, and returns the results
    in the order of ``jobs``: on ``executor`` if given, else on ``workers`` local processes
    (1: in this process)."""
    weights = [j.cost / j.n_steps for j in jobs]
    total = sum(j.cost for j in jobs)
    bar = Progress(max(1, int(total)), enabled=progress, label=label, min_seconds=1.0)
    done = 0.0

    def advance(index: int, k: int) -> None:
        nonlocal done
        done += k * weights[index]
        if done >= bar.next_check:
            bar.update(int(done))

    results: list[Result | None] = [None] * len(jobs)
    order = sorted(range(len(jobs)), key=lambda i: -jobs[i].cost)
    if executor is not None:
        pending = {executor.submit(run_one, jobs[i]): i for i in order}
        _collect(pending, results, lambda: None, lambda i: advance(i, jobs[i].n_steps))
    elif workers <= 1:
        for i in order:
            results[i] = run_one(jobs[i], functools.partial(advance, i))
    else:
        ctx = mp.get_context()
        q = ctx.Queue()

        def poll() -> None:
            while not q.empty():
                advance(*q.get())

        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker, initargs=(q,)) as ex:
            _collect({ex.submit(_pool_worker, i, jobs[i]): i for i in order}, results, poll, lambda i: None)
    bar.close()
    return [r for r in results if r is not None]


def push_force(job: Job) -> float:
    """The magnitude of a job's push [N] (0 without one)."""
    push = job.condition.push
    return float(np.linalg.norm(push.force)) if push is not None else 0.0


@dataclass
class Evaluation:
    """Everything one suite run measured."""

    config: SuiteConfig
    tuning: dict[str, TuneResult]
    results: list[JobResult]
    wall_time: float
    workers: int
    started: str = ""
    meta: dict[str, str] = field(default_factory=dict)

    def main(self, scenario: str, condition: str, group: str = "main") -> JobResult | None:
        """The nominal-rate Monte Carlo job of a scenario and condition, if it ran."""
        for r in self.results:
            if r.job.group == group and r.job.scenario == scenario and r.job.condition.key == condition:
                return r
        return None

    def group(self, name: str) -> list[JobResult]:
        """The jobs of one group, in the order they were built."""
        return [r for r in self.results if r.job.group == name]

    def sweep(self, scenario: str) -> list[JobResult]:
        """The rate-sweep jobs of a scenario, by increasing rate."""
        out = [r for r in self.results if r.job.group == "sweep" and r.job.scenario == scenario]
        return sorted(out, key=lambda r: r.job.rate_hz)

    def pushes(self) -> list[JobResult]:
        """The push-sweep jobs, by increasing force."""
        return sorted(self.group("push"), key=lambda r: push_force(r.job))


def source_commit() -> str:
    """The commit of the source tree this package runs from, if it is a git checkout and
    git is installed; else ``"unknown"`` (an installed wheel has none)."""
    root = Path(__file__).resolve().parents[4]  # python/omrctl/studies/eval/runner.py
    git = shutil.which("git")
    if git is None or not (root / ".git").exists():
        return "unknown"
    try:
        out = subprocess.run(
            [git, "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() or "unknown"


def _cpu_model() -> str:
    """The CPU's model name (Linux: /proc/cpuinfo), else the platform's processor string."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _load() -> str:
    """The 1-minute load average, if the platform has one (a shared machine shows it)."""
    try:
        return f"{os.getloadavg()[0]:.1f}"
    except (AttributeError, OSError):
        return "?"


def evaluate(
    config: SuiteConfig,
    *,
    workers: int | None = None,
    progress: bool | None = None,
    executor: Executor | None = None,
) -> Evaluation:
    """Tunes the baselines, then runs every job of ``config``: on ``executor`` if given
    (``workers`` then only names its size in the report), else on ``workers`` local
    processes (default: one per CPU)."""
    nw = workers if workers is not None else (os.cpu_count() or 1)
    t0 = time.perf_counter()
    started = time.strftime("%Y-%m-%d %H:%M:%S %Z")
    load_start = _load()
    tune_jobs = [
        TuneJob(
            kind,
            config.tune_omegas,
            config.rate_hz,
            config.duration,
            config.tail_window,
            config.max_sat_share,
            config.knee,
        )
        for kind in ("pid", "ct")
    ]
    tuned = run_jobs(tune_jobs, workers=min(nw, 2), executor=executor, progress=progress, label="tune    ")
    tuning = {t.kind: t for t in tuned if isinstance(t, TuneResult)}
    jobs = build_jobs(config, tuning["pid"].chosen, tuning["ct"].chosen)
    results = [r for r in run_jobs(jobs, workers=nw, executor=executor, progress=progress) if isinstance(r, JobResult)]
    meta = {
        "omrctl": __version__,
        "commit": source_commit(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs",
        "processor": _cpu_model(),
        "load": f"{load_start} at the start, {_load()} at the end (1-minute load average)",
        "executor": "local processes" if executor is None else type(executor).__name__,
    }
    return Evaluation(config, tuning, results, time.perf_counter() - t0, nw, started, meta)
