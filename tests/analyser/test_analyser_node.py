"""The analyser node on the live rig: simulator and analyser in their own processes, real DDS."""

import os
import signal
import subprocess

import pytest
import rclpy
from lapping_msgs.msg import RegimeClassification
from lapping_msgs.srv import Step
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import Float64

from lapping_sim.ros import qos
from ros_run import find_executable, domain_for

DOMAIN_ID = domain_for('analyser')
CHUNKS_PER_VERDICT = 50          # 0.5 s of simulated time at the default chunk: one refresh slot


@pytest.fixture
def rig(tmp_path):
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN_ID), PYTHONUNBUFFERED='1')
    procs = [subprocess.Popen([find_executable('lapping_sim', exe), '--ros-args', *args],
                              env=env, stdout=open(tmp_path / f'{exe}.log', 'w'),
                              stderr=subprocess.STDOUT)
             for exe, args in (('simulator', ['-p', 'lockstep:=true',
                                              '-p', 'publish_sample_rate:=100000.0']),
                               ('analyser', []))]
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=DOMAIN_ID)
    node = rclpy.create_node('analyser_test', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    verdicts = []
    node.create_subscription(RegimeClassification, 'lapping/regime', verdicts.append, qos.REGIME)
    yield node, executor, verdicts, procs
    for proc in procs:
        assert proc.poll() is None, f'{proc.args[0]} died'
        proc.send_signal(signal.SIGINT)
        proc.wait(15)
    node.destroy_node()
    rclpy.shutdown(context=context)


def spin_until(executor, predicate, timeout=60.0):
    import time
    end = time.monotonic() + timeout
    while not predicate() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    return predicate()


def test_live_verdicts_follow_the_route_to_chaos(rig):
    node, executor, verdicts, _ = rig
    step = node.create_client(Step, 'lapping/step')
    command = node.create_publisher(Float64, 'lapping/ultrasonic_amplitude', qos.COMMAND)
    assert spin_until(executor, lambda: step.service_is_ready() and command.get_subscription_count()
                      and node.count_publishers('lapping/regime'))
    assert spin_until(executor, lambda: node.count_subscribers('lapping/poincare') >= 1)
    # the graph lists a subscription before the publisher may deliver to it: a lost discovery
    # message is repaired at Fast DDS's next heartbeat (3 s)
    spin_until(executor, lambda: False, timeout=3.5)
    final, first = {}, {}
    for amplitude in (0.0, 10.0, 16.5):
        command.publish(Float64(data=amplitude))
        executor.spin_once(timeout_sec=0.5)
        for _ in range(5):       # 2.5 s of simulated time, one verdict per half second
            before, chunks = len(verdicts), CHUNKS_PER_VERDICT
            # a verdict at boundary T comes once a chunk starting after T has arrived
            while True:
                future = step.call_async(Step.Request(chunks=chunks))
                assert spin_until(executor, future.done) and future.result().success
                if spin_until(executor, lambda: len(verdicts) > before, timeout=0.3):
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
