"""Rig messages in, verdicts out: the one stream the analyser node and the offline bag
analysis share (live rclpy messages or recorded rosbags ones: the same field names), so only
the source of the messages differs. Nothing here imports rclpy.
"""

from __future__ import annotations

import math
from typing import Any

from lapping_sim.analysis.published import sample_chunk, strobe_chunk
from lapping_sim.analysis.stream import SampleChunk, StrobeChunk


class SequencePairer:
    """Pairs LappingForce and MeshDeflection messages by sequence number, in either order.

    At most capacity unpaired messages are kept per topic; the oldest goes first
    (its partner was lost) and is counted in ``unpaired``. A sequence number far
    below the newest one seen (a restarted publisher counts from 1 again) forgets
    every waiting message and is counted in ``restarts``.
    """

    def __init__(self, capacity: int = 64) -> None:
        self.capacity = capacity
        self._force: dict[int, Any] = {}
        self._deflection: dict[int, Any] = {}
        self._newest = 0
        self.unpaired = 0       # messages forgotten without a partner
        self.restarts = 0

    def add_force(self, message: Any) -> SampleChunk | None:
        return self._add(message, self._force, self._deflection, first_is_force=True)

    def add_deflection(self, message: Any) -> SampleChunk | None:
        return self._add(message, self._deflection, self._force, first_is_force=False)

    def _add(self, message: Any, mine: dict, theirs: dict,
             first_is_force: bool) -> SampleChunk | None:
        sequence = int(message.sequence)
        if sequence < self._newest - self.capacity:
            self.restarts += 1
            self.unpaired += len(mine) + len(theirs)
            mine.clear()
            theirs.clear()
            self._newest = sequence
        self._newest = max(self._newest, sequence)
        other = theirs.pop(sequence, None)
        if other is None:
            mine[sequence] = message
            while len(mine) > self.capacity:      # the partner was lost: forget the oldest
                mine.pop(min(mine))
                self.unpaired += 1
            return None
        return sample_chunk(message, other) if first_is_force else sample_chunk(other, message)


class RigStream:
    """Rig messages in, a verdict out at every refresh_period boundary of the data's simulated time.

    The verdict at boundary T is taken on the chunks that start before T, fed to
    the Analyser in time order, once both the sample and the strobe stream have
    passed T. Which topic's message arrives first then never matters, so the
    live node and a replayed bag give the same verdicts on the same messages.

    With deferred=True a due verdict comes out as the Analyser's Snapshot, for
    Analyser.evaluate() to turn into the same Verdict elsewhere (the node's worker
    thread). Counts: ``late`` strobe chunks that came after the verdict their time
    belonged to was taken (fed to the next window instead), and ``overflow``
    chunks dropped because more than max_pending waited for the other stream.
    """

    def __init__(self, analyser: Any, refresh_period: float, strobe_lag: float = 0.1,
                 strobe_wait: float = 1.0, deferred: bool = False,
                 max_pending: int = 4096) -> None:
        self.analyser = analyser
        self.refresh_period = refresh_period
        # s of simulated time the samples may run ahead before strobes stop holding a
        # verdict back: strobe_lag while none has come (a bag recorded without them),
        # strobe_wait once they flow (a strobe message repaired by a resend arrives late;
        # a verdict taken without it would differ from the offline one)
        self.strobe_lag, self.strobe_wait = strobe_lag, strobe_wait
        self.deferred = deferred
        self.max_pending = max_pending
        self.pairer = SequencePairer()
        self._pending: list[tuple[float, int, SampleChunk | StrobeChunk]] = []
        self._sample_time = self._strobe_time = -math.inf
        self._boundary: float | None = None
        self._taken = -math.inf   # s, boundary of the last verdict taken
        self.late = self.overflow = 0

    def force(self, message: Any) -> Any:
        return self._paired(self.pairer.add_force(message))

    def deflection(self, message: Any) -> Any:
        return self._paired(self.pairer.add_deflection(message))

    def poincare(self, message: Any) -> Any:
        return self.add_strobes(strobe_chunk(message))

    def _paired(self, chunk: SampleChunk | None) -> Any:
        return None if chunk is None else self.add_samples(chunk)

    def add_samples(self, chunk: SampleChunk) -> Any:
        """A sample chunk already paired (what force and deflection make of two messages);
        the verdict it makes due, if any."""
        if not math.isfinite(chunk.stamp):
            return None
        if chunk.stamp < self._sample_time:   # the rig was reset: flush and start over
            self._feed(math.inf)
            self._boundary, self._strobe_time, self._taken = None, -math.inf, -math.inf
        self._sample_time = chunk.stamp
        self._hold((chunk.stamp, 0, chunk))
        return self._verdict_if_due()

    def add_strobes(self, chunk: StrobeChunk) -> Any:
        """A strobe chunk (what poincare makes of a message); the verdict it makes due, if any."""
        if math.isfinite(chunk.first_strobe_time):
            if chunk.first_strobe_time < self._taken:
                self.late += 1
            self._hold((chunk.first_strobe_time, 1, chunk))
            self._strobe_time = max(self._strobe_time, chunk.first_strobe_time)
        return self._verdict_if_due()

    def _hold(self, item: tuple[float, int, SampleChunk | StrobeChunk]) -> None:
        self._pending.append(item)
        if len(self._pending) > self.max_pending:   # the other stream stopped: keep the newest
            del self._pending[0]
            self.overflow += 1

    def _verdict_if_due(self) -> Any:
        period = self.refresh_period
        if self._boundary is None:
            if not math.isfinite(self._sample_time):
                return None
            self._boundary = (math.floor(self._sample_time / period) + 1) * period
        boundary = self._boundary
        lag = self.strobe_wait if math.isfinite(self._strobe_time) else self.strobe_lag
        strobes_behind = self._strobe_time < boundary and self._sample_time < boundary + lag
        if self._sample_time < boundary or strobes_behind:
            return None
        self._feed(boundary)
        self._taken = boundary
        self._boundary = (math.floor(self._sample_time / period) + 1) * period
        return self.analyser.snapshot() if self.deferred else self.analyser.classify()

    def _feed(self, boundary: float) -> None:
        ready = sorted((p for p in self._pending if p[0] < boundary), key=lambda p: p[:2])
        self._pending = [p for p in self._pending if p[0] >= boundary]
        for _, _, chunk in ready:
            self.analyser.add(chunk)
