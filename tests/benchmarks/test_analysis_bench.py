"""The analysis benchmark's figures hang together and its last line reports them."""

import math
import re

import pytest

from analysis_bench import report, run_benchmark
from lapping_sim.analysis.settings import REFRESH_PERIOD

pytestmark = pytest.mark.bench


def test_benchmark_figures_and_report():
    figures = run_benchmark(rounds=1)
    assert figures['regime'] == 'chaotic' and figures['window_strobes'] == 1100
    assert figures['window_s'] > 1.5
    assert figures['samples_per_window'] == round(figures['window_s'] * figures['sample_rate_hz'])
    for name in ('classify_ms', 'ingest_ms_per_simulated_s', 'rosenstein_5000_ms'):
        assert 0 < figures[name] < math.inf, name
    # the capacity is what the two costs make of one refresh period, whatever the machine
    cost_s = 1e-3 * (figures['classify_ms'] + figures['ingest_ms_per_simulated_s'] * REFRESH_PERIOD)
    assert figures['realtime_capacity'] == pytest.approx(REFRESH_PERIOD / cost_s, rel=1e-9)
    assert figures['keeps_up_at_10x'] == (figures['realtime_capacity'] >= 10.0)
    assert figures['rosenstein_5000_exponent'] == pytest.approx(math.log(2), rel=0.15)
    last = report(figures, load_before=0.5)[-1]
    match = re.fullmatch(r'classify_ms=([\d.]+) window_s=([\d.]+) realtime_capacity=([\d.]+) '
                         r'rosenstein_5000_ms=([\d.]+) load_before=0\.50 load_after=([\d.]+)', last)
    assert match, last
    assert float(match.group(1)) == round(figures['classify_ms'], 2)
    assert float(match.group(2)) == round(figures['window_s'], 4)
    assert float(match.group(4)) == round(figures['rosenstein_5000_ms'], 2)
