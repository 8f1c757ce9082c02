"""The ROS-free bag writer, recovery and lapping-bag, in process (no DDS): bags written to
tmp_path and read back with rosbags and with the mcap library."""

import os
import resource
import shutil
import signal
import subprocess
import sys

from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
import pytest
from rclpy.serialization import serialize_message
import yaml

from bag_harness import read_mcap, read_rosbags, sequences
from lapping_sim.bag import BagConfigError, BagExistsError, BagPathError, BagWriter
from lapping_sim.bag.qos import default_profile
from lapping_sim.bag.reader import read_summary
from lapping_sim.bag.recover import recover

T0 = 1_700_000_000_000_000_000
HASH = 'RIHS01_' + 'ab' * 32
LAPPING_BAG = [sys.executable, '-m', 'lapping_sim.cli.bag']


def force(seq, samples=200):
    from lapping_msgs.msg import LappingForce
    m = LappingForce(sequence=seq, sample_period=5e-5, force=[0.25 * k for k in range(samples)])
    m.header.frame_id = 'rig'
    m.header.stamp.sec = seq
    return serialize_message(m)


def deflection(seq):
    from lapping_msgs.msg import MeshDeflection
    m = MeshDeflection(sequence=seq, deflection=[1e-6] * 50, deflection_rate=[2e-3] * 50)
    m.header.frame_id = 'rig'
    return serialize_message(m)


def others():
    from lapping_msgs.msg import RegimeClassification
    from std_msgs.msg import Float64
    return (serialize_message(RegimeClassification(regime=4, regime_name='chaotic')),
            serialize_message(Float64(data=16.5)))


def write_bag(path, n=300, flush_every=0, **options):
    bag = BagWriter(path, **options).start()
    bag.register('/lapping/force', 'lapping_msgs/msg/LappingForce',
                 qos=[default_profile(depth=100)], type_hash=HASH)
    bag.register('/lapping/deflection', 'lapping_msgs/msg/MeshDeflection',
                 qos=[default_profile(depth=100)], type_hash=HASH)
    regime, amplitude = others()
    bag.register('/lapping/regime', 'lapping_msgs/msg/RegimeClassification',
                 qos=[default_profile(durability='transient_local', depth=1)])
    bag.register('/lapping/ultrasonic_amplitude', 'std_msgs/msg/Float64',
                 qos=[default_profile(), default_profile(reliability='best_effort')])
    bag.add('/lapping/regime', regime, T0)
    for i in range(1, n + 1):
        t = T0 + i * 10_000_000
        bag.add('/lapping/force', force(i), t, t - 1000)
        bag.add('/lapping/deflection', deflection(i), t + 1)
        if i % 50 == 0:
            bag.add('/lapping/ultrasonic_amplitude', amplitude, t + 2)
        if flush_every and i % flush_every == 0:
            bag.flush()
    bag.finish()
    return bag


def load_yaml(bag_dir):
    with open(os.path.join(bag_dir, 'metadata.yaml')) as f:
        return yaml.safe_load(f)['rosbag2_bagfile_information']


def test_bag_opens_in_rosbags_and_mcap_and_every_message_decodes(tmp_path):
    bag_dir = str(tmp_path / 'run')
    write_bag(bag_dir, n=300)
    assert sorted(os.listdir(bag_dir)) == ['metadata.yaml', 'run_0.mcap']

    by_topic, connections = read_rosbags(bag_dir)
    assert sequences(by_topic['/lapping/force']) == list(range(1, 301))
    assert sequences(by_topic['/lapping/deflection']) == list(range(1, 301))
    assert len(by_topic['/lapping/ultrasonic_amplitude']) == 6
    assert by_topic['/lapping/regime'][0][1].regime_name == 'chaotic'
    assert list(by_topic['/lapping/force'][0][1].force[:3]) == [0.0, 0.25, 0.5]
    assert connections['/lapping/force'].digest == HASH
    assert connections['/lapping/force'].msgtype == 'lapping_msgs/msg/LappingForce'
    qos = connections['/lapping/ultrasonic_amplitude'].ext.offered_qos_profiles
    assert [q.reliability.name for q in qos] == ['RELIABLE', 'BEST_EFFORT']

    decoded, summary, header = read_mcap(os.path.join(bag_dir, 'run_0.mcap'))
    assert header.profile == 'ros2'
    assert sequences(decoded['/lapping/force']) == list(range(1, 301))
    assert decoded['/lapping/force'][5][0] == T0 + 6 * 10_000_000
    assert summary.statistics.message_count == 300 * 2 + 6 + 1
    for ch in summary.channels.values():
        assert ch.message_encoding == 'cdr'
        assert set(ch.metadata) == {'offered_qos_profiles', 'topic_type_hash'}
        assert summary.schemas[ch.schema_id].encoding == 'ros2msg'
    assert {s.name for s in summary.schemas.values()} == {
        'lapping_msgs/msg/LappingForce', 'lapping_msgs/msg/MeshDeflection',
        'lapping_msgs/msg/RegimeClassification', 'std_msgs/msg/Float64'}
    assert all(ci.compression == 'zstd' for ci in summary.chunk_indexes)
    with open(os.path.join(bag_dir, 'run_0.mcap'), 'rb') as f:
        chunks = [r for r in StreamReader(f, emit_chunks=True, validate_crcs=True).records
                  if isinstance(r, Chunk)]
        assert chunks and all(c.uncompressed_crc != 0 for c in chunks)
        f.seek(0)
        records = [m for m in make_reader(f).iter_metadata() if m.name == 'rosbag2']
    inner = yaml.safe_load(records[-1].metadata['serialized_metadata'])
    assert inner['version'] == 9 and inner['message_count'] == 607


def test_metadata_yaml_is_rosbag2_version_9(tmp_path):
    bag_dir = str(tmp_path / 'run')
    write_bag(bag_dir, n=100)
    info = load_yaml(bag_dir)
    assert list(info) == ['version', 'storage_identifier', 'duration', 'starting_time',
                          'message_count', 'topics_with_message_count', 'compression_format',
                          'compression_mode', 'relative_file_paths', 'files', 'custom_data',
                          'ros_distro']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['starting_time'] == {'nanoseconds_since_epoch': T0}
    assert info['duration'] == {'nanoseconds': 100 * 10_000_000 + 2}
    assert info['message_count'] == 100 * 2 + 2 + 1
    assert info['relative_file_paths'] == ['run_0.mcap']
    assert info['files'] == [{'path': 'run_0.mcap',
                              'starting_time': {'nanoseconds_since_epoch': T0},
                              'duration': {'nanoseconds': 100 * 10_000_000 + 2},
                              'message_count': 203}]
    assert info['compression_format'] == '' and info['compression_mode'] == ''
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    force_topic = topics['/lapping/force']
    assert force_topic['message_count'] == 100
    md = force_topic['topic_metadata']
    assert list(md) == ['name', 'type', 'serialization_format', 'offered_qos_profiles',
                        'type_description_hash']
    assert md['serialization_format'] == 'cdr' and md['type_description_hash'] == HASH
    assert md['offered_qos_profiles'][0]['reliability'] == 'reliable'
    assert md['offered_qos_profiles'][0]['deadline'] == {'sec': 9223372036, 'nsec': 854775807}


def test_uncompressed_bag(tmp_path):
    bag_dir = str(tmp_path / 'plain')
    write_bag(bag_dir, n=50, compression='none')
    summary = read_summary(os.path.join(bag_dir, 'plain_0.mcap'))
    assert summary.chunk_indexes and all(ci.compression == '' for ci in summary.chunk_indexes)
    assert sequences(read_rosbags(bag_dir)[0]['/lapping/force']) == list(range(1, 51))


def check_split_bag(bag_dir, name, total_force):
    info = load_yaml(bag_dir)
    files = info['relative_file_paths']
    assert files == [f'{name}_{i}.mcap' for i in range(len(files))]
    assert [f['path'] for f in info['files']] == files
    assert sorted(os.listdir(bag_dir)) == sorted(files + ['metadata.yaml'])
    all_force = []
    for entry in info['files']:
        decoded, summary, _ = read_mcap(os.path.join(bag_dir, entry['path']))
        st = summary.statistics
        assert entry['message_count'] == st.message_count > 0
        assert entry['starting_time']['nanoseconds_since_epoch'] == st.message_start_time
        assert entry['duration']['nanoseconds'] == st.message_end_time - st.message_start_time
        assert len(summary.schemas) == 4 and len(summary.channels) == 4   # re-registered
        all_force += sequences(decoded.get('/lapping/force', []))
    assert all_force == list(range(1, total_force + 1))
    assert info['message_count'] == sum(f['message_count'] for f in info['files'])
    assert sequences(read_rosbags(bag_dir)[0]['/lapping/force']) == all_force
    return info


def test_split_by_size(tmp_path):
    bag_dir = str(tmp_path / 'sized')
    write_bag(bag_dir, n=600, max_bag_size=40_000)
    info = check_split_bag(bag_dir, 'sized', 600)
    sizes = [os.path.getsize(os.path.join(bag_dir, f)) for f in info['relative_file_paths']]
    assert len(sizes) >= 4
    assert all(40_000 <= s < 80_000 for s in sizes[:-1]), sizes


def test_split_by_duration(tmp_path):
    bag_dir = str(tmp_path / 'timed')
    write_bag(bag_dir, n=500, max_bag_duration=1.0)   # 5 s of log time
    info = check_split_bag(bag_dir, 'timed', 500)
    assert len(info['files']) == 5
    assert all(f['duration']['nanoseconds'] <= 1_000_000_000 for f in info['files'])


def test_metadata_yaml_rewritten_at_each_split(tmp_path):
    bag_dir = str(tmp_path / 'live')
    bag = BagWriter(bag_dir, max_bag_duration=1.0).start()
    assert load_yaml(bag_dir)['relative_file_paths'] == ['live_0.mcap']
    bag.register('/lapping/force', 'lapping_msgs/msg/LappingForce')
    for i in range(1, 251):
        bag.add('/lapping/force', force(i), T0 + i * 10_000_000)
    info = load_yaml(bag_dir)   # still recording: two splits so far
    assert info['relative_file_paths'] == ['live_0.mcap', 'live_1.mcap', 'live_2.mcap']
    assert [f['message_count'] for f in info['files'][:2]] == [101, 101]   # split when > 1 s
    bag.finish()
    assert load_yaml(bag_dir)['message_count'] == 250


def test_output_errors(tmp_path):
    write_bag(str(tmp_path / 'taken'), n=1)
    with pytest.raises(BagExistsError, match='already exists'):
        BagWriter(str(tmp_path / 'taken')).start()
    (tmp_path / 'afile').write_text('x')
    with pytest.raises(BagPathError, match='cannot create bag directory .*afile/bag'):
        BagWriter(str(tmp_path / 'afile' / 'bag')).start()
    with pytest.raises(BagConfigError, match='at least 1024'):
        BagWriter(str(tmp_path / 'x'), max_bag_size=100)
    with pytest.raises(BagConfigError, match='compression'):
        BagWriter(str(tmp_path / 'x'), compression='bz2')


# -- write failures and recovery ---------------------------------------------------------------

FILL_SCRIPT = r'''
import sys, time
from rclpy.serialization import serialize_message
from lapping_msgs.msg import LappingForce
from lapping_sim.bag import BagWriter, BagWriteError
bag = BagWriter(sys.argv[1], chunk_size=4096).start()
bag.register('/lapping/force', 'lapping_msgs/msg/LappingForce')
i = 0
try:
    while True:
        i += 1
        m = LappingForce(sequence=i, force=[float(i + k) for k in range(200)])
        bag.add('/lapping/force', serialize_message(m), 1_700_000_000_000_000_000 + i)
except BagWriteError as exc:
    print(exc)
    bag.finish()
    sys.exit(3)
'''


def limit_file_size(limit):
    def apply():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)   # EFBIG instead of a kill
    return apply


def test_full_disk_keeps_data_and_recover_makes_it_readable(tmp_path):
    bag_dir = str(tmp_path / 'full')
    proc = subprocess.run([sys.executable, '-c', FILL_SCRIPT, bag_dir], capture_output=True,
                          text=True, timeout=120, preexec_fn=limit_file_size(200_000))
    assert proc.returncode == 3, proc.stderr
    assert 'File too large' in proc.stdout and 'lapping-bag recover' in proc.stdout
    mcap_path = os.path.join(bag_dir, 'full_0.mcap')
    assert os.path.getsize(mcap_path) <= 200_000
    assert read_summary(mcap_path) is None
    meta, reports = recover(bag_dir, log=lambda _: None)
    assert reports[0].state == 'recovered' and reports[0].dropped_bytes == 0   # cut back cleanly
    decoded, summary, _ = read_mcap(mcap_path)
    got = sequences(decoded['/lapping/force'])
    assert len(got) > 50 and got == list(range(1, len(got) + 1))
    assert meta.message_count == len(got) == load_yaml(bag_dir)['message_count']
    assert sequences(read_rosbags(bag_dir)[0]['/lapping/force']) == got


def chunk_ends(path):
    with open(path, 'rb') as f:
        summary = make_reader(f).get_summary()
    return [(ci.chunk_start_offset + ci.chunk_length, ci) for ci in summary.chunk_indexes]


def test_recover_keeps_every_complete_chunk(tmp_path):
    src = str(tmp_path / 'orig')
    write_bag(src, n=400, flush_every=40)
    original = os.path.join(src, 'orig_0.mcap')
    ends = chunk_ends(original)
    size = os.path.getsize(original)
    assert len(ends) >= 10
    with open(original, 'rb') as f:
        data = f.read()
    decoded, _, _ = read_mcap(original)
    force_times = [t for t, _ in decoded['/lapping/force']]
    cuts = sorted({ends[2][0], ends[2][0] + 1, ends[5][0] - 1, ends[-1][0], size - 10, 100,
                   *range(1000, size, size // 17)})
    for cut in cuts:
        bag_dir = str(tmp_path / f'cut{cut}')
        os.makedirs(bag_dir)
        shutil.copy(os.path.join(src, 'metadata.yaml'), bag_dir)   # stale is fine
        with open(os.path.join(bag_dir, f'cut{cut}_0.mcap'), 'wb') as f:
            f.write(data[:cut])
        meta, reports = recover(bag_dir, log=lambda _: None)
        complete = [ci for end, ci in ends if end <= cut]
        expected = sum(1 for t in force_times if any(
            ci.message_start_time <= t <= ci.message_end_time for ci in complete))
        got = sequences(read_mcap(os.path.join(bag_dir, f'cut{cut}_0.mcap'))[0].get(
            '/lapping/force', []))
        assert got == list(range(1, expected + 1)), cut
        if cut >= 100:   # header and schemas survive: the bag opens in rosbags too
            assert sequences(read_rosbags(bag_dir)[0].get('/lapping/force', [])) == got
        if expected:
            assert meta.topics['/lapping/force'].message_count == expected
        else:   # the schema and channel records are in the first chunk
            assert meta.message_count == 0
        assert load_yaml(bag_dir)['relative_file_paths'] == [f'cut{cut}_0.mcap']


@pytest.mark.parametrize('last_size', [0, 5, 30])
def test_recover_of_a_split_bag_whose_last_file_is_barely_started(tmp_path, last_size):
    bag_dir = str(tmp_path / 'split')
    write_bag(bag_dir, n=300, max_bag_size=50_000)
    files = load_yaml(bag_dir)['relative_file_paths']
    last = os.path.join(bag_dir, files[-1])
    with open(last, 'rb') as f:
        head = f.read(last_size)
    with open(last, 'wb') as f:   # as if killed right after the split
        f.write(head)
    meta, reports = recover(bag_dir, log=lambda _: None)
    assert [r.state for r in reports] == ['complete'] * (len(files) - 1) + ['recovered']
    assert meta.relative_file_paths == files and meta.files[-1].message_count == 0
    for name in files:
        assert read_summary(os.path.join(bag_dir, name)) is not None
    got = sequences(read_rosbags(bag_dir)[0]['/lapping/force'])
    assert got == list(range(1, len(got) + 1)) and len(got) > 100
    assert load_yaml(bag_dir)['message_count'] == meta.message_count


def test_recover_of_a_clean_bag_changes_no_mcap_file(tmp_path):
    bag_dir = str(tmp_path / 'clean')
    write_bag(bag_dir, n=300, max_bag_size=50_000)
    before = {f: open(os.path.join(bag_dir, f), 'rb').read()
              for f in os.listdir(bag_dir) if f.endswith('.mcap')}
    info_before = load_yaml(bag_dir)
    os.unlink(os.path.join(bag_dir, 'metadata.yaml'))
    meta, reports = recover(bag_dir, log=lambda _: None)
    assert all(r.state == 'complete' for r in reports)
    assert before == {f: open(os.path.join(bag_dir, f), 'rb').read() for f in before}
    after = load_yaml(bag_dir)
    for key in ('message_count', 'duration', 'starting_time', 'relative_file_paths', 'files'):
        assert after[key] == info_before[key], key
    counts = lambda info: {t['topic_metadata']['name']: t['message_count']  # noqa: E731
                           for t in info['topics_with_message_count']}
    assert counts(after) == counts(info_before)


# -- lapping-bag ---------------------------------------------------------------------------------

def run_cli(*args):
    return subprocess.run([*LAPPING_BAG, *args], capture_output=True, text=True, timeout=60)


def test_cli_help_and_info(tmp_path):
    for args in ((), ('info',), ('recover',)):
        out = run_cli(*args, '--help')
        assert out.returncode == 0 and 'usage: lapping-bag' in out.stdout
    bag_dir = str(tmp_path / 'shown')
    write_bag(bag_dir, n=100)
    out = run_cli('info', bag_dir)
    assert out.returncode == 0, out.stderr
    assert 'Messages:          203' in out.stdout
    assert 'Duration:          1.000000002s' in out.stdout
    assert ('Topic: /lapping/force | Type: lapping_msgs/msg/LappingForce | Count: 100 | '
            'Serialization Format: cdr') in out.stdout
    assert 'shown_0.mcap: 203 messages' in out.stdout and 'Warning' not in out.stdout


def test_cli_errors_are_messages_not_tracebacks(tmp_path):
    for args in (('info', str(tmp_path / 'none')), ('recover', str(tmp_path / 'none')),
                 ('info', str(tmp_path))):
        out = run_cli(*args)
        assert out.returncode == 1 and 'lapping-bag' in out.stderr and 'error' in out.stderr
        assert 'Traceback' not in out.stderr
    out = run_cli('frobnicate')
    assert out.returncode == 2 and 'Traceback' not in out.stderr


def test_cli_recover_of_a_truncated_bag(tmp_path):
    bag_dir = str(tmp_path / 'torn')
    write_bag(bag_dir, n=200, flush_every=20)
    path = os.path.join(bag_dir, 'torn_0.mcap')
    with open(path, 'r+b') as f:
        f.truncate(os.path.getsize(path) * 2 // 3)
    os.unlink(os.path.join(bag_dir, 'metadata.yaml'))
    out = run_cli('info', bag_dir)
    assert out.returncode == 1 and 'lapping-bag recover' in out.stderr
    out = run_cli('recover', bag_dir)
    assert out.returncode == 0, out.stderr
    assert 'torn_0.mcap: rewritten with' in out.stdout and 'dropped the last' in out.stdout
    out = run_cli('info', bag_dir)
    assert out.returncode == 0 and 'complete' in out.stdout and 'Warning' not in out.stdout
