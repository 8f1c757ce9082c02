"""The analysis benchmark runs and reports its figures, last line machine-readable."""

import re

from analysis_bench import report, run_benchmark


def test_benchmark_figures_and_report():
    figures = run_benchmark(rounds=1)
    assert figures['regime'] == 'chaotic' and figures['window_strobes'] == 1100
    assert figures['classify_ms'] > 0 and figures['window_s'] > 1.5
    assert figures['realtime_capacity'] > 0
    last = report(figures, load_before=0.5)[-1]
    match = re.fullmatch(r'classify_ms=([\d.]+) window_s=([\d.]+) realtime_capacity=([\d.]+) '
                         r'load_before=0\.50 load_after=([\d.]+)', last)
    assert match and float(match.group(2)) == round(figures['window_s'], 4)
