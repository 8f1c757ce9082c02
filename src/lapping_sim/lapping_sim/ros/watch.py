"""What the analyser and recorder nodes keep besides their data, without rclpy: the
classification worker, per-topic input counts and silence, their /diagnostics rows, and
which publishers of a rig topic the recorder takes.

Back-pressure in the analyser: the executor thread only pairs, orders and windows
the chunks (cheap, bounded work per message) and, at each verdict boundary, hands a
Snapshot of the window to ClassifierWorker. The worker classifies one snapshot at a
time; a snapshot that arrives while another is still waiting replaces it, and the
replaced one is counted in ``skipped``. So a slow classification costs verdicts, which
are counted, never chunks; and every verdict that is published is the one the offline
analysis gives at the same boundary.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import importlib
import threading
import time
from collections import deque
from typing import Any, Callable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from std_msgs.msg import Header

from lapping_sim.analysis.classify import Verdict
from lapping_sim.analysis.stream import empty_verdict
from lapping_sim.bag.schema import split_type
from lapping_sim.bag.stats import OK, WARN, TopicCounter

# The type the recorder records on each of the rig's own topics, whoever publishes first.
EXPECTED_TYPES = {
    '/lapping/force': 'lapping_msgs/msg/LappingForce',
    '/lapping/deflection': 'lapping_msgs/msg/MeshDeflection',
    '/lapping/poincare': 'lapping_msgs/msg/PoincareSection',
    '/lapping/regime': 'lapping_msgs/msg/RegimeClassification',
    '/lapping/ultrasonic_amplitude': 'std_msgs/msg/Float64',
    '/clock': 'rosgraph_msgs/msg/Clock',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
}
DATA_TOPICS = ('/lapping/force', '/lapping/deflection', '/lapping/poincare')
HARDWARE_ID = 'lapping_rig'   # every node of the rig reports under this hardware_id


# glibc malloc: blocks from MMAP_THRESHOLD bytes up are mapped and unmapped on their own;
# at most ARENA_MAX heaps. By default glibc raises the threshold each time a mapped block is
# freed, after which the window's and the classifier's arrays (about 1 MB each, allocated
# and freed twice a second) come from heaps whose freed space is not returned: the
# analyser's resident memory then rose by about 1 MB a minute in the soak.
MALLOC_SETTINGS = ((-3, 128 * 1024), (-8, 2))   # (M_MMAP_THRESHOLD, bytes), (M_ARENA_MAX, n)


def _libc() -> Any:
    try:
        return ctypes.CDLL(ctypes.util.find_library('c') or 'libc.so.6')
    except OSError:
        return None


LIBC = _libc()


def bound_native_heap() -> bool:
    """Apply MALLOC_SETTINGS to this process (glibc only); False where it cannot."""
    try:
        return all(LIBC.mallopt(option, value) == 1 for option, value in MALLOC_SETTINGS)
    except AttributeError:
        return False


def trim_native_heap() -> None:
    """Return the heap's free pages to the system (glibc malloc_trim; about 1 ms). The
    middleware's message buffers (8 to 24 kB, below the mmap threshold) come and go in the
    heap, and its free space between live blocks is otherwise kept resident."""
    trim = getattr(LIBC, 'malloc_trim', None)
    if trim is not None:
        trim(0)


def diagnostic_array(rows: list[tuple], stamp: Any) -> DiagnosticArray:
    """A DiagnosticArray of (name, level, message, {key: value}) rows, all under HARDWARE_ID."""
    return DiagnosticArray(header=Header(stamp=stamp), status=[DiagnosticStatus(
        level=bytes([level]), name=name, message=text, hardware_id=HARDWARE_ID,
        values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])
        for name, level, text, values in rows])


def message_class(type_name: str) -> Any:
    """The Python class of 'pkg/msg/Type' (or 'pkg/Type'); ImportError or AttributeError."""
    package, name = split_type(type_name)
    return getattr(importlib.import_module(f'{package}.msg'), name)


def choose_publishers(topic: str, infos: list) -> tuple[list, dict[str, int]]:
    """(the publishers to record, {other type: publishers}) for a topic's endpoint infos:
    on the rig's own topics only the expected type counts; elsewhere the first one's."""
    if not infos:
        return [], {}
    wanted = EXPECTED_TYPES.get(topic, infos[0].topic_type)
    taken = [i for i in infos if i.topic_type == wanted]
    others: dict[str, int] = {}
    for info in infos:
        if info.topic_type != wanted:
            others[info.topic_type] = others.get(info.topic_type, 0) + 1
    return taken, others


def take_publishers(reception: Any, topic: str, infos: list) -> tuple[list, list[str]]:
    """choose_publishers, with the others noted in a bag.stats.Reception: (the publishers to
    record, a warning for each type of the others not seen before on this topic)."""
    taken, others = choose_publishers(topic, infos)
    return taken, [f'{topic}: ignoring {count} publisher(s) of {type_name}, not the type '
                   f'recorded there' for type_name, count in others.items()
                   if reception.ignore(topic, type_name, count)]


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


class InputWatch:
    """Per input topic: received, dropped (sequence gaps), restarts and silence."""

    def __init__(self, topics: list[str], stale_timeout: float, now: float) -> None:
        self.counters = {t: TopicCounter(since=now) for t in topics}
        self.stale_timeout = stale_timeout

    def update(self, topic: str, sequence: int, now: float, source: Any = None) -> None:
        self.counters[topic].update(int(sequence), now, source)

    def stale(self, now: float) -> dict[str, float]:
        """{topic: s silent} of the topics silent for longer than stale_timeout."""
        if not self.stale_timeout > 0:
            return {}
        silent = {t: c.silent_for(now) for t, c in self.counters.items()}
        return {t: s for t, s in silent.items() if s > self.stale_timeout}

    def rows(self, node: str, now: float, late: dict[str, int]) -> list[tuple]:
        """(name, level, message, values) per topic; late: {topic: late chunks}."""
        stale, rows = self.stale(now), []
        for topic, c in self.counters.items():
            values = {'received': c.received, 'dropped': c.missed, 'late': late.get(topic, 0),
                      'restarts': c.restarts, 'silent_s': f'{c.silent_for(now):.1f}'}
            if c.last is not None:
                values['last_sequence'] = c.last
            level = WARN if (c.missed or topic in stale) else OK
            text = (f'stale: silent for {stale[topic]:.1f} s (limit {self.stale_timeout:g} s)'
                    if topic in stale else 'waiting for data' if not c.received else
                    f'{c.received} received, {c.missed} dropped, {values["late"]} late')
            rows.append((f'{node}: {topic}', level, text, values))
        return rows


def stale_verdict(stale: dict[str, float], timeout: float) -> Verdict:
    """The insufficient-data verdict that replaces a latched one when the input stops;
    no window, so no stamp (time 0) and no amplitude."""
    silent = ', '.join(f'{t} for {s:.1f} s' for t, s in sorted(stale.items()))
    return empty_verdict(f'stale: no data on {silent} (limit {timeout:g} s)', [])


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
