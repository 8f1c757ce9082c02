"""Streaming analysis: chunks in (as the rig publishes them), verdicts out.

The ROS analyser node and the offline bag analysis both feed SampleChunk and
StrobeChunk objects (the fields of lapping_msgs LappingForce/MeshDeflection and
PoincareSection) into an Analyser; only the source of the chunks differs.
The window restarts at every amplitude change: data from before it, and from
the settle time after it, are discarded. Nothing here raises on bad data; a
problem shows up as an INSUFFICIENT_DATA verdict whose evidence names it.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from lapping_sim.analysis.classify import (
    REGIME_INSUFFICIENT_DATA,
    REGIME_NAMES,
    ChunkStats,
    Verdict,
    classify,
)
from lapping_sim.analysis.contact import CONTACT_NONE
from lapping_sim.analysis.settings import DEFAULT_SETTINGS, AnalysisSettings

EMPTY = np.zeros(0)
MAX_PROBLEMS = 20   # problems kept word for word in one verdict's evidence (memory bound)


@dataclass(frozen=True)
class SampleChunk:
    """One published sample chunk (LappingForce and MeshDeflection of one sequence number)."""

    sequence: int                   # chunk number, consecutive
    stamp: float                    # s, simulated time of the first sample
    sample_period: float            # s
    amplitude: float                # N m, T_a during the chunk
    force: NDArray[np.float64] = field(default_factory=lambda: EMPTY)       # N
    deflection: NDArray[np.float64] = field(default_factory=lambda: EMPTY)  # m
    peak_force: float = math.nan    # N, over every step of the chunk
    rms_force: float = math.nan     # N
    min_deflection: float = math.nan  # m
    max_deflection: float = math.nan  # m
    drive_side_impacts: int | None = None   # count over every step; None if not published
    back_side_impacts: int | None = None

    @property
    def length(self) -> int:
        return max(np.size(self.force), np.size(self.deflection))


@dataclass(frozen=True)
class StrobeChunk:
    """One published PoincareSection: strobe k at first_strobe_time + k strobe_period."""

    sequence: int
    first_strobe_time: float        # s
    strobe_period: float            # s
    x: NDArray[np.float64]          # delta / b
    x_dot: NDArray[np.float64]      # dx/dtau


def chunks_from_rig(chunk: Any, sequence: int, sample_period: float,
                    strobe_period: float) -> tuple[SampleChunk, StrobeChunk]:
    """The two chunks a rig node would publish for one core Chunk (duck-typed, no model:
    first_time, the sample arrays, strobes and statistics)."""
    stamp = float(chunk.first_time)
    first_strobe = float(chunk.strobe_time[0]) if np.size(chunk.strobe_time) else math.nan
    samples = SampleChunk(sequence, stamp, sample_period, float(chunk.amplitude),
                          np.asarray(chunk.force), np.asarray(chunk.deflection),
                          float(chunk.peak_force), float(chunk.rms_force),
                          float(chunk.min_deflection), float(chunk.max_deflection),
                          int(chunk.drive_side_impacts), int(chunk.back_side_impacts))
    strobes = StrobeChunk(sequence, first_strobe, strobe_period, np.asarray(chunk.strobe_x),
                          np.asarray(chunk.strobe_x_dot))
    return samples, strobes


@dataclass
class _Block:
    start: float                    # s, time of the first sample
    force: NDArray[np.float64]
    x: NDArray[np.float64]
    stats: ChunkStats | None        # None if the chunk was cut or carries no counts


class SlidingWindow:
    """The post-transient window: samples and strobes since the last amplitude change."""

    def __init__(self, settings: AnalysisSettings = DEFAULT_SETTINGS) -> None:
        self.settings = settings
        self.problems: list[str] = []   # why data were dropped since the last verdict
        self.unnoted = 0                # problems beyond MAX_PROBLEMS, only counted
        self.sample_period = math.nan   # s, of the last sample chunk
        self.strobe_period = math.nan   # s, of the last strobe chunk
        self.clear()
        self.amplitude = math.nan       # N m
        # s, start of the first chunk at the current amplitude (the first chunk seen counts as
        # a change: its past is unknown)
        self.change_time = math.nan

    def note(self, problem: str) -> None:
        """Keep a problem for the next verdict's evidence (the first MAX_PROBLEMS; the rest
        are counted)."""
        if len(self.problems) < MAX_PROBLEMS:
            self.problems.append(problem)
        else:
            self.unnoted += 1

    def take_problems(self) -> tuple[str, ...]:
        """The problems noted since the last call, and how many more there were."""
        problems = self.problems + ([f'{self.unnoted} more problems'] if self.unnoted else [])
        self.problems, self.unnoted = [], 0
        return tuple(problems)

    def clear(self) -> None:
        """Forget all buffered data (keeps the amplitude, its change time and the periods)."""
        self._blocks: deque[_Block] = deque()
        self._samples = 0
        self._next_sequence: int | None = None
        self._next_stamp = math.nan
        self._strobe_x: deque[NDArray[np.float64]] = deque()
        self._strobe_x_dot: deque[NDArray[np.float64]] = deque()
        self._strobes = 0
        self._next_strobe_time = math.nan
        self.latest_time = math.nan     # s, time of the newest sample or strobe

    @property
    def settle_time(self) -> float:
        """s; NaN until the strobe period is known."""
        return self.settings.settle_strobes * self.strobe_period

    def _settled_from(self) -> float:
        """s, the first time that belongs to the window (-inf before any chunk)."""
        if not math.isfinite(self.change_time):
            return -math.inf
        settle = self.settle_time
        return self.change_time + (settle if math.isfinite(settle) else 0.0)

    def _restart(self, change_time: float, amplitude: float, why: str) -> None:
        """Start afresh, as after an amplitude change at change_time."""
        if why:
            self.note(why)
        self.clear()
        self.amplitude = amplitude
        self.change_time = change_time

    def add_samples(self, chunk: SampleChunk) -> bool:
        """Append a sample chunk; False (and a problem noted) if it was unusable."""
        problem = _sample_problem(chunk)
        if problem:
            self.note(f'sample chunk {getattr(chunk, "sequence", "?")} dropped: {problem}')
            return False
        force = np.asarray(chunk.force, dtype=np.float64).reshape(-1)
        x = np.asarray(chunk.deflection, dtype=np.float64).reshape(-1) / self.settings.backlash
        dt, stamp = float(chunk.sample_period), float(chunk.stamp)
        if math.isfinite(self._next_stamp) and stamp < self._next_stamp - 0.5 * dt:
            self._restart(stamp - dt, float(chunk.amplitude),
                          f'sample chunk {chunk.sequence}: time went back from '
                          f'{self._next_stamp:.6g} s to {stamp:.6g} s (rig reset?), '
                          'window restarted')
        elif not _same(chunk.amplitude, self.amplitude):
            # strobes of the new amplitude may have arrived first: keep those after its settle time
            self._blocks.clear()
            self._samples = 0
            self.amplitude = float(chunk.amplitude)
            self.change_time = stamp - dt
            self._drop_strobes_before(self._settled_from())
        elif (self._next_sequence is not None and chunk.sequence != self._next_sequence) or (
                math.isfinite(self._next_stamp) and abs(stamp - self._next_stamp) > 0.5 * dt) \
                or (math.isfinite(self.sample_period) and not _same(dt, self.sample_period)):
            self.note(f'sample chunk {chunk.sequence}: gap or new sample period, '
                                 f'sample window restarted')
            self._blocks.clear()
            self._samples = 0
        self.sample_period = dt
        n = max(force.size, x.size)
        self._next_sequence = int(chunk.sequence) + 1
        self._next_stamp = stamp + n * dt
        self.latest_time = max(_finite_or(self.latest_time, -math.inf), stamp + (n - 1) * dt)
        stats = None
        if chunk.drive_side_impacts is not None and chunk.back_side_impacts is not None:
            stats = ChunkStats(n * dt, int(chunk.drive_side_impacts), int(chunk.back_side_impacts),
                               float(chunk.peak_force), float(chunk.rms_force),
                               float(chunk.min_deflection), float(chunk.max_deflection))
        self._blocks.append(_Block(stamp, force, x, stats))
        self._samples += n
        self._trim()
        return True

    def add_strobes(self, chunk: StrobeChunk) -> bool:
        """Append a strobe chunk; False (and a problem noted) if it was unusable."""
        problem = _strobe_problem(chunk)
        if problem:
            self.note(f'strobe chunk {getattr(chunk, "sequence", "?")} dropped: {problem}')
            return False
        x = np.asarray(chunk.x, dtype=np.float64).reshape(-1)
        v = np.asarray(chunk.x_dot, dtype=np.float64).reshape(-1)
        period = float(chunk.strobe_period)
        if x.size == 0:
            self.strobe_period = period
            return True
        first_time = float(chunk.first_strobe_time)
        if (math.isfinite(self._next_strobe_time)
                and first_time < self._next_strobe_time - 0.5 * period):
            self._restart(first_time - period, self.amplitude,
                          f'strobe chunk {chunk.sequence}: time went back from '
                          f'{self._next_strobe_time:.6g} s to {first_time:.6g} s (rig reset?), '
                          f'window restarted')
        elif (math.isfinite(self.strobe_period) and not _same(period, self.strobe_period)) or (
                math.isfinite(self._next_strobe_time)
                and abs(first_time - self._next_strobe_time) > 0.5 * period):
            self.note(f'strobe chunk {chunk.sequence}: gap or new strobe period, '
                                 f'strobe window restarted')
            self._strobe_x.clear()
            self._strobe_x_dot.clear()
            self._strobes = 0
        self.strobe_period = period
        self._next_strobe_time = first_time + x.size * period
        times = first_time + period * np.arange(x.size)
        self.latest_time = max(_finite_or(self.latest_time, -math.inf), float(times[-1]))
        keep = times >= self._settled_from()
        if np.any(keep):
            first = int(np.argmax(keep))
            self._strobe_x.append(x[first:])
            self._strobe_x_dot.append(v[first:])
            self._strobes += x.size - first
        self._trim()
        return True

    def _drop_strobes_before(self, time: float) -> None:
        """Keep only the buffered strobes at or after time."""
        if not self._strobes:
            return
        x, v = np.concatenate(self._strobe_x), np.concatenate(self._strobe_x_dot)
        times = self._next_strobe_time - self.strobe_period * np.arange(x.size, 0, -1)
        keep = times >= time
        self._strobe_x = deque([x[keep]])
        self._strobe_x_dot = deque([v[keep]])
        self._strobes = int(np.count_nonzero(keep))

    def _trim(self) -> None:
        """Drop strobes beyond window_strobes, and samples before the settle time or the span."""
        limit = self.settings.window_strobes
        while self._strobe_x and self._strobes - self._strobe_x[0].size >= limit:
            self._strobes -= self._strobe_x.popleft().size
            self._strobe_x_dot.popleft()
        if self._strobes > limit:
            cut = self._strobes - limit
            self._strobe_x[0] = self._strobe_x[0][cut:]
            self._strobe_x_dot[0] = self._strobe_x_dot[0][cut:]
            self._strobes = limit
        span = limit * self.strobe_period if math.isfinite(self.strobe_period) else math.inf
        start = max(self.latest_time - span, self._settled_from())
        max_samples, dt = self.settings.max_samples, self.sample_period
        while self._blocks:
            block = self._blocks[0]
            n = max(block.force.size, block.x.size)
            if block.start + (n - 1) * dt < start or self._samples - n >= max_samples:
                self._blocks.popleft()
                self._samples -= n
                continue
            late = math.ceil((start - block.start) / dt - 1e-6) if math.isfinite(start) else 0
            cut = max(late, self._samples - max_samples, 0)
            if cut > 0:   # a cut chunk's statistics no longer describe what is kept
                self._blocks[0] = _Block(block.start + cut * dt,
                                         block.force[cut:] if block.force.size else EMPTY,
                                         block.x[cut:] if block.x.size else EMPTY, None)
                self._samples -= cut
            break

    def arrays(self) -> dict[str, Any]:
        """The window's data, ready for classify()."""
        blocks = list(self._blocks)
        force = [b.force for b in blocks if b.force.size]
        x = [b.x for b in blocks if b.x.size]
        return {
            'x': np.concatenate(x) if x else EMPTY,
            'force': np.concatenate(force) if force else EMPTY,
            'strobe_x': np.concatenate(self._strobe_x) if self._strobes else EMPTY,
            'strobe_x_dot': np.concatenate(self._strobe_x_dot) if self._strobes else EMPTY,
            'chunk_stats': tuple(b.stats for b in blocks if b.stats is not None),
        }

    @property
    def strobe_count(self) -> int:
        return self._strobes

    @property
    def sample_count(self) -> int:
        return self._samples


class Analyser:
    """SlidingWindow + classify: the one entry point of the node and of offline analysis."""

    def __init__(self, mesh_period: float, settings: AnalysisSettings = DEFAULT_SETTINGS) -> None:
        self.mesh_period = float(mesh_period)   # s, one tooth mesh cycle (a rig parameter)
        self.settings = settings
        self.window = SlidingWindow(settings)

    def add_samples(self, chunk: SampleChunk) -> bool:
        """Feed a sample chunk; False if it was dropped (the next verdict says why)."""
        try:
            return self.window.add_samples(chunk)
        except Exception as error:   # never let one bad chunk stop the stream
            self.window.clear()
            self.window.note(f'sample chunk rejected ({type(error).__name__}: {error}), '
                                        f'window restarted')
            return False

    def add_strobes(self, chunk: StrobeChunk) -> bool:
        """Feed a strobe chunk; False if it was dropped (the next verdict says why)."""
        try:
            return self.window.add_strobes(chunk)
        except Exception as error:
            self.window.clear()
            self.window.note(f'strobe chunk rejected ({type(error).__name__}: {error}), '
                                        f'window restarted')
            return False

    def add(self, *chunks: SampleChunk | StrobeChunk) -> None:
        for chunk in chunks:
            if isinstance(chunk, StrobeChunk):
                self.add_strobes(chunk)
            else:
                self.add_samples(chunk)

    def snapshot(self) -> Snapshot:
        """The inputs of a verdict on the current window, copied: evaluate() may run later,
        in another thread, while chunks go on arriving. Takes the problems noted so far."""
        w = self.window
        problems = w.take_problems()
        if not math.isfinite(w.change_time):
            return Snapshot(problems, math.nan, 'no sample chunk received yet')
        if not math.isfinite(w.strobe_period):
            return Snapshot(problems, w.amplitude,
                            'no strobe chunk received yet (strobe period unknown)')
        if not math.isfinite(w.sample_period):
            return Snapshot(problems, w.amplitude, 'no sample period known')
        try:
            inputs = dict(w.arrays(), sample_period=w.sample_period,
                          strobe_period=w.strobe_period, amplitude=w.amplitude,
                          time_since_change=w.latest_time - w.change_time,
                          end_time=w.latest_time)
        except Exception as error:   # the streaming classifier reports, it never crashes
            return Snapshot(problems, w.amplitude,
                            f'analysis failed: {type(error).__name__}: {error}')
        return Snapshot(problems, w.amplitude, '', inputs)

    def evaluate(self, snapshot: Snapshot) -> Verdict:
        """The verdict on a snapshot; never raises."""
        problems = list(snapshot.problems)
        if snapshot.not_ready:
            return empty_verdict(snapshot.not_ready, problems, snapshot.amplitude)
        try:
            verdict = classify(**snapshot.inputs, mesh_period=self.mesh_period,
                               settings=self.settings)
        except Exception as error:   # the streaming classifier reports, it never crashes
            return empty_verdict(f'analysis failed: {type(error).__name__}: {error}', problems,
                                  snapshot.amplitude)
        if problems:
            verdict = _with_evidence(verdict, problems)
        return verdict

    def classify(self) -> Verdict:
        """A verdict on the current window; never raises."""
        return self.evaluate(self.snapshot())


@dataclass(frozen=True)
class Snapshot:
    """What one verdict is taken on (Analyser.snapshot): the window's data, copied."""

    problems: tuple[str, ...]       # why data were dropped since the previous snapshot
    amplitude: float                # N m
    not_ready: str = ''             # why no verdict can be taken; '' when it can
    inputs: dict[str, Any] = field(default_factory=dict)   # classify() keyword arguments


def empty_verdict(reason: str, problems: list[str], amplitude: float = math.nan) -> Verdict:
    return Verdict(REGIME_INSUFFICIENT_DATA, REGIME_NAMES[REGIME_INSUFFICIENT_DATA], 0,
                   CONTACT_NONE, 'unknown', math.nan, math.nan, math.nan, math.nan, math.nan, 0.0,
                   0.0, amplitude, math.nan, math.nan, math.nan, math.nan,
                   '; '.join(problems + [reason, '=> insufficient data']))


def _with_evidence(verdict: Verdict, problems: list[str]) -> Verdict:
    from dataclasses import replace
    return replace(verdict, evidence='; '.join(problems + [verdict.evidence]))


def _same(a: float, b: float) -> bool:
    return math.isfinite(a) and math.isfinite(b) and abs(a - b) <= 1e-9 * max(1.0, abs(a), abs(b))


def _finite_or(value: float, default: float) -> float:
    return value if math.isfinite(value) else default


def _number(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating))


def _sample_problem(chunk: Any) -> str:
    try:
        if not (_number(chunk.stamp) and math.isfinite(chunk.stamp)):
            return f'stamp = {chunk.stamp!r} is not a finite time'
        if not (_number(chunk.sample_period) and chunk.sample_period > 0
                and math.isfinite(chunk.sample_period)):
            return f'sample_period = {chunk.sample_period!r} must be finite and > 0 s'
        if not (_number(chunk.amplitude) and math.isfinite(chunk.amplitude)):
            return f'amplitude = {chunk.amplitude!r} is not finite'
        if not (_number(chunk.sequence)):
            return f'sequence = {chunk.sequence!r} is not an integer'
        force = np.asarray(chunk.force, dtype=np.float64).reshape(-1)
        x = np.asarray(chunk.deflection, dtype=np.float64).reshape(-1)
    except (AttributeError, TypeError, ValueError) as error:
        return f'malformed ({error})'
    if force.size == 0 and x.size == 0:
        return 'no samples'
    if force.size and x.size and force.size != x.size:
        return f'{force.size} force but {x.size} deflection samples'
    return ''


def _strobe_problem(chunk: Any) -> str:
    try:
        if not (_number(chunk.strobe_period) and chunk.strobe_period > 0
                and math.isfinite(chunk.strobe_period)):
            return f'strobe_period = {chunk.strobe_period!r} must be finite and > 0 s'
        x = np.asarray(chunk.x, dtype=np.float64).reshape(-1)
        v = np.asarray(chunk.x_dot, dtype=np.float64).reshape(-1)
        if x.size and not (_number(chunk.first_strobe_time)
                           and math.isfinite(chunk.first_strobe_time)):
            return f'first_strobe_time = {chunk.first_strobe_time!r} is not a finite time'
    except (AttributeError, TypeError, ValueError) as error:
        return f'malformed ({error})'
    if x.size != v.size:
        return f'{x.size} x but {v.size} x_dot strobes'
    return ''
