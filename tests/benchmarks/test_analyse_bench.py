"""The offline analysis benchmark's figures hang together and its last line reports them."""

from pathlib import Path
import re
import sys

import pytest

from analyse_bench import Run, main, report

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'replay'))
from bagmaker import write_rig_bag  # noqa: E402

pytestmark = pytest.mark.bench

LAST = re.compile(r'after_peak_rss_mb=([\d.]+) after_wall_s=([\d.]+) after_simulated_s=([\d.]+) '
                  r'after_throughput=([\d.]+) load_before=[\d.]+ load_after=[\d.]+')


def test_the_benchmark_measures_a_lapping_analyse_child(tmp_path, capsys):
    bag = write_rig_bag(tmp_path / 'bag', [(0.0, 1.0), (10.0, 1.0)])
    assert main([str(bag), '--plots']) == 0
    lines = capsys.readouterr().out.splitlines()
    match = LAST.fullmatch(lines[-1])
    assert match, lines[-1]
    rss, wall, simulated, throughput = map(float, match.groups())
    assert 50 < rss < 2000        # an interpreter with numpy, scipy and matplotlib loaded
    # the table spans the bag's two 1 s segments, and the rate is what the two figures make
    assert simulated == pytest.approx(2.0, abs=0.02)
    assert throughput == pytest.approx(simulated / wall, rel=0.01, abs=0.002)
    assert lines[0].startswith('after: exit 0, peak RSS')


def test_two_runs_are_compared_by_their_table_and_json():
    a = Run(900.0, 10.0, 20.0, 0, 'header\nrow 1', '{"x": 1}')
    b = Run(90.0, 8.0, 20.0, 0, 'header\nrow 1', '{"x": 1}')
    lines = report({'before': a, 'after': b}, load_before=1.0)
    assert 'tables the same: yes; JSON (table and every verdict) byte for byte the same: yes' \
        in lines
    assert 'before_peak_rss_mb=900.0' in lines[-1] and 'after_throughput=2.5' in lines[-1]
    assert 'same_table=1 same_json=1' in lines[-1]
    c = Run(90.0, 8.0, 20.0, 0, 'header\nrow 2', '{"x": 2}')
    assert 'same_table=0 same_json=0' in report({'before': a, 'after': c}, 1.0)[-1]
