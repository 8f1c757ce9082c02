"""Map benchmark: points per second on 1 and 2 workers, against today's sweep point, in one run.

    python benchmarks/map_bench.py [--preset NAME | --params-file FILE] [--set KEY=VALUE]
                                   [--settle S] [--window S]

The reference is the sweep's point as it was before the quick evidence: settle,
then the analyser's algorithm on `window` seconds of samples at the node's publish
rate, in this process (one core). The map is timed on a LocalCluster of 1 and of
2 worker processes, both started and warmed first (numba's cache loaded) so that
start-up is not counted; the three are timed in turn, round after round. The last two
lines are machine-readable key=value pairs, with the 1-minute load average before and after.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Any

import numpy as np

from common import load_fields, machine_load
from lapping_sim.cli.sim import parameter_options, point_options, rig_from
from lapping_sim.core.params import RigParameters
from lapping_sim.core.rig import LappingRig
from lapping_sim.studies import table
from lapping_sim.studies.axes import Axis
from lapping_sim.studies.engine import Log, local_cluster
from lapping_sim.studies.map import Study, compute_row
from lapping_sim.studies.point import continue_row, evaluate

# Many short rows (32 tasks of 11 points), so that the last row on one worker while the
# other waits is a small part of the time two workers take.
BENCH_X = Axis('ultrasonic_amplitude', tuple(float(v) for v in np.linspace(0.0, 20.0, 11)), 'N m')
BENCH_Y = Axis('mean_torque', tuple(float(f'{v:.12g}') for v in np.linspace(2.0, 6.0, 32)), 'N m')
REFERENCE_AMPLITUDES = (0.0, 4.0, 8.0, 12.0, 16.0, 20.0)   # N m: every regime of the row
BENCH_ROUNDS = 3


# One short row, run in this process and on every worker before the timing: numba's cache
# loaded, first calls made. continue_row itself goes to the workers (by reference: they
# import lapping_sim, not this script).
WARM_ROW = ('ultrasonic_amplitude', [10.0], 0.01, 0.02)


def reference_seconds_per_point(params: RigParameters, settle: float, window: float) -> float:
    """Today's sweep point (full analysis only), continuing along T_a, in this process."""
    rig = LappingRig(params)
    start = time.perf_counter()
    for amplitude in REFERENCE_AMPLITUDES:
        rig.amplitude = amplitude
        evaluate(rig, settle, window, quick_windows=0)
    return (time.perf_counter() - start) / len(REFERENCE_AMPLITUDES)


def map_seconds(client: Any, study: Study) -> tuple[float, list[list[str]]]:
    """Wall time of the study's rows on a warm cluster, and the table they make."""
    start = time.perf_counter()
    results = client.gather(client.map(compute_row, study.tasks(), pure=False))
    elapsed = time.perf_counter() - start
    rows = sorted((r for result in results for r in result.rows), key=table.sort_key)
    return elapsed, [table.format_row(r) for r in rows]


def run(params: RigParameters, settle: float, window: float, log: Log,
        rounds: int = BENCH_ROUNDS) -> dict[str, Any]:
    """Best of `rounds` rounds, each timing the reference, 1 worker and 2 workers in turn, so
    that the load of a shared machine weighs on all three alike."""
    from distributed import Client
    study = Study(params, BENCH_X, BENCH_Y, ('up',), settle, window, kind='bench')
    log(f'bench: {rounds} rounds of: today\'s sweep point (settle {settle:g} s + {window:g} s '
        f'analysed) at {len(REFERENCE_AMPLITUDES)} amplitudes in this process, then a map of '
        f'{study.points} points ({len(BENCH_X.values)} T_a x {len(BENCH_Y.values)} T_m) on a '
        f'LocalCluster of 1 and of 2 workers...')
    continue_row(params, *WARM_ROW)
    best = {'reference': math.inf, 1: math.inf, 2: math.inf}
    tables = {}
    with local_cluster(1) as one, local_cluster(2) as two, Client(one) as c1, Client(two) as c2:
        for client in (c1, c2):
            client.run(continue_row, params, *WARM_ROW)
        for round_ in range(rounds):
            best['reference'] = min(best['reference'],
                                    reference_seconds_per_point(params, settle, window))
            for workers, client in ((1, c1), (2, c2)):
                elapsed, tables[workers] = map_seconds(client, study)
                best[workers] = min(best[workers], elapsed)
            log(f'bench: round {round_ + 1}: {1 / best["reference"]:.3g} sweep points/s, map '
                f'{study.points / best[1]:.3g} points/s on 1 worker, {study.points / best[2]:.3g} '
                f'on 2 (best so far)')
    evidence = [r[table.COLUMNS.index('evidence')] for r in tables[1]]
    quick = sum(not e.startswith('analyser') for e in evidence) / len(evidence)
    one_rate, two_rate = study.points / best[1], study.points / best[2]
    return {'sweep_points_per_second': 1 / best['reference'], 'map_points_per_second_1': one_rate,
            'map_points_per_second_2': two_rate, 'scaling': two_rate / one_rate,
            'speedup_per_core': one_rate * best['reference'], 'quick_fraction': quick,
            'identical': float(tables[1] == tables[2])}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='python benchmarks/map_bench.py', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parameter_options(parser)   # as lapping-sim map takes them
    point_options(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    before = machine_load()
    figures = run(rig_from(args).params, args.settle, args.window,
                  lambda line: print(line, file=sys.stderr, flush=True))
    print(f'sweep (full analysis) {figures["sweep_points_per_second"]:.3g} points/s per core; '
          f'map {figures["map_points_per_second_1"]:.3g} points/s on 1 worker '
          f'({figures["speedup_per_core"]:.2f}x per core, {100 * figures["quick_fraction"]:.0f}% '
          f'of points decided by the quick evidence), {figures["map_points_per_second_2"]:.3g} '
          f'on 2; tables identical: {bool(figures["identical"])}')
    print(' '.join(f'{k}={figures[k]:.4g}' for k in ('sweep_points_per_second', 'speedup_per_core',
                                                     'quick_fraction', 'identical')))
    print(' '.join(f'{k}={figures[k]:.4g}' for k in ('map_points_per_second_1',
                                                     'map_points_per_second_2', 'scaling'))
          + ' ' + load_fields(before))
    return 0


if __name__ == '__main__':
    sys.exit(main())
