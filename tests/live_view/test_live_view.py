"""The live view against Foxglove's own client libraries (client.js under node): every
channel it advertises, decoded from the advertised schema, against the bag the recorder made
of the same run; the shipped layout against what it advertises and the bag holds."""

import json
from pathlib import Path
import re

from builtin_interfaces.msg import Time
from lapping_msgs.msg import RegimeClassification
from mcap.reader import make_reader
import numpy as np
import pytest
from std_msgs.msg import Float64, Header

from lapping_sim.bag.replay import read_messages
from lapping_sim.interface import DATA_TOPICS, TOPIC_TYPES, absolute
from lapping_sim.ros import topics
from live_view_harness import Rig, start_client
from ros_run import Probe, find_package_prefix

WANT = 40            # messages of each data channel the client decodes
COMMAND = 10.0       # N m, commanded by the test while the client reads
DECIMATED_RATE = 1000.0   # Hz, the live view's default
DECIMATED = {absolute(topics.FORCE_TOPIC) + '/decimated': absolute(topics.FORCE_TOPIC),
             absolute(topics.DEFLECTION_TOPIC) + '/decimated': absolute(topics.DEFLECTION_TOPIC)}
RIG_TOPICS = {absolute(t): type_name for t, type_name in TOPIC_TYPES.items()}
CLIENT_SECONDS = 180.0   # s: a hang detector for the client's run


def the_regime():
    return RegimeClassification(
        header=Header(stamp=Time(sec=1, nanosec=250_000_000), frame_id='mesh'), regime=2,
        regime_name='periodic_impacts', period=1, contact_type=1,
        drive_side_impacts_per_mesh_cycle=32.0, lyapunov_exponent=float('nan'),
        zero_one_k=float('nan'), confidence=0.9, window_length=0.5, ultrasonic_amplitude=10.0,
        peak_force=535.5, rms_force=193.5, crest_factor=2.77, spectral_entropy=0.25,
        evidence='published by the live view test')


@pytest.fixture(scope='module')
def run(tmp_path_factory, npm):
    """A rig (simulator, recorder, live view) and one reading client; its decoded output,
    the bag and the schemas the bag holds."""
    tmp = tmp_path_factory.mktemp('live_view')
    rig, bag = Rig(tmp), tmp / 'bag'
    probe = Probe('live_view_test', domain_id=rig.domain)
    try:
        rig.start('recorder', 'recorder', '-p', f'output:={bag}')
        rig.start('live_view', 'live_view', '-p', 'port:=0')
        rig.start('simulator', 'simulator', '-p', 'wait_for_subscribers:=1')
        url = rig.live_view_url()
        regime = probe.node.create_publisher(RegimeClassification, topics.REGIME_TOPIC,
                                             topics.REGIME_QOS)
        regime.publish(the_regime())   # latched: the recorder and the live view get it
        command = probe.node.create_publisher(Float64, topics.COMMAND_TOPIC, topics.COMMAND_QOS)
        probe.node.create_timer(0.2, lambda: command.publish(Float64(data=COMMAND)))
        with open(tmp / 'client.log', 'w') as log:
            client = start_client(npm, url, tmp / 'read.json', 'read', WANT, log)
            finished = probe.spin_until(lambda: client.poll() is not None, CLIENT_SECONDS)
        if not finished:
            client.kill()
        assert finished and client.wait() == 0, (
            (tmp / 'client.log').read_text() + client_why(tmp / 'read.json'))
        codes = {name: rig.stop(name) for name in ('simulator', 'live_view', 'recorder')}
        assert codes == {'simulator': 0, 'live_view': 0, 'recorder': 0}, codes
        yield {'client': json.loads((tmp / 'read.json').read_text()), 'bag': bag,
               'messages': bag_messages(bag), 'schemas': bag_schemas(bag)}
    finally:
        rig.stop_all()
        probe.close()


def client_why(path):
    return json.loads(path.read_text())['why'] if path.is_file() else 'no output'


def bag_messages(bag):
    messages = {}
    for topic, _, msg in read_messages(bag, set(RIG_TOPICS)):
        messages.setdefault(topic, []).append(msg)
    return messages


def bag_schemas(bag):
    """{topic: ros2msg schema text} as the bag's MCAP files hold them (read with mcap)."""
    schemas = {}
    for path in sorted(Path(bag).glob('*.mcap')):
        with open(path, 'rb') as f:
            summary = make_reader(f).get_summary()
        for channel in summary.channels.values():
            schemas[channel.topic] = summary.schemas[channel.schema_id].data.decode()
    return schemas


def by_sequence(messages):
    return {int(m.sequence): m for m in messages}


def stamp_ns(header):
    return int(header['stamp']['sec']) * 1_000_000_000 + int(header['stamp']['nanosec'])


def number(value):
    return float(value)   # the client writes NaN and the infinities as strings


def same(decoded, expected, fields):
    for field in fields:
        got = np.asarray([number(v) for v in decoded[field]] if isinstance(decoded[field], list)
                         else number(decoded[field]))
        assert np.array_equal(got, np.asarray(getattr(expected, field), dtype=float),
                              equal_nan=True), field


STATISTICS = ('sample_period', 'ultrasonic_amplitude', 'peak_force', 'rms_force',
              'min_deflection', 'max_deflection', 'drive_side_impacts', 'back_side_impacts')
SAMPLES = {'/lapping/force': ('force',), '/lapping/deflection': ('deflection', 'deflection_rate'),
           '/lapping/poincare': ('x', 'x_dot', 'deflection', 'deflection_rate',
                                 'strobe_period', 'first_strobe_time')}


def reference_min_max(values, per):
    """Each interval of per samples: its minimum and maximum, the earlier first."""
    out = []
    for start in range(0, len(values), per):
        block = list(values[start:start + per])
        low = min(range(len(block)), key=block.__getitem__)
        high = max(range(len(block)), key=block.__getitem__)
        out += [block[min(low, high)], block[max(low, high)]]
    return np.array(out)


def test_it_advertises_every_rig_topic_in_cdr_with_the_bags_ros2msg_schemas(run):
    channels = {c['topic']: c for c in run['client']['channels']}
    assert set(channels) == set(RIG_TOPICS) | set(DECIMATED)
    for topic, channel in channels.items():
        base = DECIMATED.get(topic, topic)
        assert (channel['encoding'], channel['schemaEncoding']) == ('cdr', 'ros2msg')
        assert channel['schemaName'] == RIG_TOPICS[base]
        assert channel['schema'] == run['schemas'][base], topic   # byte for byte


@pytest.mark.parametrize('topic', [absolute(t) for t in DATA_TOPICS])
def test_each_data_message_is_the_one_the_simulator_published(run, topic):
    received = run['client']['received'][topic]
    sequences = [int(r['message']['sequence']) for r in received]
    assert len(sequences) >= WANT
    assert sequences == list(range(sequences[0], sequences[0] + len(sequences)))   # no gap
    recorded = by_sequence(run['messages'][topic])
    for r in received:
        message, expected = r['message'], recorded[int(r['message']['sequence'])]
        assert int(r['log_time']) == stamp_ns(message['header'])   # simulated time
        assert stamp_ns(message['header']) == (expected.header.stamp.sec * 1_000_000_000
                                               + expected.header.stamp.nanosec)
        same(message, expected, SAMPLES[topic] + (STATISTICS if topic != '/lapping/poincare'
                                                  else ()))


@pytest.mark.parametrize('topic', sorted(DECIMATED))
def test_each_decimated_message_is_the_min_and_max_of_every_interval(run, topic):
    received = run['client']['received'][topic]
    assert len(received) >= WANT
    recorded = by_sequence(run['messages'][DECIMATED[topic]])
    for r in received:
        message, expected = r['message'], recorded[int(r['message']['sequence'])]
        per = max(1, round(1 / (DECIMATED_RATE * expected.sample_period)))
        assert number(message['sample_period']) == expected.sample_period * per / 2
        for field in SAMPLES[DECIMATED[topic]]:
            got = np.array([number(v) for v in message[field]])
            assert np.array_equal(got, reference_min_max(getattr(expected, field), per)), field
        same(message, expected, STATISTICS[1:])
        assert int(r['log_time']) == stamp_ns(message['header'])


def test_clock_command_regime_and_diagnostics_decode_to_what_was_published(run):
    received, recorded = run['client']['received'], run['messages']
    clocks = [stamp_ns({'stamp': r['message']['clock']}) for r in received['/clock']]
    assert clocks and all(int(r['log_time']) == c for r, c in zip(received['/clock'], clocks))
    known = set(clocks) | {m.clock.sec * 1_000_000_000 + m.clock.nanosec
                           for m in recorded['/clock']}
    times = [int(t) for t in run['client']['times']]
    assert times and times == sorted(times) and set(times) <= known   # the rig's time
    assert {number(r['message']['data']) for r in received['/lapping/ultrasonic_amplitude']} \
        == {COMMAND}
    [regime] = [r['message'] for r in received['/lapping/regime']]
    expected = the_regime()
    assert (regime['regime_name'], regime['evidence']) == (expected.regime_name,
                                                           expected.evidence)
    same(regime, recorded['/lapping/regime'][0], ('regime', 'period', 'zero_one_k',
                                                  'confidence', 'peak_force', 'rms_force'))
    in_bag = {(m.header.stamp.sec, m.header.stamp.nanosec, tuple(s.name for s in m.status))
              for m in recorded['/diagnostics']}
    # each node's reports up to the last one the bag holds of it (the recorder, stopped
    # first, misses what comes after); stamps are each node's own clock
    last_in_bag = {}
    for sec, nanosec, names in in_bag:
        last_in_bag[names] = max(last_in_bag.get(names, (0, 0)), (sec, nanosec))
    checked = 0
    for r in received['/diagnostics']:
        m = r['message']
        key = (int(m['header']['stamp']['sec']), int(m['header']['stamp']['nanosec']),
               tuple(s['name'] for s in m['status']))
        if key[:2] <= last_in_bag.get(key[2], (0, 0)):
            assert key in in_bag, key
            checked += 1
    assert checked >= 2, (checked, sorted(last_in_bag))


def message_fields(schema):
    """Field names of the root type of a ros2msg schema text (constants left out)."""
    root = schema.split('\n' + '=' * 80 + '\n', 1)[0]
    names = set()
    for line in root.splitlines():
        line = line.split('#', 1)[0].strip()
        if line and '=' not in line:
            names.add(line.split()[1])
    return names


def layout_paths(node):
    """Every topic path a layout's panels name."""
    if isinstance(node, dict):
        for key, value in node.items():
            if key in ('value', 'topicPath', 'topicToRender') and isinstance(value, str):
                yield value
            else:
                yield from layout_paths(value)
    elif isinstance(node, list):
        for value in node:
            yield from layout_paths(value)


def test_the_shipped_layout_names_only_what_the_live_view_advertises_and_the_bag_holds(run):
    share = Path(find_package_prefix('lapping_sim')) / 'share' / 'lapping_sim' / 'foxglove'
    layout = json.loads((share / 'rig.json').read_text())
    panels = set(layout['configById'])
    placed = set(re.findall(r'"([A-Za-z]+![a-z_]+)"', json.dumps(layout['layout'])))
    assert placed == panels   # every configured panel is on the screen, and only those
    advertised = {c['topic']: c['schema'] for c in run['client']['channels']}
    paths = list(layout_paths(layout['configById']))
    assert len(paths) >= 10
    for path in paths:
        topic = max((t for t in advertised if path == t or path.startswith(t + '.')), key=len,
                    default=None)
        assert topic is not None, f'{path}: no such channel'
        assert topic in run['schemas'], f'{path}: not in the bag'
        if path != topic:
            field = re.split(r'[.\[]', path[len(topic) + 1:], maxsplit=1)[0]
            assert field in message_fields(advertised[topic]), path
