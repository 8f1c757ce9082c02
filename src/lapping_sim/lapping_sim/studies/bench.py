"""Map benchmark: points per second on 1 and 2 workers, against today's sweep point, in one run.

The reference is the sweep's point as it was before the quick evidence: settle,
then the analyser's algorithm on `window` seconds of samples at the node's publish
rate, in this process (one core). The map is timed on a LocalCluster of 1 and of
2 worker processes, warmed first (numba's cache loaded) so start-up is not counted.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..core.params import RigParameters
from ..core.rig import LappingRig
from . import table
from .axes import Axis
from .engine import Log, local_cluster
from .map import Study, compute_row
from .point import continue_row, evaluate

BENCH_X = Axis('ultrasonic_amplitude', tuple(float(v) for v in np.linspace(0.0, 20.0, 21)), 'N m')
BENCH_Y = Axis('mean_torque', tuple(float(f'{v:.12g}') for v in np.linspace(2.0, 6.0, 16)), 'N m')
REFERENCE_AMPLITUDES = (0.0, 4.0, 8.0, 12.0, 16.0, 20.0)   # N m: every regime of the row


def _warm(params: RigParameters) -> None:
    continue_row(params, 'ultrasonic_amplitude', [10.0], 0.01, 0.02)


def reference_seconds_per_point(params: RigParameters, settle: float, window: float) -> float:
    """Today's sweep point (full analysis only), continuing along T_a, in this process."""
    _warm(params)
    rig = LappingRig(params)
    start = time.perf_counter()
    for amplitude in REFERENCE_AMPLITUDES:
        rig.amplitude = amplitude
        evaluate(rig, settle, window, quick_windows=0)
    return (time.perf_counter() - start) / len(REFERENCE_AMPLITUDES)


def map_points_per_second(study: Study, workers: int) -> tuple[float, list]:
    """Points per second of the study's rows on a warm LocalCluster of `workers` processes."""
    from distributed import Client
    with local_cluster(workers) as cluster, Client(cluster) as client:
        client.run(_warm, study.params)
        start = time.perf_counter()
        results = client.gather(client.map(compute_row, study.tasks(), pure=False))
        elapsed = time.perf_counter() - start
    rows = sorted((r for result in results for r in result.rows), key=table.sort_key)
    return study.points / elapsed, [table.format_row(r) for r in rows]


def run(params: RigParameters, settle: float, window: float, log: Log) -> dict[str, Any]:
    study = Study(params, BENCH_X, BENCH_Y, ('up',), settle, window, kind='bench')
    log(f'bench: reference, today\'s sweep point (settle {settle:g} s + {window:g} s analysed) '
        f'at {len(REFERENCE_AMPLITUDES)} amplitudes in this process...')
    reference = reference_seconds_per_point(params, settle, window)
    log(f'bench: {1 / reference:.3g} points/s; map of {study.points} points '
        f'({len(BENCH_X.values)} T_a x {len(BENCH_Y.values)} T_m) on 1 worker...')
    one, rows_1 = map_points_per_second(study, 1)
    log(f'bench: {one:.3g} points/s; on 2 workers...')
    two, rows_2 = map_points_per_second(study, 2)
    evidence = [r[table.COLUMNS.index('evidence')] for r in rows_1]
    quick = sum(not e.startswith('analyser') for e in evidence) / len(evidence)
    return {'sweep_points_per_second': 1 / reference, 'map_points_per_second_1': one,
            'map_points_per_second_2': two, 'scaling': two / one,
            'speedup_per_core': one * reference, 'quick_fraction': quick,
            'identical': float(rows_1 == rows_2)}
