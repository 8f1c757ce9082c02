"""Amplitude schedules: steps of (T_a, duration) in simulated time, from YAML files."""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path

import yaml

from lapping_sim.errors import LappingError

SCENARIO_DIR = Path(__file__).resolve().parent.parent / 'scenarios'
DEFAULT_SCENARIO = SCENARIO_DIR / 'paper-scenario.yaml'


class ScenarioError(LappingError, ValueError):
    """A schedule file or step is unusable; the message names the file and the step."""


@dataclass(frozen=True)
class Step:
    amplitude: float   # T_a, N m
    duration: float    # s, simulated


@dataclass(frozen=True)
class Schedule:
    steps: tuple[Step, ...]

    @property
    def duration(self) -> float:
        return sum(step.duration for step in self.steps)

    def starts(self) -> list[float]:
        """Simulated time at which each step begins, s (the rig starts at 0)."""
        times, t = [], 0.0
        for step in self.steps:
            times.append(t)
            t += step.duration
        return times

    def index_at(self, time: float) -> int:
        """The step in force at a simulated time (the last one after the end)."""
        starts = self.starts()
        return max(i for i, start in enumerate(starts) if start <= max(time, 0.0))

    def with_durations(self, duration: float) -> Schedule:
        return Schedule(tuple(Step(s.amplitude, duration) for s in self.steps))


def load_schedule(path: str | Path = DEFAULT_SCENARIO) -> Schedule:
    try:
        document = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ScenarioError(f'cannot read scenario {str(path)!r}: {error}') from None
    raw = document.get('steps') if isinstance(document, dict) else None
    if not isinstance(raw, list) or not raw:
        raise ScenarioError(f'scenario {str(path)!r}: expected a non-empty list under "steps"')
    return Schedule(tuple(_step(path, i, item) for i, item in enumerate(raw)))


def schedule_of(amplitudes: list[float], duration: float) -> Schedule:
    return Schedule(tuple(_step('command line', i, {'amplitude': a, 'duration': duration})
                          for i, a in enumerate(amplitudes)))


def _step(path: object, index: int, item: object) -> Step:
    where = f'scenario {str(path)!r}, step {index + 1}'
    if not isinstance(item, dict) or set(item) != {'amplitude', 'duration'}:
        raise ScenarioError(f'{where}: expected {{amplitude: N m, duration: s}}, got {item!r}')
    try:
        amplitude, duration = float(item['amplitude']), float(item['duration'])
    except (TypeError, ValueError):
        raise ScenarioError(f'{where}: amplitude and duration must be numbers, '
                            f'got {item!r}') from None
    if not (math.isfinite(amplitude) and amplitude >= 0):
        raise ScenarioError(f'{where}: amplitude {amplitude!r} must be finite and >= 0 N m')
    if not (math.isfinite(duration) and duration > 0):
        raise ScenarioError(f'{where}: duration {duration!r} must be > 0 s')
    return Step(amplitude, duration)
