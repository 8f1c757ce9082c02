"""A step request is bounded and worked off in slices (the node keeps answering and stops on
SIGTERM at once); the start gate holds the rig until its consumers will get sequence 1."""

import re
import signal

from diagnostic_msgs.msg import DiagnosticArray
from lapping_msgs.msg import LappingForce, MeshDeflection, PoincareSection
from lapping_msgs.srv import Step
from rosgraph_msgs.msg import Clock

from lapping_sim.ros.topics import CLOCK_QOS, DIAGNOSTICS_QOS
from node_harness import diagnostics_values
from ros_run import STOP_TIMEOUT

CHUNK_PERIOD = 0.01                 # s of wall time per chunk (the default)
STEP_RTF, STEP_CHUNKS = 50.0, 10000   # a step of 5000 s simulated


def seconds(received):
    return received[1].clock.sec + 1e-9 * received[1].clock.nanosec


def test_a_huge_step_is_refused_and_a_long_one_starves_nothing(ros, start_simulator):
    clock = ros.collect(Clock, '/clock', CLOCK_QOS)
    # 0.5 s of simulated time per chunk: 10,000 chunks take minutes, whichever integrator
    sim = start_simulator('-p', 'lockstep:=true', '-p', f'real_time_factor:={STEP_RTF}',
                          namespace='/stepping')
    refused = ros.call(Step, '/stepping/lapping/step', Step.Request(chunks=4294967295))  # -1
    assert not refused.success and 'at most 10000' in refused.message, refused.message
    client = ros.node.create_client(Step, '/stepping/lapping/step')
    assert ros.spin_until(client.service_is_ready)
    stepping = client.call_async(Step.Request(chunks=STEP_CHUNKS))
    # in lockstep /clock moves only while the rig is stepped
    start = len(clock)
    assert ros.spin_until(lambda: len(clock) > start + 1
                          and seconds(clock[-1]) > seconds(clock[start])), 'the step did not start'
    assert ros.get_parameters(sim.node_name, 'real_time_factor') == [STEP_RTF]
    before = len(clock)
    assert ros.spin_until(lambda: len(clock) >= before + 5), '/clock starved during the step'
    assert not stepping.done(), 'the step finished before it could be tested'
    # SIGTERM ends the step under way (how fast: benchmarks/node_bench.py); the timeout
    # only tells a hang from a stop
    sim.proc.send_signal(signal.SIGTERM)
    assert ros.spin_until(lambda: sim.proc.poll() is not None, STOP_TIMEOUT), 'no exit on SIGTERM'
    assert sim.proc.returncode == 0, sim.output()[-2000:]
    step_end = STEP_CHUNKS * STEP_RTF * CHUNK_PERIOD
    assert seconds(clock[-1]) < 0.5 * step_end and not stepping.done(), 'it finished the step'


def test_the_gate_holds_the_rig_until_its_consumers_get_sequence_1(ros, start_simulator):
    diagnostics = ros.collect(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
    sim = start_simulator('-p', 'wait_for_subscribers:=1', '-p', 'wait_timeout:=0.0',
                          namespace='/gated')

    def state():
        return [diagnostics_values(m)[1].get('start') for _, m in diagnostics]
    # three reports in a row while nobody listens
    assert ros.spin_until(lambda: state().count('waiting for subscribers') >= 3), sim.output()
    assert 'started' not in state(), 'the rig started with nobody listening'
    topics = [ros.collect(kind, f'/gated/lapping/{name}') for kind, name in (
        (LappingForce, 'force'), (MeshDeflection, 'deflection'), (PoincareSection, 'poincare'))]
    assert ros.spin_until(lambda: all(len(t) >= 5 for t in topics), 60.0), sim.output()
    for received in topics:
        sequences = [m.sequence for _, m in received]
        assert sequences == list(range(1, len(sequences) + 1))
    assert 'have the first chunk: starting' in sim.output()


def test_a_rig_that_waits_too_long_starts_anyway_and_says_so(ros, start_simulator):
    forces = ros.collect(LappingForce, '/impatient/lapping/force')
    # 3 s: the test's own subscription is matched by then (discovery), the other two never come
    sim = start_simulator('-p', 'wait_for_subscribers:=3', '-p', 'wait_timeout:=3.0',
                          namespace='/impatient')
    assert ros.spin_until(lambda: len(forces) >= 5, 60.0), sim.output()
    assert 'starting after 3 s without every consumer ready' in sim.output()
    # this test's subscription to force counts if discovery matched it within the 3 s
    assert re.search(r'lapping/force has [01], .*lapping/deflection has 0', sim.output())
