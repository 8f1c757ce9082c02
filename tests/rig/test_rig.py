"""The main job end to end: launch_scripts/rig in a short mode, then its bag read back."""

import math
import os
from pathlib import Path
import re
import signal
import subprocess

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import pytest

from lapping_sim.bag.replay import read_messages
from lapping_sim.cli.analyse import analyse_bag
from ros_run import domain_for, stop_process
from waiting import wait_until

pytestmark = pytest.mark.slow   # the whole rig, end to end

REPO = Path(__file__).resolve().parents[2]
DATA_TOPICS = ('/lapping/force', '/lapping/deflection', '/lapping/poincare')
REGIME_TOPIC = '/lapping/regime'
STEP_DURATION = 2.5   # s of simulated time per amplitude


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    output = tmp_path_factory.mktemp('rig')
    result = subprocess.run([str(REPO / 'launch_scripts' / 'rig'),
                             '--step-duration', str(STEP_DURATION),
                             '--real-time-factor', '2', '--output', str(output)],
                            capture_output=True, text=True, timeout=600,
                            env=dict(os.environ, ROS_DOMAIN_ID=str(domain_for('rig'))))
    return result, output


def test_the_rig_finds_the_three_regimes_in_order(run):
    result, _ = run
    assert result.returncode == 0, result.stdout + result.stderr
    live = re.findall(r'^  t = .* N m  (.+?)\s+period', result.stdout, re.MULTILINE)
    settled = [r for r in live if r not in ('transient', 'insufficient data')]
    order = [r for i, r in enumerate(settled) if i == 0 or r != settled[i - 1]]
    assert order == ['no separation', 'periodic impacts', 'chaotic']
    # the simulator waited for the analyser and the recorder: the first verdict covers the
    # first 0.5 s of the first step
    first = re.search(r'^  t =\s+([0-9.]+) s  T_a =\s+([0-9.]+) N m', result.stdout, re.MULTILINE)
    assert (float(first.group(1)), float(first.group(2))) == (0.5, 0.0), result.stdout
    assert 'offline analysis of the bag' in result.stdout


def test_no_process_is_left_behind(run):
    _, output = run
    pids = [int(line.split()[1])
            for line in (output / 'logs' / 'pids.txt').read_text().splitlines()]
    assert len(pids) == 4
    for pid in pids:
        stat = Path(f'/proc/{pid}/stat')
        assert not stat.exists() or 'Z' in stat.read_text().split()[2]


def test_nothing_is_lost_and_every_message_decodes_with_mcap(run):
    result, output = run
    sequences = {topic: [] for topic in DATA_TOPICS}
    counts, covered = {}, 0.0   # s of simulated time up to the end of the last force chunk
    for mcap_file in sorted((output / 'bag').glob('*.mcap')):
        with open(mcap_file, 'rb') as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for _, channel, _, message in reader.iter_decoded_messages():
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
                if channel.topic in sequences:
                    sequences[channel.topic].append(message.sequence)
                if channel.topic == '/lapping/force':
                    stamp = message.header.stamp
                    covered = max(covered, stamp.sec + 1e-9 * stamp.nanosec
                                  + len(message.force) * message.sample_period)
    schedule_end = 3 * STEP_DURATION - 1e-9   # the three amplitudes of the default scenario
    for topic, seen in sequences.items():
        assert seen == list(range(1, len(seen) + 1)), topic    # from the first chunk, no gap
    assert schedule_end <= covered, f'the bag ends at {covered} s of the 7.5 s schedule'
    # the rig paused the simulator and waited: the bag ends at its last chunk
    last = int(re.search(r'^simulator paused at .* \(chunk (\d+)\)', result.stdout,
                         re.MULTILINE)[1])
    assert len(sequences['/lapping/force']) == len(sequences['/lapping/deflection']) == last
    assert {'/clock', '/diagnostics', REGIME_TOPIC, '/lapping/ultrasonic_amplitude'} <= set(counts)


def test_online_and_offline_verdicts_are_the_same(run):
    _, output = run
    live = {(m.header.stamp.sec, m.header.stamp.nanosec): m
            for _, _, m in read_messages(output / 'bag', {REGIME_TOPIC})}
    offline = []
    analyse_bag(str(output / 'bag'), 'paper-regimes', 0.5, on_verdict=offline.append)
    matched = 0
    for verdict in offline:
        stamp = divmod(round(verdict.end_time * 1e9), 10 ** 9)
        if stamp not in live:
            continue
        matched += 1
        m = live[stamp]
        assert (m.regime, m.period, m.contact_type) == (verdict.regime, verdict.period,
                                                        verdict.contact_type)
        for name in ('zero_one_k', 'lyapunov_exponent', 'confidence', 'peak_force'):
            a, b = getattr(m, name), getattr(verdict, name)
            assert (math.isnan(a) and math.isnan(b)) or a == b, name
    # the rig waits for the analyser's last window before stopping; a verdict that could not
    # keep up is skipped and counted, and the last report in the bag has the count
    reports = [{kv.key: kv.value for kv in s.values}
               for _, _, m in read_messages(output / 'bag', {'/diagnostics'})
               for s in m.status if s.name == 'analyser: classification']
    skipped = int(reports[-1]['verdicts_skipped'])
    assert matched + skipped == len(offline), (matched, skipped, len(offline))


def test_an_interrupted_rig_stops_every_process(tmp_path):
    rig = subprocess.Popen([str(REPO / 'launch_scripts' / 'rig'), '--output', str(tmp_path)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           env=dict(os.environ, ROS_DOMAIN_ID=str(domain_for('rig_interrupted'))))
    pids_file = tmp_path / 'logs' / 'pids.txt'
    try:
        wait_until(lambda: rig.poll() is not None or (
            pids_file.exists() and len(pids_file.read_text().splitlines()) == 4),
            'the rig listing its four processes', timeout=120)
        assert rig.poll() is None, rig.communicate()
    finally:
        stop_process(rig, signal.SIGTERM)
    _, err = rig.communicate()
    assert rig.returncode == 130 and 'interrupted' in err
    for line in pids_file.read_text().splitlines():
        pid = int(line.split()[1])
        assert not Path(f'/proc/{pid}').exists(), line


def test_the_rig_with_its_controller_settles_where_the_core_predicts(tmp_path):
    from lapping_sim.control.offline import report, run_offline
    result = subprocess.run([str(REPO / 'launch_scripts' / 'rig'), '--controller',
                             '--output', str(tmp_path)], capture_output=True, text=True,
                            timeout=600,
                            env=dict(os.environ, ROS_DOMAIN_ID=str(domain_for('rig'))))
    assert result.returncode == 0, result.stdout + result.stderr
    settled = [line for line in result.stdout.splitlines() if 'settled amplitude=' in line]
    assert settled == [report(run_offline()).line]      # lockstep: the same on every run
    amplitude = float(re.search(r'amplitude=([0-9.]+)', settled[0]).group(1))
    assert 11.0 <= amplitude <= 11.5                     # periodic impacts, just below chaos
