"""Operating maps: the regime over two rig parameters, a row per task on the engine.

Each row (one y value, one direction) is a continuation along x that carries
the state from point to point, because attractors coexist: 'up' runs x upward,
'down' downward. A row is a task; its points go to the table the moment it is
back, and a rerun of the same study computes only the rows the table lacks.
A sweep is the same study with no y axis.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass
import math
from pathlib import Path
import time
from typing import Any

import numpy as np

from lapping_sim.analysis.classify import (
    REGIME_CHAOTIC,
    REGIME_PERIODIC_IMPACTS,
    REGIME_QUASI_PERIODIC,
)
from lapping_sim.core.errors import ParameterError
from lapping_sim.core.params import RigParameters
from lapping_sim.studies import table
from lapping_sim.studies.axes import Axis, check_grid
from lapping_sim.studies.engine import Log, Progress, report_progress, run_tasks
from lapping_sim.studies.point import continue_row

DIRECTIONS = {'up': ('up',), 'down': ('down',), 'both': ('up', 'down')}
STROBE_DIR = 'strobes'
# Beyond the onset of chaos, as the controller's search counts it.
BEYOND_ONSET = (REGIME_CHAOTIC, REGIME_QUASI_PERIODIC)


@dataclass(frozen=True)
class Study:
    """What is computed: the rig, the axes, the directions, the settle time and the window."""

    params: RigParameters
    x: Axis
    y: Axis | None
    directions: tuple[str, ...]
    settle: float                 # s simulated at each point before it is judged
    window: float                 # s analysed where the quick evidence does not decide
    kind: str = 'map'

    def __post_init__(self) -> None:
        if not (math.isfinite(self.settle) and self.settle >= 0):
            raise ParameterError('settle', self.settle, 'must be finite and >= 0 s')
        if not (math.isfinite(self.window) and self.window > 0):
            raise ParameterError('window', self.window, 'must be finite and > 0 s')
        for direction in self.directions:
            if direction not in DIRECTIONS['both']:
                raise ParameterError('--direction', direction, 'must be up or down')
        check_grid(self.params, self.x, self.y)

    @property
    def y_values(self) -> tuple[Any, ...]:
        return self.y.values if self.y is not None else (None,)

    @property
    def points(self) -> int:
        return len(self.x.values) * len(self.y_values) * len(self.directions)

    def tasks(self) -> list[RowTask]:
        return [RowTask(self, j, direction) for j in range(len(self.y_values))
                for direction in self.directions]

    def manifest(self) -> dict[str, Any]:
        return {'kind': self.kind, 'params': self.params.as_dict(),
                'x': {'name': self.x.name, 'values': list(self.x.values)},
                'y': (None if self.y is None
                      else {'name': self.y.name, 'values': list(self.y.values)}),
                'directions': list(self.directions), 'settle': self.settle, 'window': self.window,
                'columns': list(table.COLUMNS)}


@dataclass(frozen=True)
class RowTask:
    """One row: the y value at y_index, continued along x in one direction."""

    study: Study
    y_index: int
    direction: str

    @property
    def key(self) -> tuple[int, str]:
        return self.y_index, self.direction

    @property
    def name(self) -> str:
        return f'y{self.y_index:04d}-{self.direction}'

    @property
    def x_indices(self) -> list[int]:
        order = list(range(len(self.study.x.values)))
        return order if self.direction == 'up' else order[::-1]


@dataclass(frozen=True)
class RowResult:
    rows: list[dict[str, Any]]
    strobes: dict[str, np.ndarray]   # x_index (as text) -> the point's last strobe x


def compute_row(task: RowTask) -> RowResult:
    """The task a worker runs: the row's points, in table form (imports no rclpy)."""
    s = task.study
    y_value = s.y_values[task.y_index]
    base = s.params if s.y is None else s.params.replace(**{s.y.name: y_value})
    order = task.x_indices
    points = continue_row(base, s.x.name, [s.x.values[i] for i in order], s.settle, s.window,
                          _reporter(task.name))
    rows = [{'x_index': i, 'y_index': task.y_index, 'x': s.x.values[i], 'y': y_value,
             'direction': task.direction, **p.columns()} for i, p in zip(order, points)]
    return RowResult(rows, {str(i): p.strobe_x for i, p in zip(order, points)})


def _reporter(task_name: str, interval: float = 0.5) -> Callable[[int], None]:
    """Report a row's points done to the progress line, at most once per interval."""
    last = [time.monotonic()]

    def report(points: int) -> None:
        now = time.monotonic()
        if now - last[0] >= interval:
            last[0] = now
            report_progress(task_name, points)
    return report


@dataclass(frozen=True)
class Outcome:
    rows: list[dict[str, str]]       # the whole table, canonical order, as text
    computed: int                    # rows (tasks) computed by this run
    reused: int                      # rows found complete in the output directory


def run_study(study: Study, out: Path, scheduler: str | None = None, workers: int | None = None,
              log: Log = lambda _: None) -> Outcome:
    """Compute what out/points.csv lacks, appending each finished row; return the whole table."""
    out = Path(out)
    table.check_manifest(out, study.manifest())
    path = out / table.TABLE_NAME
    by_task: dict[tuple[int, str], list[dict[str, str]]] = defaultdict(list)
    for row in table.read_rows(path):
        by_task[int(row['y_index']), row['direction']].append(row)
    width = len(study.x.values)
    complete = {key: rows for key, rows in by_task.items()
                if len({r['x_index'] for r in rows}) == width}
    kept = [r for rows in complete.values() for r in rows]
    table.write_canonical(path, kept)          # drops torn lines and unfinished rows
    missing = [t for t in study.tasks() if t.key not in complete]
    label = study.kind
    if complete:
        log(f'{label}: {len(complete)} of {len(complete) + len(missing)} rows already in {path}; '
            f'computing {len(missing)}')
    progress = Progress(label, study.points, log, done=len(kept))
    (out / STROBE_DIR).mkdir(exist_ok=True)

    def store(task: RowTask, result: RowResult) -> None:
        strobes: dict[str, Any] = result.strobes
        np.savez(out / STROBE_DIR / f'{task.name}.npz', **strobes)
        table.append_rows(path, result.rows)    # the table is the record of what is done
        progress.add(len(result.rows), task.name)

    run_tasks(compute_row, missing, store, scheduler, workers, log, label, progress.running)
    rows = table.read_rows(path)
    table.write_canonical(path, rows)
    return Outcome(sorted(rows, key=table.sort_key), len(missing), len(complete))


def strobes_of(out: Path, y_index: int, direction: str) -> dict[int, np.ndarray]:
    """The stored last strobes of one row's points, by x_index (empty if not stored)."""
    path = Path(out) / STROBE_DIR / f'y{y_index:04d}-{direction}.npz'
    if not path.exists():
        return {}
    with np.load(path) as data:
        return {int(k): data[k] for k in data.files}


def operating_line(rows: list[dict[str, str]], study: Study) -> list[tuple[Any, float]]:
    """For each y: the largest x with periodic impacts below the first point beyond the onset
    of chaos (chaotic or quasi-periodic), on the upward row if there is one; NaN if none."""
    direction = 'up' if 'up' in study.directions else study.directions[0]
    line = []
    for j, y_value in enumerate(study.y_values):
        row = sorted((r for r in rows if int(r['y_index']) == j and r['direction'] == direction),
                     key=lambda r: int(r['x_index']))
        best = math.nan
        for r in row:
            code = int(r['regime_code'])
            if code in BEYOND_ONSET:
                break
            if code == REGIME_PERIODIC_IMPACTS:
                best = float(r['x'])
        line.append((y_value, best))
    return line


def write_operating_line(path: Path, study: Study, line: list[tuple[Any, float]]) -> Path:
    """The operating line as a CSV: y, then x (empty where no x gave periodic impacts)."""
    assert study.y is not None   # a map: two axes
    text = [f'{study.y.name},{study.x.name}'] + [
        f'{table.cell(y)},{"" if math.isnan(x) else table.cell(x)}' for y, x in line]
    Path(path).write_text('\n'.join(text) + '\n')
    return Path(path)


def numeric(rows: list[dict[str, str]], column: str) -> np.ndarray:
    return np.array([table.parse_float(r[column]) for r in rows])

