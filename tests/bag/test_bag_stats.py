"""Reception counts without middleware: gaps per publisher from the publication numbers, a
new publisher's unreceived first messages missed, restarts are not gaps, silence turns a
topic WARN, publishers of another type are counted, and the rig's types win whoever
publishes first."""

from types import SimpleNamespace

from lapping_sim.bag import stats
from lapping_sim.bag.stats import OK, WARN, Reception, TopicCounter, publisher_key
from lapping_sim.ros.nodes.recorder.publisher_choice import choose_publishers


class Bag(SimpleNamespace):
    path, current_file, bytes_written, error, finished = 'b', 'b/b_0.mcap', 10, None, False


def info(sequence, gid=b'writer'):
    """What rclpy's MessageInfo holds of a message's publisher and number."""
    return {'publication_sequence_number': sequence, 'publisher_gid': {'data': gid},
            'source_timestamp': 0}


def test_a_new_publishers_unreceived_first_messages_are_missed():
    c = TopicCounter()
    for sequence in (1, 2, 3):
        c.update(sequence, source=b'old')
    c.update(57, source=b'new')       # a restarted simulator, first heard at 57: 1..56 missed
    c.update(58, source=b'new')
    assert (c.missed, c.restarts, c.first, c.last) == (56, 1, 57, 58)
    c.update(60, source=b'new')
    assert c.missed == 57
    assert 'missed 57 (sequence 57..60 of the latest of 2 publishers, 1 restarts)' in c.summary()


def test_the_first_publisher_heard_predates_the_consumer_unless_told_otherwise():
    late = TopicCounter()
    late.update(500, source=b'a')      # the consumer started late: 1..499 are not its loss
    assert (late.missed, late.restarts, late.first) == (0, 0, 500)
    told = TopicCounter(predating=frozenset([b'a']))
    told.update(500, source=b'a')
    told.update(40, source=b'b')       # not there when the consumer subscribed
    assert (told.missed, told.restarts) == (39, 1)
    fresh = TopicCounter(predating=frozenset())
    fresh.update(12, source=b'c')      # no publisher when it subscribed: 1..11 were lost
    assert (fresh.missed, fresh.restarts) == (11, 1)


def test_interleaved_publishers_are_counted_apart():
    c = TopicCounter(predating=frozenset([b'a', b'b']))
    for n in range(1, 6):
        c.update(n, source=b'a')
        c.update(n + 100, source=b'b')
    c.update(9, source=b'a')           # 6, 7, 8 of a lost
    assert (c.received, c.missed, c.restarts) == (11, 3, 0)
    assert {k: (p.first, p.last, p.received, p.missed) for k, p in c.publishers.items()} == \
        {b'a': (1, 9, 6, 3), b'b': (101, 105, 5, 0)}


def test_publishers_remembered_are_bounded(monkeypatch):
    monkeypatch.setattr(stats, 'MAX_PUBLISHERS', 3)
    c = TopicCounter()
    for n in range(6):
        c.update(1, source=bytes([n]))
    assert len(c.publishers) == 3 and c.forgotten == 3
    c.update(7, source=b'\x00')        # forgotten, heard again: not taken for a new one
    assert c.missed == 0


def test_reception_counts_from_the_message_info_on_a_topic_without_a_sequence_field():
    r = Reception('rec')
    r.add_topic('/lapping/ultrasonic_amplitude', 'std_msgs/msg/Float64', 0.0,
                predating=[publisher_key([1, 2])])
    for n in (1, 2, 3, 7):
        r.update('/lapping/ultrasonic_amplitude', info(n, bytes([1, 2])), 1.0)
    r.update('/lapping/ultrasonic_amplitude', {'source_timestamp': 0}, 1.0)   # no number
    name, level, text, values = r.rows(set(), Bag(), 1.0)[0]
    assert level == WARN and values['missed'] == 3 and values['received'] == 5
    assert values['unnumbered'] == 1 and values['last_sequence'] == 7
    assert text.startswith('received 5, missed 3 (sequence 1..7)')


def test_publisher_key_from_message_info_and_endpoint_gid():
    assert publisher_key({'publisher_gid': {'data': [1, 2, 3]}}) == b'\x01\x02\x03'
    assert publisher_key({'publisher_gid': {'data': b'\x01\x02\x03'}}) == b'\x01\x02\x03'
    assert publisher_key([1, 2, 3]) == b'\x01\x02\x03'       # TopicEndpointInfo.endpoint_gid
    assert publisher_key({'source_timestamp': 0}) is None


def test_expected_topics_go_stale_and_recover():
    r = Reception('rec', expected=['/lapping/force'], stale_timeout=2.0, now=0.0)
    r.add_topic('/lapping/force', 'lapping_msgs/msg/LappingForce', now=0.0)
    r.add_topic('/clock', 'rosgraph_msgs/msg/Clock', now=0.0)
    rows = {name: (level, text) for name, level, text, _ in r.rows(set(), Bag(), 1.0)}
    assert rows['rec: /lapping/force'][0] == OK and rows['rec: bag'][0] == OK
    r.update('/lapping/force', info(1), now=1.0)
    r.update('/clock', info(1), now=1.0)
    rows = {name: (level, text)
            for name, level, text, _ in r.rows({'/lapping/poincare'}, Bag(), 3.5)}
    assert rows['rec: /lapping/force'][0] == WARN and 'stale' in rows['rec: /lapping/force'][1]
    assert rows['rec: /clock'][0] == OK                     # not expected: never stale
    assert rows['rec: /lapping/poincare'] == (OK, 'waiting for a publisher')
    r.update('/lapping/force', info(2), now=4.0)
    assert r.rows(set(), Bag(), 4.5)[1][1] == OK


def test_publishers_of_another_type_are_ignored_and_counted():
    infos = [SimpleNamespace(topic_type='std_msgs/msg/String'),
             SimpleNamespace(topic_type='std_msgs/msg/Float64')]
    taken, others = choose_publishers('/lapping/ultrasonic_amplitude', infos)
    assert [i.topic_type for i in taken] == ['std_msgs/msg/Float64']
    assert others == {'std_msgs/msg/String': 1}
    taken, others = choose_publishers('/lapping/ultrasonic_amplitude', infos[:1])
    assert taken == [] and others == {'std_msgs/msg/String': 1}
    taken, others = choose_publishers('/elsewhere', infos)     # not a rig topic: the first type
    assert [i.topic_type for i in taken] == ['std_msgs/msg/String']
    r = Reception('rec')
    assert r.ignore('/lapping/ultrasonic_amplitude', 'std_msgs/msg/String', 1)
    assert not r.ignore('/lapping/ultrasonic_amplitude', 'std_msgs/msg/String', 2)   # warn once
    name, level, text, values = r.rows({'/lapping/ultrasonic_amplitude'}, Bag(), 0.0)[0]
    assert level == WARN and values['ignored_publishers'] == 2 and 'std_msgs/msg/String' in text
