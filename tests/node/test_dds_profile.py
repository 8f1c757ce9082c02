"""The simulator's Fast DDS profile: chosen only where the user has not chosen, a valid
profile whose shared-memory segment holds a fast chunk, and in effect in the real process."""

import os
import re
import shutil
import signal
import subprocess
import xml.etree.ElementTree as ET

from lapping_msgs.msg import LappingForce, MeshDeflection
import numpy as np
from rclpy.serialization import serialize_message

from lapping_sim.ros.dds_profile import (
    PROFILE,
    SEGMENT_BYTES,
    USER_SETTINGS,
    transports_in_use,
    use_simulator_profile,
)
from lapping_sim.ros.node_parameters import DEFAULT_SAMPLE_RATE
from node_harness import Simulator

NS = {'dds': 'http://www.eprosima.com'}


def test_the_profile_is_chosen_when_nothing_else_is():
    environ = {'RMW_IMPLEMENTATION': 'rmw_fastrtps_cpp'}
    use_simulator_profile(environ)
    assert environ['FASTDDS_DEFAULT_PROFILES_FILE'] == str(PROFILE)
    assert f'{PROFILE}: a 32 MiB shared-memory segment' in transports_in_use(environ)
    unset = {}   # no RMW_IMPLEMENTATION: Fast DDS, the default
    use_simulator_profile(unset)
    assert unset['FASTDDS_DEFAULT_PROFILES_FILE'] == str(PROFILE)


def test_a_users_own_configuration_or_another_rmw_is_left_alone():
    for name in USER_SETTINGS:
        environ = {name: '/home/user/my_fastdds.xml' if 'FILE' in name else 'LARGE_DATA'}
        before = dict(environ)
        use_simulator_profile(environ)
        assert environ == before
        assert transports_in_use(environ) == f'Fast DDS configured by {name}={before[name]}'
    cyclone = {'RMW_IMPLEMENTATION': 'rmw_cyclonedds_cpp'}
    use_simulator_profile(cyclone)
    assert cyclone == {'RMW_IMPLEMENTATION': 'rmw_cyclonedds_cpp'}
    assert 'rmw_cyclonedds_cpp' in transports_in_use(cyclone)


def test_the_profile_is_the_default_participant_with_a_segment_a_fast_chunk_fits():
    root = ET.parse(PROFILE).getroot()
    transports = {d.find('dds:transport_id', NS).text: d
                  for d in root.iterfind('.//dds:transport_descriptor', NS)}
    kinds = {tid: d.find('dds:type', NS).text for tid, d in transports.items()}
    shm = [d for d in transports.values() if d.find('dds:type', NS).text == 'SHM']
    assert sorted(kinds.values()) == ['SHM', 'UDPv4'], kinds
    assert int(shm[0].find('dds:segment_size', NS).text) == SEGMENT_BYTES
    participant = root.find('.//dds:participant', NS)
    assert participant.get('is_default_profile') == 'true'
    assert participant.find('.//dds:useBuiltinTransports', NS).text == 'false'
    used = [t.text for t in participant.iterfind('.//dds:userTransports/dds:transport_id', NS)]
    assert sorted(used) == sorted(transports)
    # a chunk at 100x real time and the default 10 ms chunk period: 1 s of samples
    samples = np.zeros(int(DEFAULT_SAMPLE_RATE))
    deflection = len(serialize_message(MeshDeflection(deflection=samples, deflection_rate=samples)))
    force = len(serialize_message(LappingForce(force=samples)))
    assert deflection > 512 * 1024          # outgrows Fast DDS's default segment
    assert SEGMENT_BYTES >= 8 * (deflection + force)


def shared_memory_segments(pid):
    """Path and size in bytes of each Fast DDS shared-memory segment the process has mapped."""
    segments = {}
    with open(f'/proc/{pid}/maps') as maps:
        for line in maps:
            fields = line.split()
            if len(fields) >= 6 and re.fullmatch(r'/dev/shm/fastdds_[0-9a-f]+', fields[5]):
                start, end = (int(a, 16) for a in fields[0].split('-'))
                segments[fields[5]] = segments.get(fields[5], 0) + end - start
    return segments


def test_the_running_simulator_maps_the_large_segment(ros, start_simulator):
    forces = ros.collect(LappingForce, 'lapping/force')
    sim = start_simulator()
    assert ros.spin_until(lambda: len(forces) >= 3), sim.output()
    assert max(shared_memory_segments(sim.proc.pid).values()) >= SEGMENT_BYTES, sim.output()
    assert f'Fast DDS profile {PROFILE}' in sim.output()
    # stopped, so that the next simulator, which maps the segments of the participants it
    # hears from, cannot show this one's
    assert sim.stop() == 0, sim.output()


def test_a_simulator_with_the_users_transports_keeps_them(ros, start_simulator, monkeypatch):
    monkeypatch.setenv('FASTDDS_BUILTIN_TRANSPORTS', 'DEFAULT')   # read when it starts
    forces = ros.collect(LappingForce, '/own_transports/lapping/force')
    sim = start_simulator(namespace='/own_transports')
    assert ros.spin_until(lambda: len(forces) >= 3), sim.output()
    assert max(shared_memory_segments(sim.proc.pid).values()) < SEGMENT_BYTES, sim.output()
    assert 'Fast DDS configured by FASTDDS_BUILTIN_TRANSPORTS=DEFAULT' in sim.output()


def test_a_killed_simulators_segments_stay_until_fastdds_shm_clean(ros, tmp_path):
    # docs/reference.md's remedy for a simulator killed with SIGKILL: Fast DDS's own zombie cleaner
    forces = ros.collect(LappingForce, '/killed/lapping/force')
    sim = Simulator(tmp_path / 'simulator.log', namespace='/killed')
    try:
        assert ros.spin_until(lambda: len(forces) >= 3), sim.output()
        # its own: only a simulator on its profile has the large segment (this process has
        # Fast DDS's default, as has the module's simulator still running)
        large = [path for path, size in shared_memory_segments(sim.proc.pid).items()
                 if size >= SEGMENT_BYTES]
    finally:
        sim.stop(signal.SIGKILL)
    assert large, sim.output()
    assert all(os.path.exists(path) for path in large)   # left behind by the killed process
    cleaner = shutil.which('fastdds')
    assert cleaner, 'fastdds (Fast DDS tools) not on PATH'
    done = subprocess.run([cleaner, 'shm', 'clean'], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert re.search(r'[1-9][0-9]* zombie segments cleaned', done.stdout), done.stdout
    assert not any(os.path.exists(path) for path in large), done.stdout
