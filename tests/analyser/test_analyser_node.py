"""The analyser node on the live rig: simulator and analyser in their own processes, real DDS."""

import signal

import pytest
from lapping_msgs.msg import RegimeClassification
from lapping_msgs.srv import Step
from std_msgs.msg import Float64

from lapping_sim.ros.topics import COMMAND_QOS, REGIME_QOS
from ros_run import Probe, domain_for, start_node

DOMAIN_ID = domain_for('analyser')
CHUNKS_PER_VERDICT = 50          # 0.5 s of simulated time at the default chunk: one refresh slot


@pytest.fixture
def rig(tmp_path):
    procs = []
    for exe, args in (('simulator', ['-p', 'lockstep:=true', '-p', 'publish_sample_rate:=100000.0']),
                      ('analyser', [])):
        with open(tmp_path / f'{exe}.log', 'w') as log:
            procs.append(start_node(exe, log, *args, domain_id=DOMAIN_ID))
    probe = Probe('analyser_test', DOMAIN_ID)
    verdicts = []
    probe.node.create_subscription(RegimeClassification, 'lapping/regime', verdicts.append,
                                   REGIME_QOS)
    yield probe, verdicts, procs
    for proc in procs:
        assert proc.poll() is None, f'{proc.args[0]} died'
        proc.send_signal(signal.SIGINT)
        proc.wait(15)
    probe.close()


def test_live_verdicts_follow_the_route_to_chaos(rig):
    probe, verdicts, _ = rig
    node = probe.node
    step = node.create_client(Step, 'lapping/step')
    command = node.create_publisher(Float64, 'lapping/ultrasonic_amplitude', COMMAND_QOS)
    assert probe.spin_until(lambda: step.service_is_ready() and command.get_subscription_count()
                            and node.count_publishers('lapping/regime'))
    assert probe.spin_until(lambda: node.count_subscribers('lapping/poincare') >= 1)
    # the graph lists a subscription before the publisher may deliver to it: a lost discovery
    # message is repaired at Fast DDS's next heartbeat (3 s)
    probe.spin_for(3.5)
    final, first = {}, {}
    for amplitude in (0.0, 10.0, 16.5):
        command.publish(Float64(data=amplitude))
        probe.executor.spin_once(timeout_sec=0.5)
        for _ in range(5):       # 2.5 s of simulated time, one verdict per half second
            before, chunks = len(verdicts), CHUNKS_PER_VERDICT
            # a verdict at boundary T comes once a chunk starting after T has arrived
            while True:
                future = step.call_async(Step.Request(chunks=chunks))
                assert probe.spin_until(future.done) and future.result().success
                if probe.spin_until(lambda: len(verdicts) > before, timeout=0.3):
                    break
                chunks = 1
            first.setdefault(amplitude, verdicts[-1])
        final[amplitude] = verdicts[-1]
    assert final[0.0].regime == RegimeClassification.REGIME_NO_SEPARATION
    assert final[10.0].regime == RegimeClassification.REGIME_PERIODIC_IMPACTS
    assert final[10.0].period == 1
    assert final[10.0].contact_type == RegimeClassification.CONTACT_SINGLE_SIDED
    assert final[16.5].regime == RegimeClassification.REGIME_CHAOTIC
    assert final[16.5].contact_type == RegimeClassification.CONTACT_DOUBLE_SIDED
    assert final[16.5].ultrasonic_amplitude == 16.5
    # each first verdict after a change saw only post-change, post-transient data
    for amplitude, verdict in first.items():
        assert verdict.ultrasonic_amplitude == amplitude
        assert 0 < verdict.window_length < 0.5
