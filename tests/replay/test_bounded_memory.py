"""lapping-analyse streams a bag: its memory does not grow with the bag's length.

Two bags written by rosbags' own writer from core runs, the same but for the length of the
chaotic segment (4 s and 40 s of simulated time at the default 100 kHz, 86 MB more samples),
each analysed into the table and every verdict as JSON: the peak resident memory of the two
children (the kernel's ru_maxrss, from wait4) and what each says it held; the long one
again with the figures.
Keeping the samples of every chunk for the plots, as the analysis once did, took 3.5 MB per
simulated second: about 125 MB more on the long bag.
"""

import json
import os
from pathlib import Path
import re
import subprocess
from typing import NamedTuple

import pytest

from bagmaker import write_rig_bag
from lapping_sim.cli.analyse import PLOT_SAMPLES, PLOT_STROBES
from ros_run import find_executable

pytestmark = pytest.mark.slow   # rig runs recorded, then analysed

SHORT_S, LONG_S = 4.0, 40.0
# MB the long bag's analysis may hold beyond the short one's: allocator slack, the bag's
# chunk index, verdicts that pass through (about 3 % of what keeping the data would take)
GROWTH_ALLOWED_MB = 25.0
HELD = re.compile(r'held at most (\d+) samples in the analysis window and (\d+) values for a '
                  r"segment's figure")


class Analysis(NamedTuple):
    code: int
    stdout: str
    stderr: str
    peak_rss_mb: float
    out: Path       # table.json and plots/


def run_analysis(bag, out, *options):
    """lapping-analyse on bag, its table and every verdict as JSON written to out."""
    out.mkdir()
    with open(out / 'stdout', 'w') as stdout, open(out / 'stderr', 'w') as stderr:
        child = subprocess.Popen([find_executable('lapping_sim', 'lapping-analyse'), str(bag),
                                  '--json', str(out / 'table.json'), *options],
                                 stdout=stdout, stderr=stderr)
        _, status, usage = os.wait4(child.pid, 0)
    child.returncode = os.waitstatus_to_exitcode(status)
    return Analysis(child.returncode, (out / 'stdout').read_text(),
                    (out / 'stderr').read_text(), usage.ru_maxrss / 1024, out)


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp('bags')
    return {seconds: write_rig_bag(root / f'bag_{seconds:g}', [(0.0, 1.0), (16.5, seconds)])
            for seconds in (SHORT_S, LONG_S)}


@pytest.fixture(scope='module')
def analyses(bags, tmp_path_factory):
    """The table and the JSON only: what once kept every chunk's samples even so."""
    root = tmp_path_factory.mktemp('tables')
    return {seconds: run_analysis(bag, root / f'{seconds:g}') for seconds, bag in bags.items()}


@pytest.fixture(scope='module')
def with_plots(bags, tmp_path_factory):
    """The long bag with the figures too, a progress line at every percent."""
    return run_analysis(bags[LONG_S], tmp_path_factory.mktemp('plots') / 'out', '--plots',
                        str(tmp_path_factory.getbasetemp() / 'plots_png'),
                        '--progress-interval', '0')


def held(analysis):
    """(samples in the analysis window, values for a segment's figure) at most, as the
    analysis reports them."""
    match = HELD.search(analysis.stderr)
    assert match, analysis.stderr[-500:]
    return int(match.group(1)), int(match.group(2))


def test_the_long_bag_is_analysed_in_the_memory_of_the_short_one(analyses):
    for analysis in analyses.values():
        assert analysis.code == 0, analysis.stderr
        assert 'chaotic' in analysis.stdout and 'no separation' in analysis.stdout
    short, long = (analyses[s].peak_rss_mb for s in (SHORT_S, LONG_S))
    assert long - short < GROWTH_ALLOWED_MB, f'peak RSS {short:.1f} MB short, {long:.1f} MB long'


def test_what_the_analysis_holds_does_not_grow_with_the_bag(analyses, with_plots):
    # both bags' chaotic segments outlast the analysis window: it is full in both
    assert held(analyses[SHORT_S]) == held(analyses[LONG_S]) == (held(with_plots)[0], 0)
    assert held(with_plots)[0] > 0
    # the long segment outlasts the figure's samples and strobes too: it holds their bound
    assert held(with_plots)[1] == 3 * PLOT_SAMPLES + 2 * PLOT_STROBES


def test_the_long_bag_reports_its_progress(with_plots):
    stderr = with_plots.stderr
    lines = re.findall(r'lapping-analyse: (\d+) % of the bag read, ([\d.]+) simulated s', stderr)
    percents = [int(p) for p, _ in lines]
    simulated = [float(s) for _, s in lines]
    # with --progress-interval 0, one line at each whole percent of the bag's log time
    assert percents == sorted(set(percents)) and len(percents) >= 90 and percents[-1] <= 100
    assert simulated == sorted(simulated) and simulated[-1] > 0.9 * (1.0 + LONG_S)
    assert re.search(r'read ([\d.]+) simulated s in', stderr.splitlines()[-1])


def test_every_verdict_is_in_the_json_and_every_segment_has_a_figure(analyses, with_plots):
    assert with_plots.code == 0, with_plots.stderr
    for seconds, analysis in [*analyses.items(), (LONG_S, with_plots)]:
        document = json.loads((analysis.out / 'table.json').read_text())
        counted = int(re.search(r'(\d+) verdicts;', analysis.stderr).group(1))
        # a verdict every 0.5 s of simulated time, each written out
        assert len(document['verdicts']) == counted >= 2 * (1.0 + seconds) - 2
        assert [s['amplitude'] for s in document['segments']] == [0.0, 16.5]
    plots = Path(with_plots.stdout.split('plot: ')[1]).parent
    assert sorted(p.name for p in plots.glob('*.png')) == [
        'regime_timeline.png', 'segment_00_Ta_0.png', 'segment_01_Ta_16.5.png']
