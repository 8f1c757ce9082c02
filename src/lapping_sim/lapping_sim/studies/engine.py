"""The one way the project fans work out: tasks on a Dask cluster, results back as they finish.

Without a scheduler address a distributed.LocalCluster of worker processes (one
thread each: the kernel holds the GIL) is started on 127.0.0.1, its dashboard
address reported, and shut down at the end. With an address (tcp://HOST:PORT)
the tasks go to a cluster started with the standard `dask scheduler` and
`dask worker` commands. workers=0 runs the tasks in this process, one after the
other (the reference the tests compare with). A worker that dies mid-task loses
nothing: the scheduler runs its task again on another worker.

A task function and its argument are pickled by reference, so a worker needs
the project's ROS-free packages importable (lapping_sim.core, .analysis,
.studies); nothing of rclpy is imported by a task.
"""

from __future__ import annotations

import logging
import os
import time
import uuid
from typing import Any, Callable, Sequence

from .errors import StudyError

Log = Callable[[str], None]


class Progress:
    """Points done, rate and ETA, written at most once per interval (and at the end)."""

    def __init__(self, label: str, total: int, write: Log, interval: float = 1.0,
                 done: int = 0) -> None:
        self.label, self.total, self.write, self.interval = label, total, write, interval
        self.done = self.already = done
        self.start = self.last = time.monotonic()

    def add(self, points: int) -> None:
        self.done += points
        now = time.monotonic()
        if now - self.last >= self.interval or self.done >= self.total:
            self.last = now
            self.write(self.line(now))

    def line(self, now: float | None = None) -> str:
        elapsed = (now or time.monotonic()) - self.start
        fresh = self.done - self.already
        rate = fresh / elapsed if elapsed > 0 else 0.0
        left = self.total - self.done
        eta = _duration(left / rate) if rate > 0 else '?'
        percent = 100 * self.done / self.total if self.total else 100.0
        return (f'{self.label}: {self.done}/{self.total} points ({percent:.1f}%), '
                f'{rate:.3g} points/s, ETA {eta}')


def _duration(seconds: float) -> str:
    seconds = round(seconds)
    minutes, seconds = divmod(seconds, 60)
    hours, minutes = divmod(minutes, 60)
    return f'{hours}h{minutes:02d}m{seconds:02d}s' if hours else f'{minutes}m{seconds:02d}s'


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, 'sched_getaffinity') else os.cpu_count() or 1


def local_cluster(workers: int) -> Any:
    """A LocalCluster of `workers` single-threaded processes, bound to 127.0.0.1."""
    from distributed import LocalCluster
    return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host='127.0.0.1',
                        scheduler_port=0, dashboard_address='127.0.0.1:0',
                        worker_dashboard_address='127.0.0.1:0', silence_logs=logging.ERROR)


def run_tasks(function: Callable[[Any], Any], tasks: Sequence[Any],
              on_result: Callable[[Any, Any], None], scheduler: str | None = None,
              workers: int | None = None, log: Log = lambda _: None,
              label: str = 'tasks') -> None:
    """function(task) for every task; on_result(task, result) in this process as each finishes."""
    if not tasks:
        return
    if workers == 0 and scheduler is None:
        for task in tasks:
            on_result(task, function(task))
        return
    from distributed import Client, as_completed

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout='10s')
        except (OSError, TimeoutError) as error:
            raise StudyError(f'cannot reach the Dask scheduler at {scheduler}: {error}') from None
        cluster = None
        log(f'{label}: scheduler {scheduler}, {len(client.scheduler_info()["workers"])} workers, '
            f'dashboard {client.dashboard_link}')
    else:
        count = max(1, min(workers or default_workers(), len(tasks)))
        cluster = local_cluster(count)
        client = Client(cluster)
        log(f'{label}: LocalCluster of {count} worker processes on 127.0.0.1, '
            f'dashboard {client.dashboard_link}')
    try:
        run = uuid.uuid4().hex[:8]
        futures = {client.submit(function, task, key=f'{label}-{run}-{i}', pure=False): task
                   for i, task in enumerate(tasks)}
        for future in as_completed(futures):
            on_result(futures[future], future.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
