"""Cost of the analysis against the simulated time it covers:
`python benchmarks/analysis_bench.py [--rounds N]`.

One default window (AnalysisSettings().window_strobes strobes of paper-regimes at
T_a = 16.5 N m, chaotic, so every stage runs: contact, period search, 0-1 test,
Rosenstein, Welch) is simulated once, then fed chunk by chunk into an Analyser
(ingest cost) and classified repeatedly (classify cost). realtime_capacity is
simulated seconds analysed per wall second on one core when every window is
classified once: the analyser keeps up with a rig running at R x real time if
realtime_capacity >= R. Beside it, Rosenstein's estimate alone on ROSENSTEIN_POINTS points
of the logistic map at r = 4 (chaotic). The last line is machine-readable key=value pairs,
the 1-minute load average before and after the run among them.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from typing import Any

import numpy as np

from common import load_fields, machine_load
from lapping_sim.analysis.lyapunov import rosenstein
from lapping_sim.analysis.settings import DEFAULT_SETTINGS, REFRESH_PERIOD, AnalysisSettings
from lapping_sim.analysis.stream import Analyser, chunks_from_rig
from lapping_sim.core.params import DEFAULT_PUBLISH_SAMPLE_RATE
from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig

SAMPLE_RATE = DEFAULT_PUBLISH_SAMPLE_RATE   # Hz, what the simulator node publishes by default
CHUNK_SECONDS = 0.01   # s simulated per chunk (node: chunk_period 0.01 s x real_time_factor 1)
AMPLITUDE = 16.5            # N m, chaotic on paper-regimes: the most expensive verdict
TRANSIENT_SECONDS = 0.2     # s simulated before the window
ROSENSTEIN_POINTS = 5000


def logistic_series(points: int, x: float = 0.3, transient: int = 1000) -> np.ndarray:
    """points iterates of x -> 4 x (1 - x) after transient ones."""
    out = np.empty(transient + points)
    for i in range(len(out)):
        x = out[i] = 4.0 * x * (1.0 - x)
    return out[transient:]


def run_benchmark(sample_rate: float = SAMPLE_RATE, amplitude: float = AMPLITUDE,
                  rounds: int = 7, settings: AnalysisSettings = DEFAULT_SETTINGS,
                  preset: str = 'paper-regimes') -> dict[str, Any]:
    """Figures of one run; times are medians over rounds (wall clock, one core)."""
    rig = LappingRig(load_preset(preset))
    rig.amplitude = amplitude
    decimation = rig.decimation_for(sample_rate)
    sample_period = decimation * rig.grid.step_seconds
    strobe_period = rig.derived.strobe_period
    rig.advance(rig.steps_for(TRANSIENT_SECONDS), decimation=decimation)
    window_seconds = (settings.window_strobes + settings.settle_strobes + 2) * strobe_period
    chunks = []
    for sequence in range(1, math.ceil(window_seconds / CHUNK_SECONDS) + 1):
        chunk = rig.advance(rig.steps_for(CHUNK_SECONDS), decimation=decimation)
        chunks.append(chunks_from_rig(chunk, sequence, sample_period, strobe_period))
    simulated = len(chunks) * rig.steps_for(CHUNK_SECONDS) * rig.grid.step_seconds

    mesh_period = 1.0 / rig.params.mesh_frequency
    Analyser(mesh_period, settings).classify()          # imports and first-call costs
    ingest, classify, verdict = [], [], None
    for _ in range(max(1, rounds)):
        analyser = Analyser(mesh_period, settings)
        start = time.perf_counter()
        for samples, strobes in chunks:
            analyser.add_samples(samples)
            analyser.add_strobes(strobes)
        ingest.append(time.perf_counter() - start)
        start = time.perf_counter()
        verdict = analyser.classify()
        classify.append(time.perf_counter() - start)
    assert verdict is not None
    series, exponent_times = logistic_series(ROSENSTEIN_POINTS), []
    for _ in range(max(1, rounds)):
        start = time.perf_counter()
        exponent = rosenstein(series, max_points=ROSENSTEIN_POINTS).exponent_per_sample
        exponent_times.append(time.perf_counter() - start)
    classify_s = statistics.median(classify)
    ingest_per_sim_s = statistics.median(ingest) / simulated
    window = verdict.window_length
    # the analyser node classifies its window once every REFRESH_PERIOD of simulated time
    capacity = REFRESH_PERIOD / (classify_s + ingest_per_sim_s * REFRESH_PERIOD)
    return {
        'classify_ms': classify_s * 1e3,
        'window_s': window,
        'window_strobes': verdict.strobes,
        'samples_per_window': round(window / sample_period),
        'sample_rate_hz': 1.0 / sample_period,
        'ingest_ms_per_simulated_s': ingest_per_sim_s * 1e3,
        'realtime_capacity': capacity,
        'keeps_up_at_10x': capacity >= 10.0,
        # shortest simulated time between verdicts that still keeps up at 10x real time
        'min_refresh_period_at_10x_s': (10.0 * classify_s / (1.0 - 10.0 * ingest_per_sim_s)
                                        if 10.0 * ingest_per_sim_s < 1.0 else math.inf),
        'regime': verdict.regime_name,
        'amplitude_n_m': amplitude,
        'rosenstein_5000_ms': statistics.median(exponent_times) * 1e3,
        'rosenstein_5000_exponent': exponent,   # ln 2 = 0.693 per iterate
    }


def report(figures: dict[str, Any], load_before: float) -> list[str]:
    """Human-readable lines; the last one is machine-readable key=value pairs."""
    return [
        f'window: {figures["window_s"]:.3f} s simulated, {figures["window_strobes"]} strobes, '
        f'{figures["samples_per_window"]} samples at {figures["sample_rate_hz"]:.0f} Hz, '
        f'T_a = {figures["amplitude_n_m"]:g} N m ({figures["regime"]})',
        f'classify: {figures["classify_ms"]:.1f} ms per window; ingest: '
        f'{figures["ingest_ms_per_simulated_s"]:.2f} ms per simulated second',
        f'capacity: {figures["realtime_capacity"]:.1f} x real time on one core, classifying every '
        f'{REFRESH_PERIOD:g} s simulated '
        f'({"keeps" if figures["keeps_up_at_10x"] else "does not keep"} up at 10x; at 10x, '
        f'verdicts no more often than every {figures["min_refresh_period_at_10x_s"]:.3f} s '
        f'simulated)',
        f'Rosenstein on {ROSENSTEIN_POINTS} points: {figures["rosenstein_5000_ms"]:.1f} ms '
        f'(exponent {figures["rosenstein_5000_exponent"]:.3f} per iterate, ln 2 = 0.693)',
        f'classify_ms={figures["classify_ms"]:.2f} window_s={figures["window_s"]:.4f} '
        f'realtime_capacity={figures["realtime_capacity"]:.2f} '
        f'rosenstein_5000_ms={figures["rosenstein_5000_ms"]:.2f} {load_fields(load_before)}',
    ]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--rounds', type=int, default=7, help='rounds whose median is taken')
    args = parser.parse_args(argv)
    before = machine_load()
    for line in report(run_benchmark(rounds=args.rounds), before):
        print(line)


if __name__ == '__main__':
    main()
