"""Reception counts without middleware: restarts are not gaps, silence turns a topic WARN,
publishers of another type are counted, and the rig's types win whoever publishes first."""

from types import SimpleNamespace

from lapping_sim.bag.stats import OK, WARN, Reception, TopicCounter, publisher_key
from lapping_sim.ros.nodes.recorder.publisher_choice import choose_publishers


class Bag(SimpleNamespace):
    path, current_file, bytes_written, error, finished = 'b', 'b/b_0.mcap', 10, None, False


def test_a_new_publisher_restarts_the_count_instead_of_missing():
    c = TopicCounter()
    for sequence in (1, 2, 3):
        c.update(sequence, source=b'old')
    c.update(57, source=b'new')       # a restarted simulator, first seen at 57
    c.update(58, source=b'new')
    assert (c.missed, c.restarts, c.last) == (0, 1, 58)
    c.update(60, source=b'new')
    assert c.missed == 1


def test_publisher_key_from_message_info():
    assert publisher_key({'publisher_gid': {'data': [1, 2, 3]}}) == b'\x01\x02\x03'
    assert publisher_key({'source_timestamp': 0}) is None


def test_expected_topics_go_stale_and_recover():
    r = Reception('rec', expected=['/lapping/force'], stale_timeout=2.0, now=0.0)
    r.add_topic('/lapping/force', 'lapping_msgs/msg/LappingForce', '', now=0.0)
    r.add_topic('/clock', 'rosgraph_msgs/msg/Clock', '', now=0.0)
    rows = {name: (level, text) for name, level, text, _ in r.rows(set(), Bag(), 1.0)}
    assert rows['rec: /lapping/force'][0] == OK and rows['rec: bag'][0] == OK
    r.update('/lapping/force', b'', now=1.0)
    r.update('/clock', b'', now=1.0)
    rows = {name: (level, text)
            for name, level, text, _ in r.rows({'/lapping/poincare'}, Bag(), 3.5)}
    assert rows['rec: /lapping/force'][0] == WARN and 'stale' in rows['rec: /lapping/force'][1]
    assert rows['rec: /clock'][0] == OK                     # not expected: never stale
    assert rows['rec: /lapping/poincare'] == (OK, 'waiting for a publisher')
    r.update('/lapping/force', b'', now=4.0)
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
