"""Independent training runs in worker processes, with their progress reports relayed to the caller.

Small models train on one thread at best (per-operation overhead dominates), so on a 2-core machine two runs
side by side take about half the wall time of two in a row. Workers are spawned (not forked: torch's thread
pools do not survive a fork); each task must be seeded on its own so that results do not depend on `jobs`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

from lwl2_ros.core.errors import ConfigError

Report = Callable[..., None]  # report(*message): progress from inside a task
TaskFn = Callable[[Any, Report], Any]  # fn(task, report) -> result; a module-level function (picklable)

_QUEUE = None  # the progress queue of a worker process


def _init(queue) -> None:
    global _QUEUE
    _QUEUE = queue


def _call(fn: TaskFn, task: Any) -> Any:
    return fn(task, lambda *message: _QUEUE.put(message))


def check_jobs(jobs: object) -> int:
    if isinstance(jobs, bool) or not isinstance(jobs, int) or not 1 <= jobs <= 64:
        raise ConfigError(f"jobs must be an integer in [1, 64], got {jobs!r}")
    return jobs


def run_tasks(fn: TaskFn, tasks: Sequence[Any], jobs: int = 1, on_report: Report | None = None) -> list[Any]:
    """[fn(task, report) for task in tasks], in `jobs` spawned processes when jobs > 1 (in this one otherwise);
    every report(*message) reaches on_report(*message) in this process."""
    jobs = min(check_jobs(jobs), max(1, len(tasks)))
    report = on_report if on_report is not None else (lambda *message: None)
    if jobs == 1:
        return [fn(task, report) for task in tasks]

    import multiprocessing as mp
    import queue as queue_mod
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    ctx = mp.get_context("spawn")
    progress = ctx.Queue()

    def drain() -> None:
        while True:
            try:
                message = progress.get_nowait()
            except queue_mod.Empty:
                return
            report(*message)

    with ProcessPoolExecutor(jobs, mp_context=ctx, initializer=_init, initargs=(progress,)) as pool:
        futures = [pool.submit(_call, fn, task) for task in tasks]
        pending = set(futures)
        while pending:
            _, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            drain()
        results = [f.result() for f in futures]
    time.sleep(0.05)  # the workers have exited; let the queue's feeder hand over what is left
    drain()
    return results
