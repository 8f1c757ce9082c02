"""The analyser's classification worker and its /diagnostics row, without rclpy.

Back-pressure: the executor thread only pairs, orders and windows the chunks (cheap,
bounded work per message) and, at each verdict boundary, hands a Snapshot of the window
to ClassifierWorker. The worker classifies one snapshot at a time; a snapshot that arrives
while another is still waiting replaces it, and the replaced one is counted in
``skipped``. So a slow classification costs verdicts, which are counted, never chunks; and
every verdict that is published is the one the offline analysis gives at the same boundary.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
import threading
import time
from typing import Any

from lapping_sim.analysis.classify import Verdict
from lapping_sim.bag.stats import OK, WARN


class ClassifierWorker:
    """A thread that turns snapshots into verdicts, one waiting at most (see module doc).

    evaluate: Snapshot -> Verdict; notify(): called from the worker after each verdict
    (a guard condition's trigger wakes the executor). extra_delay: s of sleep after each
    classification, test-only: it stands in for a slow machine."""

    def __init__(self, evaluate: Callable[[Any], Verdict], notify: Callable[[], None],
                 extra_delay: float = 0.0) -> None:
        self.evaluate, self.notify, self.extra_delay = evaluate, notify, extra_delay
        self.results: deque[tuple[Verdict, float]] = deque()   # taken by the executor thread
        self.submitted = self.skipped = self.classified = 0
        self.skipped_reported = 0   # skipped as of the last classification_row
        self.last_cost = self.max_cost = 0.0   # s, of one classification
        self._waiting: Any = None
        self._wake = threading.Condition()
        self._stopped = False
        self._thread = threading.Thread(target=self._run, name='classifier', daemon=True)
        self._thread.start()

    def submit(self, snapshot: Any) -> None:
        with self._wake:
            self.submitted += 1
            if self._waiting is not None:
                self.skipped += 1
            self._waiting = snapshot
            self._wake.notify()

    def stop(self, timeout: float = 2.0) -> None:
        with self._wake:
            self._stopped = True
            self._wake.notify()
        self._thread.join(timeout)

    def _run(self) -> None:
        while True:
            with self._wake:
                while self._waiting is None and not self._stopped:
                    self._wake.wait()
                if self._stopped:
                    return
                snapshot, self._waiting = self._waiting, None
            start = time.perf_counter()
            verdict = self.evaluate(snapshot)
            if self.extra_delay > 0:
                time.sleep(self.extra_delay)
            self.last_cost = time.perf_counter() - start
            self.max_cost = max(self.max_cost, self.last_cost)
            self.classified += 1
            self.results.append((verdict, self.last_cost))
            self.notify()


def classification_row(node: str, worker: ClassifierWorker, verdict: Verdict | None,
                       stale: dict[str, float], stream: Any) -> tuple:
    """The analyser's own status: the latest verdict, what the worker did, and the chunks
    the stream (a RigStream) could not use."""
    values = {'regime': verdict.regime_name if verdict else 'none yet',
              'evidence': verdict.evidence if verdict else '',
              'window_s': f'{verdict.window_length:.3f}' if verdict else '0',
              'strobes': verdict.strobes if verdict else 0,
              'verdicts_due': worker.submitted, 'verdicts_published': worker.classified,
              'verdicts_skipped': worker.skipped,
              'classify_ms': f'{1e3 * worker.last_cost:.2f}',
              'classify_ms_max': f'{1e3 * worker.max_cost:.2f}',
              'chunks_unpaired': stream.pairer.unpaired, 'chunks_overflow': stream.overflow}
    level, text = OK, values['regime']
    if stale:
        level, text = WARN, 'stale: ' + ', '.join(sorted(stale)) + ' silent'
    elif worker.skipped > worker.skipped_reported:
        level = WARN
        text += (f' ({worker.skipped - worker.skipped_reported} verdicts skipped since the last '
                 f'report: classification fell behind)')
    worker.skipped_reported = worker.skipped
    return (f'{node}: classification', level, text, {k: str(v) for k, v in values.items()})
