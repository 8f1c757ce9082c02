"""Bifurcation sweep: the rig at a ladder of amplitudes, each point classified from its data.

Each direction continues from the previous point's state (attractors coexist,
so the upward and downward branches may differ); the two directions run in
two processes. The verdict uses the same analysis as the analyser node, fed
the chunks the node would publish.
"""

from __future__ import annotations

import math
import multiprocessing
import queue
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..analysis.settings import AnalysisSettings
from ..analysis.stream import Analyser, chunks_from_rig
from ..core.params import DEFAULT_PUBLISH_SAMPLE_RATE, RigParameters
from ..core.rig import LappingRig

CHUNK_SECONDS = 0.01


@dataclass(frozen=True)
class SweepPoint:
    amplitude: float          # N m
    direction: str            # 'up' or 'down'
    strobe_x: np.ndarray      # the last strobes, for the bifurcation diagram
    tangent_lyapunov: float   # 1/s, from the kernel's tangent dynamics
    data_lyapunov: float      # 1/s, from the samples (Rosenstein)
    regime: int
    regime_name: str
    period: int
    contact_name: str


def parse_range(text: str) -> np.ndarray:
    """'start:stop:step' (inclusive of stop) in N m."""
    try:
        start, stop, step = (float(v) for v in text.split(':'))
    except ValueError:
        raise ValueError(f'amplitude range {text!r}: expected start:stop:step') from None
    if not (step > 0 and stop >= start >= 0 and math.isfinite(stop)):
        raise ValueError(f'amplitude range {text!r}: need 0 <= start <= stop and step > 0')
    return np.round(np.arange(start, stop + step / 2, step), 12)


def sweep_direction(params: RigParameters, amplitudes: list[float], direction: str,
                    settle: float, window: float, done: Any = None) -> list[SweepPoint]:
    """One direction, continuing from point to point; puts a token in done after each."""
    rig = LappingRig(params)
    decimation = rig.decimation_for(DEFAULT_PUBLISH_SAMPLE_RATE)
    chunk_steps = rig.steps_for(CHUNK_SECONDS)
    settings = AnalysisSettings(backlash=params.backlash, window_strobes=max(
        1100, math.ceil(window / rig.derived.strobe_period)))
    points, sequence = [], 0
    for amplitude in amplitudes:
        rig.amplitude = amplitude
        rig.advance(rig.steps_for(settle))
        analyser = Analyser(1 / params.mesh_frequency, settings)
        growth, steps, strobes = 0.0, 0, []
        for _ in range(max(1, round(window / CHUNK_SECONDS))):
            chunk = rig.advance(chunk_steps, decimation=decimation, lyapunov=True)
            sequence += 1
            analyser.add(*chunks_from_rig(chunk, sequence, decimation * rig.grid.step_seconds,
                                          rig.derived.strobe_period))
            growth += chunk.lyapunov_exponent * chunk.steps
            steps += chunk.steps
            strobes.append(chunk.strobe_x)
        verdict = analyser.classify()
        points.append(SweepPoint(amplitude, direction, np.concatenate(strobes)[-200:],
                                 growth / steps, verdict.lyapunov_exponent, verdict.regime,
                                 verdict.regime_name, verdict.period, verdict.contact_name))
        if done is not None:
            done.put(direction)
    return points


def sweep(params: RigParameters, amplitudes: np.ndarray, settle: float = 0.1, window: float = 1.7,
          progress: Callable[[int, int], None] | None = None) -> list[SweepPoint]:
    """Upward and downward sweeps, one process each, with progress per finished point."""
    up, down = list(amplitudes), list(amplitudes[::-1])
    with multiprocessing.Manager() as manager, ProcessPoolExecutor(max_workers=2) as pool:
        done = manager.Queue()
        futures = [pool.submit(sweep_direction, params, up, 'up', settle, window, done),
                   pool.submit(sweep_direction, params, down, 'down', settle, window, done)]
        finished, total = 0, len(up) + len(down)
        while finished < total and not all(f.done() for f in futures):
            try:
                done.get(timeout=0.5)
            except queue.Empty:
                continue
            finished += 1
            if progress:
                progress(finished, total)
        return [point for future in futures for point in future.result()]
