"""A short soak of the whole rig (python benchmarks/soak.py): after a warm-up no node grows
by 5 MB or more, and the bag and the analyser lose nothing of the whole schedule."""

import json
import math
import os
from pathlib import Path
import subprocess
import sys

import pytest

from ros_run import domain_for

pytestmark = [pytest.mark.bench, pytest.mark.slow]
SOAK = Path(__file__).resolve().parents[2] / 'benchmarks' / 'soak.py'
SCHEDULE_S = 45.0   # s of simulated time: three amplitude cycles of 15 s, the first a warm-up


def test_a_short_soak_holds_memory_and_loses_nothing(tmp_path):
    result = subprocess.run(
        [sys.executable, str(SOAK), '--minutes', str(SCHEDULE_S / 60), '--step-seconds', '5',
         '--warmup', '15', '--sample-period', '1', '--output', str(tmp_path)],
        capture_output=True, text=True, timeout=400,
        env=dict(os.environ, ROS_DOMAIN_ID=str(domain_for('soak'))))
    assert result.returncode == 0, result.stdout + result.stderr
    last = dict(item.split('=') for item in result.stdout.strip().splitlines()[-1].split())
    assert set(last) == {'soak_lost', 'rss_growth_mb_max', 'rtf_median', 'analyser_dropped',
                         'verdicts_skipped', 'simulated_s', 'load_before', 'load_after'}
    report = json.loads((tmp_path / 'soak.json').read_text())
    assert last['soak_lost'] == '0' and last['analyser_dropped'] == '0', (report['bag'],
                                                                           report['analyser'])
    # the rig ran the whole schedule, and the bag holds every chunk of it from the first
    assert float(last['simulated_s']) >= SCHEDULE_S
    for topic, row in report['bag'].items():
        assert row['first'] == 1 and row['missing'] == 0 and row['out_of_order'] == 0, topic
        assert row['messages'] == row['last'], (topic, row)
    for node, growth in report['growth_mb'].items():
        assert growth < 5.0, (node, growth, report['usage'][node]['rss_mb'])
    assert float(last['rss_growth_mb_max']) == pytest.approx(max(report['growth_mb'].values()),
                                                             abs=0.01)
    # measured, not judged (see docs/benchmarks.md), but a factor: a slow machine lags behind real
    # time, nothing runs ahead of it
    assert 0 < float(last['rtf_median']) <= 1.05 and math.isfinite(float(last['rtf_median']))
