"""Pure parts of the bag layer: schema text, CDR sequence offsets, QoS dicts, gap counting."""

import os
import struct
import types

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message

from bag_harness import MSG_DIR, typestore
from lapping_sim.bag import schema
from lapping_sim.bag.cdr import align, header_sequence, header_sequence_offset
from lapping_sim.bag.errors import CdrError, DefinitionNotFoundError
from lapping_sim.bag.qos import (
    INFINITE_NS,
    offered,
    parse_profiles,
    profile_dict,
    profiles_yaml,
    request_policies,
)
from lapping_sim.bag.stats import TopicCounter

SEP = '\n' + '=' * 80 + '\n'

FAKE = {   # an in-memory package tree
    ('pkg', 'Root'): '# a comment mentioning other/Thing x\npkg/Leaf leaf\nLocal[3] locals\n'
                     'std_msgs/Header header\nuint8 CONST=3\nstring<=8 bounded\n',
    ('pkg', 'Local'): 'pkg/Leaf[] leaves\nfloat64 v\n',
    ('pkg', 'Leaf'): 'int32 a\n',
    ('std_msgs', 'Header'): 'builtin_interfaces/Time stamp\nstring frame_id\n',
    ('builtin_interfaces', 'Time'): 'int32 sec\nuint32 nanosec\n',
}


def fake_load(package, name):
    try:
        return FAKE[(package, name)]
    except KeyError:
        raise DefinitionNotFoundError(f'{package}/{name}') from None


def test_dependencies_are_sorted_and_qualified():
    assert schema.msg_dependencies(FAKE[('pkg', 'Root')], 'pkg') == [
        'pkg/Leaf', 'pkg/Local', 'std_msgs/Header']


def test_full_text_depth_first_each_dependency_once():
    text = schema.full_text('pkg/msg/Root', fake_load)
    expected = (FAKE[('pkg', 'Root')]
                + SEP + 'MSG: pkg/Leaf\n' + FAKE[('pkg', 'Leaf')]
                + SEP + 'MSG: pkg/Local\n' + FAKE[('pkg', 'Local')]
                + SEP + 'MSG: std_msgs/Header\n' + FAKE[('std_msgs', 'Header')]
                + SEP + 'MSG: builtin_interfaces/Time\n' + FAKE[('builtin_interfaces', 'Time')])
    assert text == expected


def test_missing_definition_is_a_clear_error(tmp_path):
    load = schema.share_dir_loader([str(tmp_path)])
    with pytest.raises(DefinitionNotFoundError, match='nope_msgs/msg/Gone.msg'):
        schema.full_text('nope_msgs/msg/Gone', load)


def test_installed_lapping_force_schema_carries_its_dependencies():
    text = schema.message_definition('lapping_msgs/msg/LappingForce')
    with open(os.path.join(MSG_DIR, 'LappingForce.msg')) as f:
        assert text.startswith(f.read())
    assert SEP + 'MSG: std_msgs/Header\n' in text
    assert SEP + 'MSG: builtin_interfaces/Time\n' in text
    assert text.index('MSG: std_msgs/Header') < text.index('MSG: builtin_interfaces/Time')
    assert schema.has_header_sequence(text)
    assert not schema.has_header_sequence(schema.message_definition(
        'lapping_msgs/msg/RegimeClassification'))
    assert not schema.has_header_sequence(schema.message_definition('std_msgs/msg/Float64'))


def test_type_names():
    assert schema.ros2_type_name('lapping_msgs/LappingForce') == 'lapping_msgs/msg/LappingForce'
    assert schema.split_type('std_msgs/msg/Header') == ('std_msgs', 'Header')
    with pytest.raises(ValueError):
        schema.split_type('no-slash')


def test_schema_text_parses_in_an_independent_msg_parser():
    """mcap_ros2 turns the full text into a decoder; rosbags parses the root part."""
    from mcap_ros2._dynamic import generate_dynamic
    text = schema.message_definition('lapping_msgs/msg/LappingForce')
    decoders = generate_dynamic('lapping_msgs/msg/LappingForce', text)
    assert 'lapping_msgs/msg/LappingForce' in decoders or 'lapping_msgs/LappingForce' in decoders


# -- CDR ---------------------------------------------------------------------------------------

def lapping_force(frame_id, sequence):
    from lapping_msgs.msg import LappingForce
    m = LappingForce(sequence=sequence, force=[1.5, -2.5], peak_force=3.0)
    m.header.frame_id = frame_id
    m.header.stamp.sec, m.header.stamp.nanosec = 12, 345
    return m


@pytest.mark.parametrize('frame_id', ['', 'a', 'ab', 'abc', 'abcd', 'abcde', 'rig_frame_x',
                                      'é' * 5])
def test_sequence_offset_agrees_with_full_decoding(frame_id):
    store = typestore()
    for sequence in (1, 2**32 + 7, 2**64 - 1):
        data = serialize_message(lapping_force(frame_id, sequence))
        assert header_sequence(data) == sequence
        decoded = store.deserialize_cdr(data, 'lapping_msgs/msg/LappingForce')
        assert decoded.sequence == sequence and decoded.header.frame_id == frame_id
        offset, order = header_sequence_offset(data)
        n = len(frame_id.encode()) + 1
        assert offset == 4 + align(12 + n, 8) and order == '<'


def test_sequence_of_other_rig_messages():
    from lapping_msgs.msg import MeshDeflection, PoincareSection
    for cls in (MeshDeflection, PoincareSection):
        m = cls(sequence=99)
        m.header.frame_id = 'xyz'
        assert header_sequence(serialize_message(m)) == 99


def test_sequence_big_endian_and_xcdr2():
    frame = b'abcde\x00'   # length 6: body 12 + 6 = 18 -> 24 (XCDR1) / 20 (XCDR2)
    body = struct.pack('>iiI', 1, 2, len(frame)) + frame
    be = b'\x00\x00\x00\x00' + body + b'\x00' * 6 + struct.pack('>Q', 77)
    assert header_sequence(be) == 77
    le2 = b'\x00\x07\x00\x00' + struct.pack('<iiI', 1, 2, len(frame)) + frame + b'\x00' * 2 \
        + struct.pack('<Q', 78)
    assert header_sequence(le2) == 78


def test_sequence_errors():
    with pytest.raises(CdrError, match='too short'):
        header_sequence(b'\x00\x01\x00\x00' + b'\x00' * 8)
    with pytest.raises(CdrError, match='encapsulation'):
        header_sequence(b'\x00\x03\x00\x00' + b'\x00' * 20)
    with pytest.raises(CdrError, match='too short'):   # frame_id length runs past the end
        header_sequence(b'\x00\x01\x00\x00' + struct.pack('<iiI', 0, 0, 1000) + b'\x00' * 8)


# -- QoS ---------------------------------------------------------------------------------------

def test_profile_dict_of_rclpy_and_endpoint_like_profiles():
    p = profile_dict(QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL))
    assert list(p) == ['history', 'depth', 'reliability', 'durability', 'deadline', 'lifespan',
                       'liveliness', 'liveliness_lease_duration',
                       'avoid_ros_namespace_conventions']
    assert (p['history'], p['depth'], p['reliability'], p['durability']) == (
        'keep_last', 100, 'best_effort', 'transient_local')
    endpoint = types.SimpleNamespace(history=3, depth=0, reliability=1, durability=2,
                                     deadline=INFINITE_NS, lifespan=INFINITE_NS, liveliness=1,
                                     liveliness_lease_duration=INFINITE_NS,
                                     avoid_ros_namespace_conventions=False)
    e = profile_dict(endpoint)
    assert (e['history'], e['depth'], e['reliability'], e['durability'], e['liveliness']) == (
        'unknown', 0, 'reliable', 'volatile', 'automatic')
    assert e['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
    assert parse_profiles(profiles_yaml([e, p])) == [e, p]
    assert profiles_yaml([]) == '' and parse_profiles('') == []


def test_offered_from_endpoint_infos():
    def endpoint(type_name, reliability, hash_text):
        profile = QoSProfile(depth=5, reliability=reliability)
        return types.SimpleNamespace(topic_type=type_name, qos_profile=profile,
                                     topic_type_hash=hash_text)
    infos = [endpoint('pkg/msg/A', ReliabilityPolicy.RELIABLE, 'RIHS01_aa'),
             endpoint('pkg/msg/B', ReliabilityPolicy.RELIABLE, 'RIHS01_bb'),
             endpoint('pkg/msg/A', ReliabilityPolicy.BEST_EFFORT, 'RIHS01_aa')]
    type_name, profiles, type_hash = offered(infos)
    assert (type_name, type_hash) == ('pkg/msg/A', 'RIHS01_aa')
    assert [p['reliability'] for p in profiles] == ['reliable', 'best_effort']
    assert offered([endpoint('pkg/msg/A', ReliabilityPolicy.RELIABLE, 'INVALID')])[2] == ''


def test_request_policies_like_rosbag2():
    rel = {'reliability': 'reliable', 'durability': 'transient_local'}
    be = {'reliability': 'best_effort', 'durability': 'volatile'}
    assert request_policies([rel]) == ('reliable', 'transient_local')
    assert request_policies([rel, be]) == ('best_effort', 'volatile')
    assert request_policies([]) == ('reliable', 'volatile')


# -- gap counting ------------------------------------------------------------------------------

def test_topic_counter_gaps_and_restarts():
    c = TopicCounter()
    for s in (3, 4, 5, 8, 9, 9, 1, 2, None):   # one publisher; None: no number given
        c.update(s)
    assert (c.received, c.missed, c.restarts, c.unnumbered) == (9, 2, 2, 1)
    assert (c.first, c.last) == (1, 2)          # the numbering in force, since the last restart
    assert 'missed 2' in c.summary() and '1 without a publication number' in c.summary()
