"""Amplitude schedules: steps of (T_a, duration) in simulated time, from YAML files.

A schedule file is bounded (MAX_SCHEDULE_BYTES, MAX_STEPS), so loading one takes bounded
time and memory: a larger one is refused by its size before it is parsed."""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from functools import cached_property
import math
import numbers
import os
from pathlib import Path
import select

import yaml

from lapping_sim.errors import LappingError

SCENARIO_DIR = Path(__file__).resolve().parent.parent / 'scenarios'
DEFAULT_SCENARIO = SCENARIO_DIR / 'paper-scenario.yaml'
MAX_STEPS = 10_000                 # steps in one schedule
MAX_SCHEDULE_BYTES = 1_000_000     # bytes of a schedule file: 100 per step, comments and all
READ_WAIT = 0.05   # s at most a read of a schedule waits for data before it looks again
# the C parser when PyYAML has it: a schedule at the bound parses in about a tenth of the time
SAFE_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)


class ScenarioError(LappingError, ValueError):
    """A schedule file or step is unusable; the message names the file and the step."""


@dataclass(frozen=True)
class Step:
    amplitude: float   # T_a, N m
    duration: float    # s, simulated


@dataclass(frozen=True)
class Schedule:
    steps: tuple[Step, ...]

    @cached_property
    def duration(self) -> float:
        return sum(step.duration for step in self.steps)

    @cached_property
    def _starts(self) -> tuple[float, ...]:
        times, t = [], 0.0
        for step in self.steps:
            times.append(t)
            t += step.duration
        return tuple(times)

    def starts(self) -> list[float]:
        """Simulated time at which each step begins, s (the rig starts at 0)."""
        return list(self._starts)

    def index_at(self, time: float) -> int:
        """The step in force at a simulated time (the last one after the end); a bisection,
        since the player asks at every tick."""
        return max(bisect.bisect_right(self._starts, max(time, 0.0)) - 1, 0)

    def with_durations(self, duration: float) -> Schedule:
        return Schedule(tuple(Step(s.amplitude, duration) for s in self.steps))


def load_schedule(path: str | Path = DEFAULT_SCENARIO) -> Schedule:
    text = _read_bounded(Path(path))
    try:
        document = yaml.load(text, Loader=SAFE_LOADER)
    except (ValueError, RecursionError, yaml.YAMLError) as error:
        # ValueError: an integer beyond Python's digit limit; RecursionError: deep nesting
        raise ScenarioError(f'cannot read scenario {str(path)!r}: {_one_line(error)}') from None
    raw = document.get('steps') if isinstance(document, dict) else None
    if not isinstance(raw, list) or not raw:
        raise ScenarioError(f'scenario {str(path)!r}: expected a non-empty list under "steps"')
    if len(raw) > MAX_STEPS:
        raise ScenarioError(f'scenario {str(path)!r}: {len(raw)} steps, at most {MAX_STEPS}')
    return Schedule(tuple(_step(path, i, item) for i, item in enumerate(raw)))


def _read_bounded(path: Path) -> str:
    """The file's text if it has at most MAX_SCHEDULE_BYTES; a longer one (or a pipe that
    goes on) is refused after reading one byte past the bound, never read whole. A pipe is
    opened without waiting for its writer (none: read as empty)."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        with open(fd, 'rb', buffering=0) as f:
            os.set_blocking(fd, True)
            data = _read_up_to(f, MAX_SCHEDULE_BYTES + 1)
        if len(data) > MAX_SCHEDULE_BYTES:
            raise ScenarioError(f'scenario {str(path)!r}: larger than {MAX_SCHEDULE_BYTES} '
                                f'bytes (at most {MAX_STEPS} steps)')
        return str(data, 'utf-8')
    except (OSError, UnicodeDecodeError) as error:
        raise ScenarioError(f'cannot read scenario {str(path)!r}: {_one_line(error)}') from None


def _read_up_to(f, limit: int) -> memoryview:
    """At most limit bytes of the unbuffered file f, each read made once select says it will
    not block. A signal that comes just before a blocking read would not interrupt it, and
    its handler (a stop) would wait for the data; here it runs within READ_WAIT."""
    data, size = memoryview(bytearray(limit)), 0
    while size < limit:
        if not select.select([f], [], [], READ_WAIT)[0]:
            continue
        got = f.readinto(data[size:])
        if not got:
            break
        size += got
    return data[:size]


def _one_line(error: BaseException) -> str:
    return ' '.join(str(error).split())   # YAML's messages span several lines


def schedule_of(amplitudes: list[float], duration: float) -> Schedule:
    return Schedule(tuple(_step('command line', i, {'amplitude': a, 'duration': duration})
                          for i, a in enumerate(amplitudes)))


def _step(path: object, index: int, item: object) -> Step:
    where = f'scenario {str(path)!r}, step {index + 1}'
    if not isinstance(item, dict) or set(item) != {'amplitude', 'duration'}:
        raise ScenarioError(f'{where}: expected {{amplitude: N m, duration: s}}, got {item!r}')
    amplitude, duration = _number(where, item, 'amplitude'), _number(where, item, 'duration')
    if not (math.isfinite(amplitude) and amplitude >= 0):
        raise ScenarioError(f'{where}: amplitude {amplitude!r} must be finite and >= 0 N m')
    if not (math.isfinite(duration) and duration > 0):
        raise ScenarioError(f'{where}: duration {duration!r} must be > 0 s')
    return Step(amplitude, duration)


def _number(where: str, item: dict, key: str) -> float:
    """item[key] as a float if it is a number: a bool (true is 1 to float()) or a string
    ('10') is refused, since a schedule that says either meant something else."""
    value = item[key]
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ScenarioError(f'{where}: {key} must be a number, got {value!r}')
    try:
        return float(value)
    except OverflowError:   # an integer too large for a float: as infinite as it gets
        return math.inf
