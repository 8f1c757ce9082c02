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

from collections.abc import Callable, Sequence
import logging
import os
import threading
import time
from typing import Any
import uuid

from lapping_sim.studies.errors import StudyError

Log = Callable[[str], None]
ProgressHook = Callable[[str, int], None]   # (task name, points of it done so far)
PROGRESS_TOPIC = 'lapping-sim-progress'
SCHEDULER_PROTOCOLS = ('tcp', 'tls', 'ws', 'wss')   # Dask's network transports
_in_process_hook: ProgressHook | None = None


def report_progress(task_name: str, points: int) -> None:
    """Called by a running task: how many of its points are done (for the progress line only).

    In a Dask worker it is an event to the client; in process it goes straight there."""
    if _in_process_hook is not None:
        _in_process_hook(task_name, points)
        return
    try:
        from distributed import get_worker
        worker = get_worker()
    except (ImportError, ValueError):   # not in a worker: nobody is listening
        return
    worker.log_event(PROGRESS_TOPIC, (task_name, points))


class Progress:
    """Points done (finished tasks and the running ones' reports), rate and ETA, written at
    most once per interval and at the end. Thread-safe: Dask calls `running` from its loop."""

    def __init__(self, label: str, total: int, write: Log, interval: float = 1.0,
                 done: int = 0) -> None:
        self.label, self.total, self.write, self.interval = label, total, write, interval
        self.finished = self.already = done
        self.partial: dict[str, int] = {}
        self.last = time.monotonic()
        self.start: float | None = None   # the rate is measured from the first report on
        self.lock = threading.Lock()

    @property
    def done(self) -> int:
        return self.finished + sum(self.partial.values())

    def running(self, task_name: str, points: int) -> None:
        with self.lock:
            self.partial[task_name] = points
            self._first_report()
            self._maybe_write(final=False)

    def add(self, points: int, task_name: str = '') -> None:
        with self.lock:
            self.partial.pop(task_name, None)
            self.finished += points
            self._first_report()
            self._maybe_write(final=self.finished >= self.total)

    def _first_report(self) -> None:
        # start-up (a cluster, numba's cache) is not in the rate: it would spoil the ETA
        if self.start is None:
            self.start, self.already = time.monotonic(), self.done

    def _maybe_write(self, final: bool) -> None:
        now = time.monotonic()
        if now - self.last >= self.interval or final:
            self.last = now
            self.write(self.line(now))

    def line(self, now: float | None = None) -> str:
        start = self.start if self.start is not None else time.monotonic()
        elapsed = (now or time.monotonic()) - start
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


def check_scheduler_address(address: str) -> None:
    """StudyError unless address is PROTOCOL://HOST:PORT (or HOST:PORT, tcp), as `dask
    scheduler` prints it: said before any work instead of by Dask's traceback."""
    protocol, sep, rest = address.partition('://')
    if not sep:
        protocol, rest = 'tcp', address
    host, colon, port = rest.rpartition(':')
    if (protocol in SCHEDULER_PROTOCOLS and colon and host and port.isdigit()
            and 0 < int(port) < 65536):
        return
    raise StudyError(f'--scheduler {address!r}: expected PROTOCOL://HOST:PORT with PROTOCOL '
                     f'one of {", ".join(SCHEDULER_PROTOCOLS)} and PORT 1..65535, e.g. '
                     'tcp://127.0.0.1:8786')


def run_tasks(function: Callable[[Any], Any], tasks: Sequence[Any],
              on_result: Callable[[Any, Any], None], scheduler: str | None = None,
              workers: int | None = None, log: Log = lambda _: None,
              label: str = 'tasks', on_progress: ProgressHook | None = None) -> None:
    """function(task) for every task; on_result(task, result) in this process as each finishes.

    A task has a `name` (for messages); a task that raises stops the run with a StudyError
    (the results already handed to on_result stay where it put them)."""
    if not tasks:
        return
    if workers == 0 and scheduler is None:
        global _in_process_hook
        _in_process_hook = on_progress
        try:
            for task in tasks:
                on_result(task, function(task))
        finally:
            _in_process_hook = None
        return
    from distributed import Client, as_completed

    if scheduler is not None:
        check_scheduler_address(scheduler)
        try:
            client = Client(scheduler, timeout='10s')
        except (OSError, TimeoutError) as error:
            raise StudyError(f'cannot reach the Dask scheduler at {scheduler}: {error}') from None
        cluster = None
        if workers is not None:
            log(f'{label}: --workers {workers} ignored: the cluster at {scheduler} has its own')
        connected = len(client.scheduler_info()['workers'])
        log(f'{label}: scheduler {scheduler}, {connected} workers, '
            f'dashboard {client.dashboard_link}'
            + ('' if connected else ' (the tasks wait for a `dask worker` to connect)'))
    else:
        count = max(1, min(workers or default_workers(), len(tasks)))
        cluster = local_cluster(count)
        client = Client(cluster)
        log(f'{label}: LocalCluster of {count} worker processes on 127.0.0.1, '
            f'dashboard {client.dashboard_link}')
    try:
        if on_progress is not None:
            client.subscribe_topic(PROGRESS_TOPIC, lambda event: on_progress(*event[1]))
        run = uuid.uuid4().hex[:8]
        futures = {client.submit(function, task, key=f'{label}-{run}-{i}', pure=False): task
                   for i, task in enumerate(tasks)}
        for future in as_completed(futures):
            try:
                result = future.result()
            except Exception as error:   # the task's own error, raised here by Dask
                raise StudyError(f'{label}: task {futures[future].name} failed: '
                                 f'{type(error).__name__}: {error}; finished tasks are kept: '
                                 f'rerun the same command to finish') from error
            on_result(futures[future], result)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
