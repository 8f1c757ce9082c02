"""The recorder node live: publisher and recorder in separate processes over real DDS
(loopback), the recorder started as `ros2 run lapping_sim recorder` starts it; the bags
are read back with rosbags and the mcap library."""

import glob
import json
import os
import re
import signal
import subprocess
import time

from mcap.reader import make_reader
import pytest
import yaml

from bag_harness import (
    DATA_TOPICS,
    FrozenMainThread,
    RecorderReports,
    published_counts,
    published_report,
    read_mcap,
    read_rosbags,
    reliable_counts,
    sequences,
    sequences_on_disk,
    start_publisher,
    start_recorder,
)
from lapping_sim.bag.reader import read_summary
from lapping_sim.bag.schema import ament_prefixes
from ros_run import find_executable
from waiting import wait_until

ALL = 'force,deflection,poincare,clock,regime,amplitude'


def load_yaml(bag_dir):
    with open(os.path.join(bag_dir, 'metadata.yaml')) as f:
        return yaml.safe_load(f)['rosbag2_bagfile_information']


def installed_type_hash(type_name):
    """The RIHS01 hash rosidl wrote to share/<pkg>/msg/<Type>.json at build time."""
    package, _, name = type_name.split('/')
    for prefix in ament_prefixes():
        path = os.path.join(prefix, 'share', package, 'msg', name + '.json')
        if os.path.exists(path):
            with open(path) as f:
                hashes = json.load(f)['type_hashes']
            return next(h['hash_string'] for h in hashes if h['type_name'] == type_name)
    raise LookupError(type_name)


@pytest.fixture
def reports():
    probe = RecorderReports()
    yield probe
    probe.close()


def record(tmp_path, reports, publisher_args, *params, stop=signal.SIGINT, name='bag'):
    """Run a recorder around one publisher run, stopped once it has taken every message whose
    delivery is promised; returns (bag dir, recorder, published)."""
    bag_dir = str(tmp_path / name)
    recorder = start_recorder(tmp_path, bag_dir, *params)
    publisher = start_publisher(tmp_path, *publisher_args, '--gate')
    try:
        assert publisher.wait(120) == 0, publisher.stderr()
        published = published_counts(publisher)
        reports.wait_received(reliable_counts(published))
        assert recorder.alive(), recorder.stderr()
        rc = recorder.stop(stop)
    finally:
        publisher.close()
        recorder.close()
    assert rc == 0, recorder.stderr()
    return bag_dir, recorder, published


def test_live_recording_loses_nothing_and_opens_in_both_readers(tmp_path, reports):
    bag_dir, recorder, published = record(tmp_path, reports, ['--rate', '100', '--count', '300',
                                                              '--topics', ALL])
    assert 'Traceback' not in recorder.stderr()
    out = recorder.stdout()
    for topic in DATA_TOPICS:   # a stale prefix may come first: the stop comes when it does
        assert re.search(rf'^recorder: {topic}: (stale: .*; )?received 300, missed 0 '
                         r'\(sequence 1\.\.300\)$', out, re.MULTILINE), out

    by_topic, connections = read_rosbags(bag_dir)
    for topic in DATA_TOPICS:
        assert sequences(by_topic[topic]) == list(range(1, published[topic] + 1))
    assert len(by_topic['/lapping/ultrasonic_amplitude']) == 300
    assert len(by_topic['/lapping/regime']) == 1   # latched before the recorder subscribed
    # best effort: nothing promised, but what came is the publisher's, in its order
    clock = [m.clock.sec * 10**9 + m.clock.nanosec for _, m in by_topic['/clock']]
    assert 0 < len(clock) <= 300 and clock == sorted(clock)
    times = [t for t, _ in by_topic['/lapping/force']]
    assert times == sorted(times)

    info = load_yaml(bag_dir)
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['bag_0.mcap']
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert set(topics) == set(DATA_TOPICS) | {'/clock', '/diagnostics', '/lapping/regime',
                                               '/lapping/ultrasonic_amplitude'}
    for name, t in topics.items():
        md = t['topic_metadata']
        assert md['serialization_format'] == 'cdr'
        assert md['type_description_hash'].startswith('RIHS01_')
        assert md['type_description_hash'] == installed_type_hash(md['type'])
        assert md['offered_qos_profiles'], name
        assert t['message_count'] == len(by_topic.get(name, []))
    assert topics['/lapping/force']['topic_metadata']['type'] == 'lapping_msgs/msg/LappingForce'
    assert topics['/lapping/force']['topic_metadata']['offered_qos_profiles'][0]['reliability'] \
        == 'reliable'
    assert topics['/clock']['topic_metadata']['offered_qos_profiles'][0]['reliability'] \
        == 'best_effort'
    assert topics['/lapping/regime']['topic_metadata']['offered_qos_profiles'][0]['durability'] \
        == 'transient_local'
    assert connections['/lapping/force'].digest == installed_type_hash(
        'lapping_msgs/msg/LappingForce')

    path = os.path.join(bag_dir, 'bag_0.mcap')
    decoded, summary, header = read_mcap(path)
    assert header.profile == 'ros2'
    for topic in DATA_TOPICS:
        assert sequences(decoded[topic]) == list(range(1, 301))
    # publish time: the publisher's source timestamp, after the header's stamp (the message
    # was made, then published) and before the log time (then taken)
    with open(path, 'rb') as f:
        written = [m for _, _, m in make_reader(f).iter_messages(topics=['/lapping/force'])]
    for message, (_, m) in zip(written, decoded['/lapping/force']):
        stamp = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
        assert stamp <= message.publish_time <= message.log_time
    assert any(m.publish_time < m.log_time for m in written)

    # /diagnostics carries the recorder's own report, about once a second
    reports = [m for _, m in decoded['/diagnostics']
               if any(s.name == 'recorder: /lapping/force' for s in m.status)]
    assert len(reports) >= 2
    values = {kv.key: kv.value for s in reports[-1].status if s.name == 'recorder: /lapping/force'
              for kv in s.values}
    assert values['missed'] == '0' and int(values['received']) > 0


def test_sigterm_finishes_the_bag_cleanly(tmp_path, reports):
    bag_dir, recorder, published = record(
        tmp_path, reports, ['--rate', '50', '--count', '100', '--topics', 'force,deflection'],
        stop=signal.SIGTERM)
    assert read_summary(os.path.join(bag_dir, 'bag_0.mcap')) is not None
    by_topic, _ = read_rosbags(bag_dir)
    assert sequences(by_topic['/lapping/force']) == list(range(1, 101))
    assert load_yaml(bag_dir)['message_count'] == sum(len(v) for v in by_topic.values())


def test_sigkill_then_recover_keeps_everything_written_before_the_kill(tmp_path):
    """How much a SIGKILL costs (up to flush_period of data): benchmarks/bag_bench.py."""
    bag_dir = str(tmp_path / 'killed')
    path = os.path.join(bag_dir, 'killed_0.mcap')
    recorder = start_recorder(tmp_path, bag_dir)
    publisher = start_publisher(tmp_path, '--rate', '100', '--forever',
                                '--topics', 'force,deflection,poincare')
    try:
        # killed with several flushed chunks in the file and more on their way
        wait_until(lambda: len(sequences_on_disk(path)) >= 200,
                   'the recorder writing 200 force messages to disk', 120)
        written = sequences_on_disk(path)
        recorder.send(signal.SIGKILL)
        recorder.wait(10)
    finally:
        publisher.stop()
        recorder.close()
    assert read_summary(path) is None   # no summary, no footer: killed mid-file
    out = subprocess.run([find_executable('lapping_sim', 'lapping-bag'), 'recover', bag_dir],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert 'killed_0.mcap: rewritten with' in out.stdout

    by_topic, _ = read_rosbags(bag_dir)
    decoded, summary, _ = read_mcap(path)
    for topic in DATA_TOPICS:
        got = sequences(by_topic[topic])
        assert got == list(range(1, len(got) + 1)), topic   # every message up to the cut
        assert sequences(decoded[topic]) == got
    assert sequences(by_topic['/lapping/force'])[:len(written)] == written
    assert load_yaml(bag_dir)['message_count'] == summary.statistics.message_count


def test_split_by_size_while_recording(tmp_path, reports):
    bag_dir, recorder, published = record(
        tmp_path, reports,
        ['--rate', '100', '--count', '300', '--topics', 'force,deflection,poincare'],
        'max_bag_size:=150000', 'flush_period:=0.25')
    info = load_yaml(bag_dir)
    files = info['relative_file_paths']
    assert len(files) >= 2 and files == [f'bag_{i}.mcap' for i in range(len(files))]
    force = []
    for entry in info['files']:
        decoded, summary, _ = read_mcap(os.path.join(bag_dir, entry['path']))
        assert entry['message_count'] == summary.statistics.message_count
        assert entry['duration']['nanoseconds'] == (summary.statistics.message_end_time
                                                    - summary.statistics.message_start_time)
        force += sequences(decoded.get('/lapping/force', []))
    assert force == list(range(1, 301))
    assert sequences(read_rosbags(bag_dir)[0]['/lapping/force']) == force


def run_recorder_expecting_error(tmp_path, output, *params, name='recorder', code=1):
    recorder = start_recorder(tmp_path, output, *params, name=name)
    try:
        rc = recorder.wait(60)
    finally:
        recorder.close()
    err = recorder.stderr()
    assert rc == code, err
    assert 'Traceback' not in err
    return err


def test_unwritable_or_existing_output_is_a_clear_error(tmp_path):
    (tmp_path / 'afile').write_text('not a directory')
    err = run_recorder_expecting_error(tmp_path, str(tmp_path / 'afile' / 'bag'))
    assert 'recorder: error: cannot create bag directory' in err
    (tmp_path / 'taken').mkdir()
    err = run_recorder_expecting_error(tmp_path, str(tmp_path / 'taken'), name='taken')
    assert 'already exists' in err
    err = run_recorder_expecting_error(tmp_path, str(tmp_path / 'new'), 'compression:=bz2',
                                       name='badparam', code=2)    # as every node
    assert "parameter 'compression' = 'bz2': must be one of" in err
    err = run_recorder_expecting_error(tmp_path, str(tmp_path / 'new'), 'flush_period:=0',
                                       name='badflush', code=2)
    assert "parameter 'flush_period' = 0.0: must be > 0" in err
    assert not os.path.exists(tmp_path / 'new')


def test_recorder_help():
    out = subprocess.run([find_executable('lapping_sim', 'recorder'), '--help'],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and 'usage: ros2 run lapping_sim recorder' in out.stdout
    for name in ('topics', 'output', 'max_bag_size', 'max_bag_duration', 'compression',
                 'flush_period'):
        assert name in out.stdout


def test_full_disk_stops_with_a_clear_error_and_keeps_the_data(tmp_path, reports):
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (300_000, 300_000))
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)

    bag_dir = str(tmp_path / 'full')
    recorder = start_recorder(tmp_path, bag_dir, 'flush_period:=0.2', preexec_fn=limit)
    publisher = None
    try:
        # the probe hears the recorder before the data comes: its last report has a reader
        assert reports.spin_until(lambda: 'recorder: bag' in reports.rows, 60), recorder.stderr()
        publisher = start_publisher(tmp_path, '--rate', '100', '--forever',
                                    '--topics', 'force,deflection')
        wait_until(lambda: not recorder.alive(), 'the recorder stopping at the full disk', 120)
        rc = recorder.wait(5)
        # its last report, acknowledged before it exited, is here or on its way
        assert reports.spin_until(lambda: any(
            name == 'recorder: bag' for name, _ in reports.errors), 30), reports.rows
    finally:
        if publisher is not None:
            publisher.stop()
        recorder.close()
    err = recorder.stderr()
    assert rc == 1 and 'Traceback' not in err
    assert 'File too large' in err and 'lapping-bag recover' in err
    # every row turns ERROR; the bag's says why
    assert any(name == 'recorder: bag' and 'File too large' in message
               for name, message in reports.errors), reports.errors
    out = subprocess.run([find_executable('lapping_sim', 'lapping-bag'), 'recover', bag_dir],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    got = sequences(read_rosbags(bag_dir)[0]['/lapping/force'])
    assert len(got) > 20 and got == list(range(1, len(got) + 1))


def test_the_rig_type_is_recorded_whoever_publishes_first(tmp_path, reports):
    """A std_msgs/String publisher on the command topic before the recorder starts: the
    recorder warns once, counts it, and records the Float64 commands."""
    impostor = start_publisher(tmp_path, '--rate', '50', '--forever', '--topics',
                               'amplitude_string', name='impostor')
    bag_dir, recorder = str(tmp_path / 'typed'), None
    try:
        assert impostor.wait_for_output('publisher: publishing', 60, stream='stdout')
        recorder = start_recorder(tmp_path, bag_dir)
        assert recorder.wait_for_output('ignoring 1 publisher(s) of std_msgs/msg/String', 60)
        commands = start_publisher(tmp_path, '--rate', '100', '--count', '200', '--gate',
                                   '--topics', 'force,amplitude', name='commands')
        assert commands.wait(120) == 0, commands.stderr()
        published = published_counts(commands)
        reports.wait_received(published)
        assert recorder.stop() == 0, recorder.stderr()
    finally:
        impostor.stop()
        if recorder is not None:
            recorder.close()
    err = recorder.stderr()
    assert err.count('ignoring') == 1, err                      # warned once
    assert ('/lapping/ultrasonic_amplitude: received 200, missed 0 (sequence 1..200); ignoring '
            '1 publisher(s) of std_msgs/msg/String') in recorder.stdout()
    assert published['/lapping/ultrasonic_amplitude'] == 200
    by_topic, connections = read_rosbags(bag_dir)
    assert connections['/lapping/ultrasonic_amplitude'].msgtype == 'std_msgs/msg/Float64'
    assert [m.data for _, m in by_topic['/lapping/ultrasonic_amplitude']] == \
        [float(n) for n in range(1, 201)]
    decoded, _, _ = read_mcap(os.path.join(bag_dir, 'typed_0.mcap'))
    assert len(decoded['/lapping/ultrasonic_amplitude']) == 200
    topics = {t['topic_metadata']['name']: t['topic_metadata']['type']
              for t in load_yaml(bag_dir)['topics_with_message_count']}
    assert topics['/lapping/ultrasonic_amplitude'] == 'std_msgs/msg/Float64'


def test_a_stop_signal_still_writes_what_the_subscriptions_hold(tmp_path):
    """SIGINT with a backlog: the recorder's executor is held (its main thread frozen) while
    80 messages are published and acknowledged, i.e. in its subscription queue; SIGINT comes
    before it is released. Every message is then taken after the signal, and written."""
    bag_dir = str(tmp_path / 'bag')
    recorder = start_recorder(tmp_path, bag_dir)
    go_file = tmp_path / 'go'
    publisher = start_publisher(tmp_path, '--rate', '500', '--count', '80', '--samples', '10',
                                '--topics', 'force', '--go-file', str(go_file))
    try:
        assert publisher.wait_for_output('publisher: ready', 120, stream='stdout')
        with FrozenMainThread(recorder.pid):
            go_file.touch()
            # the publisher exits once the recorder's reader has acknowledged all 80
            assert publisher.wait(60) == 0, publisher.stderr()
            signalled = time.time_ns()
            os.kill(recorder.pid, signal.SIGINT)
        rc = recorder.wait(30)
    finally:
        publisher.close()
        recorder.close()
    assert rc == 0, recorder.stderr()
    report = published_report(publisher)
    assert report == {'published': {'/lapping/force': 80}, 'acknowledged': True}, report
    messages = read_rosbags(bag_dir)[0]['/lapping/force']
    assert sequences(messages) == list(range(1, 81))
    # published before the signal, taken after it: the drain's, not the loop's
    assert min(log_time for log_time, _ in messages) > signalled
    assert 'recorder: /lapping/force: received 80, missed 0' in recorder.stdout()


def test_a_stop_signal_leaves_out_what_is_published_after_it(tmp_path, reports):
    """A live publisher: the drain ends the bag where the signal came, not 2 s later."""
    bag_dir = str(tmp_path / 'bag')
    recorder = start_recorder(tmp_path, bag_dir)
    publisher = start_publisher(tmp_path, '--rate', '100', '--forever', '--samples', '10',
                                '--topics', 'force')
    try:
        reports.wait_received({'/lapping/force': 50})
        rc = recorder.stop(signal.SIGINT)
    finally:
        publisher.close()
        recorder.close()
    assert rc == 0, recorder.stderr()
    sent = []
    for path in sorted(glob.glob(os.path.join(bag_dir, '*.mcap'))):
        with open(path, 'rb') as f:
            sent += [m.publish_time for _, _, m in make_reader(f).iter_messages()]
    assert len(sent) >= 50
    # the bag ends at the signal, give or take the time the recorder takes to notice it (how
    # long: benchmarks/bag_bench.py); the drain lasts up to 2 s, and the publisher goes on
    left_out = re.search(r'(\d+) messages published after the stop signal left out',
                         recorder.stdout())
    assert left_out and int(left_out[1]) > 0, recorder.stdout()
    forces = sequences(read_rosbags(bag_dir)[0]['/lapping/force'])
    assert forces == list(range(1, len(forces) + 1))
