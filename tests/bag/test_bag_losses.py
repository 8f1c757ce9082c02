"""Every loss the recorder cannot avoid, it counts, on every topic: by the middleware's
publication numbers, per publisher. A flood of std_msgs/Float64 commands (no sequence field
of their own) and a simulator restarted while the recorder could not hear it; the bags are
read back with rosbags."""

import os
import re
import signal

from lapping_msgs.msg import LappingForce
import pytest

from bag_harness import (
    DOMAIN_ID,
    Proc,
    RecorderReports,
    published_counts,
    read_rosbags,
    start_publisher,
    start_recorder,
)
from lapping_sim.ros.topics import DATA_QOS
from ros_run import find_executable, node_env

pytestmark = pytest.mark.ros

COMMANDS = '/lapping/ultrasonic_amplitude'
FORCE = '/lapping/force'
FLOOD = 100_000          # commands, sent as fast as the publisher can
LOST_WHILE_DEAF = 150    # chunks the restarted simulator publishes while the recorder is stopped


@pytest.fixture
def reports():
    probe = RecorderReports()
    yield probe
    probe.close()


def counted(reports, topic):
    """(received, missed) the recorder last reported for topic."""
    row = reports.rows.get(f'recorder: {topic}', {})
    return int(row.get('received', 0)), int(row.get('missed', 0))


def final_counts(recorder, topic):
    """(received, missed) of the recorder's summary at exit."""
    match = re.search(rf'recorder: {re.escape(topic)}: received (\d+), missed (\d+)',
                      recorder.stdout())
    assert match, recorder.stdout()
    return int(match[1]), int(match[2])


def test_a_command_flood_is_recorded_or_counted_missed_message_by_message(tmp_path, reports):
    """100,000 commands at full speed into a KEEP_LAST 10 writer: the recorder cannot take
    them all, and what it loses it counts, though Float64 carries no sequence number."""
    bag_dir = str(tmp_path / 'flood')
    recorder = start_recorder(tmp_path, bag_dir, f'topics:=[{COMMANDS}]')
    publisher = start_publisher(tmp_path, '--rate', '0', '--count', str(FLOOD), '--gate',
                                '--topics', 'amplitude')
    try:
        assert publisher.wait(300) == 0, publisher.stderr()
        sent = published_counts(publisher)[COMMANDS]
        # every message it sent was taken or counted, once the last one is in
        assert reports.spin_until(lambda: sum(counted(reports, COMMANDS)) >= sent, 120), \
            reports.rows
        assert recorder.stop(signal.SIGINT) == 0, recorder.stderr()
    finally:
        publisher.close()
        recorder.close()
    assert sent == FLOOD
    received, missed = final_counts(recorder, COMMANDS)
    data = [m.data for _, m in read_rosbags(bag_dir)[0][COMMANDS]]
    assert len(data) == received and len(data) + missed == sent, (len(data), missed)
    # the publisher sends its n-th command as n: the bag holds an increasing subset, the last
    # one included (what a reliable writer keeps is delivered)
    assert data == sorted(set(data)) and data[0] == 1.0 and data[-1] == float(sent)
    assert f'(sequence 1..{sent})' in recorder.stdout()


def simulator_runs(messages):
    """{frame_id: the chunks' sequence numbers}: each simulator stamps its own frame_id."""
    runs = {}
    for _, m in messages:
        runs.setdefault(m.header.frame_id, []).append(m.sequence)
    return runs


def start_simulator(tmp_path, name):
    args = [find_executable('lapping_sim', 'simulator'), '--ros-args',
            '-p', 'real_time_factor:=1.0', '-p', f'frame_id:={name}']
    return Proc(args, str(tmp_path), name, env=node_env(DOMAIN_ID))


def test_chunks_a_restarted_simulator_sent_before_the_recorder_heard_it_count_as_missed(
        tmp_path, reports):
    """The recorder records a simulator; it stops, and a new one starts while the recorder
    is SIGSTOPped (its middleware too: it cannot match the new writer), so the new one's
    first chunks never reach it. They are the new publisher's numbers before the first one
    received: missed, not a silent restart."""
    forces = []
    # only the new simulator's: a late chunk of the old one must not end the deaf spell early
    reports.node.create_subscription(
        LappingForce, FORCE,
        lambda m: forces.append(m.sequence) if m.header.frame_id == 'simulator_2' else None,
        DATA_QOS)
    bag_dir = str(tmp_path / 'restart')
    recorder = start_recorder(tmp_path, bag_dir, f'topics:=[{FORCE}]')
    first = start_simulator(tmp_path, 'simulator_1')
    second = None
    try:
        assert reports.spin_until(lambda: counted(reports, FORCE)[0] >= 50, 120), reports.rows
        assert first.stop(signal.SIGINT) == 0, first.stderr()
        os.kill(recorder.pid, signal.SIGSTOP)
        try:
            second = start_simulator(tmp_path, 'simulator_2')
            assert reports.spin_until(lambda: forces and forces[-1] >= LOST_WHILE_DEAF, 120), \
                second.stderr()
        finally:
            os.kill(recorder.pid, signal.SIGCONT)
        # the recorder hears the new simulator, and goes on hearing it
        heard = forces[-1]
        def hearing_the_new_one():   # the old one's numbers may have run past `heard`
            row = reports.rows.get(f'recorder: {FORCE}', {})
            return int(row.get('restarts', 0)) == 1 and int(row.get('last_sequence', 0)) > heard
        assert reports.spin_until(hearing_the_new_one, 120), reports.rows
        assert second.stop(signal.SIGINT) == 0, second.stderr()
        assert recorder.stop(signal.SIGINT) == 0, recorder.stderr()
    finally:
        for proc in (first, second, recorder):
            if proc is not None:
                proc.close()
    runs = simulator_runs(read_rosbags(bag_dir)[0][FORCE])
    assert set(runs) == {'simulator_1', 'simulator_2'}, (sorted(runs), recorder.stdout())
    old, new = runs.pop('simulator_1'), runs.pop('simulator_2')
    assert not runs and old == sorted(old) and new == sorted(new)
    assert new[0] > 1       # the new simulator's start is not in the bag
    # the first simulator predates the recorder: only its gaps; the second: all it lacks
    missing = (old[-1] - old[0] + 1 - len(old)) + (new[-1] - len(new))
    received, missed = final_counts(recorder, FORCE)
    assert (received, missed) == (len(old) + len(new), missing)
    assert missed >= new[0] - 1
    assert (f'(sequence {new[0]}..{new[-1]} of the latest of 2 publishers, 1 restarts)'
            in recorder.stdout())
