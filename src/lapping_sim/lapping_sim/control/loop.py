"""Bookkeeping of the controller loop, shared by the node and the offline loop (no rclpy).

RefreshSchedule knows, from the stamps of the published chunks alone, at which
chunk the analyser owes a verdict: it applies the rule of
lapping_sim.analysis.rig_stream.RigStream (a verdict at boundary T once a chunk starting at
or after T arrives; boundaries every refresh_period of simulated time). In
lockstep the controller steps so that such a chunk is always the last of its
batch, waits for that verdict, and only then changes T_a. Every amplitude change
therefore happens right after the first chunk past a boundary, whatever the batch
sizes or the delivery timing: the same search gives the same data, bit for bit.

LockstepGate applies that rule to what the lockstep controller sees (its step
responses, the chunks on lapping/force, the verdicts on lapping/regime, in any
order) and says when to act. ForceLog keeps the per-chunk force statistics of
lapping/force for the report. ControlLoop puts them together with the search:
every decision of the controller node, which only does the ROS input and output
(run_offline feeds it the same way from the core).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

from lapping_sim.control.search import UNSETTLED


class RefreshSchedule:
    def __init__(self, refresh_period: float = 0.5) -> None:
        if not (math.isfinite(refresh_period) and refresh_period > 0):
            raise ValueError(f'refresh_period = {refresh_period!r}: must be finite and > 0 s')
        self.period = refresh_period
        self.boundary: float | None = None   # s, of the next verdict
        self.stamp: float | None = None      # s, of the last chunk
        self.chunk: float | None = None      # s, chunk duration, from the last two stamps

    def add(self, stamp: float) -> float | None:
        """Record the next chunk's stamp; the boundary whose verdict it makes due, or None."""
        if self.stamp is not None and stamp < self.stamp:   # rig reset: as RigStream, start over
            self.boundary, self.chunk = None, None
        elif self.stamp is not None and stamp > self.stamp:
            self.chunk = stamp - self.stamp
        self.stamp = stamp
        if self.boundary is None:
            self.boundary = self._after(stamp)
        if stamp < self.boundary:
            return None
        due, self.boundary = self.boundary, self._after(stamp)
        return due

    def _after(self, stamp: float) -> float:
        return (math.floor(stamp / self.period) + 1) * self.period

    def chunks_to_step(self, limit: int = 1000) -> int:
        """Chunks to step next: up to half a chunk short of the boundary, else one (at most limit).

        A batch then never holds a chunk past a boundary except as its last chunk.
        """
        if self.stamp is None or self.chunk is None or self.boundary is None:
            return 1
        short = math.floor((self.boundary - 0.5 * self.chunk - self.stamp) / self.chunk)
        return max(1, min(limit, short))


class LockstepGate:
    """When the lockstep controller may act: its stepped chunks are in, and so is the verdict
    they made due, if any.

    Each of stepped(), chunk() and verdict() returns None (wait) or, once per step,
    what to act on: [] (step on) or [(stamp, the verdict made due)].
    """

    def __init__(self, refresh_period: float = 0.5) -> None:
        self.schedule = RefreshSchedule(refresh_period)
        self.awaited: int | None = None     # sequence of the last chunk of the pending step
        self.sequence = 0                   # of the last chunk seen
        self.due: float | None = None       # s, boundary of the verdict waited for
        self._verdicts: list[tuple[float, Any]] = []

    def batch(self, limit: int = 1000) -> int:
        return self.schedule.chunks_to_step(limit)

    def stepped(self, sequence: int) -> list[Any] | None:
        self.awaited = sequence
        return self._ready()

    def chunk(self, sequence: int, stamp: float) -> list[Any] | None:
        due = self.schedule.add(stamp)
        if due is not None:
            if self.due is not None:
                raise RuntimeError(f'verdicts at {self.due:g} s and {due:g} s due in one step')
            self.due = due
        self.sequence = sequence
        return self._ready()

    def verdict(self, stamp: float, verdict: Any) -> list[Any] | None:
        """A verdict stamped stamp (s, the end of its window)."""
        self._verdicts.append((stamp, verdict))
        return self._ready()

    def _ready(self) -> list[Any] | None:
        if self.awaited is None or self.sequence < self.awaited:
            return None
        taken = []
        if self.due is not None:
            # the window ends within a chunk of its boundary; boundaries are a period apart
            half = 0.5 * self.schedule.period
            taken = [(t, v) for t, v in self._verdicts if abs(t - self.due) < half][-1:]
            if not taken:
                return None
        self._verdicts, self.due, self.awaited = [], None, None
        return taken


@dataclass(frozen=True)
class ChunkForce:
    stamp: float           # s, first sample
    amplitude: float       # N m
    peak_force: float      # N
    rms_force: float       # N
    drive_side_impacts: int
    back_side_impacts: int

    @classmethod
    def of(cls, message: Any, stamp: float) -> ChunkForce:
        """From a lapping_msgs/LappingForce (live or recorded) stamped stamp (s)."""
        return cls(stamp, message.ultrasonic_amplitude, message.peak_force, message.rms_force,
                   message.drive_side_impacts, message.back_side_impacts)


@dataclass(frozen=True)
class ForceSummary:
    chunks: int
    peak_force: float      # N, max over the chunks
    rms_force: float       # N, RMS over the chunks (equal durations)
    impacts: int           # drive- and back-side, over the chunks


class ForceLog:
    """Per-chunk statistics of lapping/force, at most `capacity` chunks."""

    def __init__(self, capacity: int = 100_000) -> None:
        self.capacity = capacity
        self.chunks: list[ChunkForce] = []

    def add(self, chunk: ChunkForce) -> None:
        self.chunks.append(chunk)
        if len(self.chunks) > self.capacity:
            del self.chunks[:len(self.chunks) - self.capacity]

    def summary(self, amplitude: float, start: float = -math.inf,
                end: float = math.inf) -> ForceSummary:
        """Over the chunks at amplitude with start <= stamp <= end (a verdict's window)."""
        picked = [c for c in self.chunks if same_amplitude(c.amplitude, amplitude)
                  and start <= c.stamp <= end]
        if not picked:
            return ForceSummary(0, math.nan, math.nan, 0)
        return ForceSummary(len(picked), max(c.peak_force for c in picked),
                            math.sqrt(sum(c.rms_force ** 2 for c in picked) / len(picked)),
                            sum(c.drive_side_impacts + c.back_side_impacts for c in picked))


def same_amplitude(a: float, b: float) -> bool:
    """Equal up to rounding (1e-9 N m): a verdict's T_a against the commanded one."""
    return math.isfinite(a) and math.isfinite(b) and abs(a - b) <= 1e-9 * max(1.0, abs(a))



@dataclass(frozen=True)
class Decided:
    """The verdict that decided a probe: its window and regime."""

    end_time: float        # s, the verdict's stamp
    window_length: float   # s
    regime_name: str


@dataclass(frozen=True)
class Settled:
    amplitude: float   # N m, to command
    verified: bool     # periodic impacts there, as the rig ended up
    text: str          # 'settled on T_a = ... (regime ..., peak force ... N, RMS ... N)'
    # the stdout line: 'controller: settled amplitude=X regime=... probes=N: text'
    line: str


def settle_report(search: Any, forces: ForceLog, decided: dict[float, Decided],
                  error: str = '') -> Settled:
    """What to command at the end, and the report.

    The force statistics are those of lapping/force over the deciding verdict's window.
    On an error, or without a result, T_a = 0 (ultrasound off).
    """
    amplitude = search.result if search.result is not None and not error else 0.0
    d = decided.get(amplitude)
    force = (forces.summary(amplitude, d.end_time - d.window_length - 1e-9, d.end_time) if d
             else forces.summary(math.nan))
    regime = d.regime_name if d else 'unknown'
    text = (f'settled on T_a = {amplitude:g} N m (regime {regime}, peak force '
            f'{force.peak_force:.1f} N, RMS {force.rms_force:.1f} N)')
    line = (f'controller: settled amplitude={amplitude!r} regime={regime.replace(" ", "_")} '
            f'probes={len(search.history)}: {text}')
    return Settled(amplitude, bool(search.verified and not error), text, line)


# What the node is to do next (ControlLoop's answers; None: wait).
STEP, PROBE, DONE = 'step', 'probe', 'done'


class ControlLoop:
    """The controller's decisions, without middleware: fed what the node receives.

    chunk(), verdict() and stepped() (lockstep only) return None (wait), STEP (step
    the simulator again), PROBE (command search.current, then step) or DONE.
    Verdicts count only for the amplitude being probed. log: a callable taking a
    line (the node's logger), or None.
    """

    def __init__(self, search: Any, refresh_period: float = 0.5, lockstep: bool = True,
                 log: Any = None) -> None:
        self.search, self.lockstep, self.log = search, lockstep, log or (lambda line: None)
        self.gate, self.forces = LockstepGate(refresh_period), ForceLog()
        self.decided: dict[float, Decided] = {}

    def batch(self, limit: int) -> int:
        return self.gate.batch(limit)

    def stepped(self, sequence: int) -> str | None:
        return self._act(self.gate.stepped(sequence))

    def chunk(self, force: Any, stamp: float) -> str | None:
        """A lapping/force message stamped stamp (s)."""
        self.forces.add(ChunkForce.of(force, stamp))
        return self._act(self.gate.chunk(int(force.sequence), stamp)) if self.lockstep else None

    def verdict(self, verdict: Any, stamp: float) -> str | None:
        """A lapping/regime verdict (message or Verdict) stamped stamp (s)."""
        if self.lockstep:
            return self._act(self.gate.verdict(stamp, verdict))
        return None if self.search.done else self._take(stamp, verdict)

    def _act(self, taken: list | None) -> str | None:
        if taken is None:
            return None
        return (self._take(*taken[0]) if taken else None) or STEP

    def _take(self, stamp: float, verdict: Any) -> str | None:
        current = self.search.current
        if not same_amplitude(verdict.ultrasonic_amplitude, current):
            return None
        self.log(f'verdict at T_a = {current:g} N m: {verdict.regime_name} '
                 f'(window {verdict.window_length:.3f} s)')
        if verdict.regime not in UNSETTLED:
            self.decided[current] = Decided(stamp, verdict.window_length, verdict.regime_name)
        self.search.observe(verdict.regime)
        if self.search.done:
            return DONE
        return PROBE if self.search.current != current else None

    def report(self, error: str = '') -> Settled:
        return settle_report(self.search, self.forces, self.decided, error)
