"""A short soak of the whole rig (python benchmarks/soak.py): after a warm-up no node grows
by 5 MB or more, and the bag and the analyser lose nothing."""

import json
import os
import subprocess
import sys
from pathlib import Path

from ros_run import domain_for

SOAK = Path(__file__).resolve().parents[2] / 'benchmarks' / 'soak.py'


def test_a_short_soak_holds_memory_and_loses_nothing(tmp_path):
    # 45 s of simulated time at real time: three amplitude cycles of 15 s, the first a warm-up
    result = subprocess.run(
        [sys.executable, str(SOAK), '--minutes', '0.75', '--step-seconds', '5',
         '--warmup', '15', '--sample-period', '1', '--output', str(tmp_path)],
        capture_output=True, text=True, timeout=400,
        env=dict(os.environ, ROS_DOMAIN_ID=str(domain_for('soak'))))
    assert result.returncode == 0, result.stdout + result.stderr
    last = dict(item.split('=') for item in result.stdout.strip().splitlines()[-1].split())
    assert set(last) == {'soak_lost', 'rss_growth_mb_max', 'rtf_median', 'analyser_dropped',
                         'verdicts_skipped', 'load_before', 'load_after'}
    report = json.loads((tmp_path / 'soak.json').read_text())
    assert last['soak_lost'] == '0' and last['analyser_dropped'] == '0', (report['bag'], report['analyser'])
    for topic, row in report['bag'].items():
        assert row['first'] == 1 and row['missing'] == 0 and row['messages'] >= 4000, topic
    for node, growth in report['growth_mb'].items():
        assert growth < 5.0, (node, growth, report['usage'][node]['rss_mb'])
    assert float(last['rss_growth_mb_max']) == max(report['growth_mb'].values()) or \
        abs(float(last['rss_growth_mb_max']) - max(report['growth_mb'].values())) < 0.01
    assert float(last['rtf_median']) > 0          # measured, not judged: see the README
