"""Bifurcation sweep: the rig at a ladder of amplitudes, up and down, each point classified.

A sweep is a study with T_a as its x axis and no y axis (lapping_sim.studies.map):
the same point computation, on the same engine, with the same table on disk.
Each direction continues from the previous point's state (attractors coexist,
so the upward and downward branches may differ) and is one task.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path

import numpy as np

from lapping_sim.core.params import RigParameters, parameter_info
from lapping_sim.studies.axes import MAX_AXIS_VALUES, Axis
from lapping_sim.studies.map import Study, numeric, strobes_of

AMPLITUDE = 'ultrasonic_amplitude'


@dataclass(frozen=True)
class SweepPoint:
    amplitude: float          # N m
    direction: str            # 'up' or 'down'
    strobe_x: np.ndarray      # the last strobes, for the bifurcation diagram
    tangent_lyapunov: float   # 1/s, from the kernel's tangent dynamics
    # 1/s, from the samples (Rosenstein); NaN if the quick evidence decided
    data_lyapunov: float
    regime: int
    regime_name: str
    period: int
    contact_name: str
    evidence: str


def parse_range(text: str) -> np.ndarray:
    """'start:stop:step' (inclusive of stop) in N m, upward, at most MAX_AXIS_VALUES values
    (the sweep goes up and down that ladder itself)."""
    try:
        start, stop, step = (float(v) for v in text.split(':'))
    except ValueError:
        raise ValueError(f'amplitude range {text!r}: expected start:stop:step') from None
    if not (step > 0 and stop >= start >= 0 and math.isfinite(stop)):
        raise ValueError(f'amplitude range {text!r}: need 0 <= start <= stop and step > 0')
    count = math.floor((stop - start) / step + 0.5) + 1
    if count > MAX_AXIS_VALUES:
        raise ValueError(f'amplitude range {text!r}: {count} amplitudes, at most '
                         f'{MAX_AXIS_VALUES}')
    return np.round(np.arange(start, stop + step / 2, step), 12)


def sweep_study(params: RigParameters, amplitudes: np.ndarray, settle: float = 0.1,
                window: float = 1.7) -> Study:
    unit = {p.name: p.unit for p in parameter_info()}[AMPLITUDE]
    return Study(params, Axis(AMPLITUDE, tuple(float(a) for a in amplitudes), unit), None,
                 ('up', 'down'), settle, window, kind='sweep')


def sweep_points(rows: list[dict[str, str]], out: Path) -> list[SweepPoint]:
    """The table's rows as SweepPoints, with the strobes stored beside it."""
    strobes = {d: strobes_of(out, 0, d) for d in ('up', 'down')}
    tangent, data = numeric(rows, 'tangent_lyapunov'), numeric(rows, 'data_lyapunov')
    return [SweepPoint(float(r['x']), r['direction'],
                       strobes[r['direction']].get(int(r['x_index']), np.zeros(0)),
                       float(tangent[i]), float(data[i]), int(r['regime_code']), r['regime'],
                       int(r['period']), r['contact'], r['evidence'])
            for i, r in enumerate(rows)]
