"""Amplitude commands: the physics responds to them, bad ones are refused or clamped and
counted, a burst does not stop the node, and the dead-man switch ramps T_a to 0."""

import math
import time

from diagnostic_msgs.msg import DiagnosticArray
from lapping_msgs.msg import LappingForce
import pytest
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from lapping_sim.ros.topics import DIAGNOSTICS_QOS
from node_harness import diagnostics_values

MAX_AMPLITUDE = 30.0


@pytest.fixture(scope='module')
def rig(ros, start_simulator):
    forces = ros.collect(LappingForce, 'lapping/force')
    diagnostics = ros.collect(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
    sim = start_simulator('-p', 'real_time_factor:=1.0', '-p', f'max_amplitude:={MAX_AMPLITUDE}')
    command = ros.publisher(Float64, 'lapping/ultrasonic_amplitude')
    assert ros.spin_until(lambda: forces and diagnostics), sim.output()
    return sim, command, forces, diagnostics


def send(rig, ros, value):
    rig[1].publish(Float64(data=float(value)))


def chunks_at(ros, forces, amplitude, count, skip=5, timeout=30.0):
    """The count chunks that follow the first `skip` chunks run at amplitude."""
    start = len(forces)

    def at():
        return [m for _, m in forces[start:] if m.ultrasonic_amplitude == amplitude]
    assert ros.spin_until(lambda: len(at()) >= skip + count, timeout), (
        f'no {skip + count} chunks at {amplitude} N m')
    return at()[skip:skip + count]


def latest_diagnostics(ros, diagnostics, predicate, timeout=60.0):
    """Wait for a /diagnostics message whose simulator values satisfy predicate."""
    assert ros.spin_until(lambda: diagnostics
                          and predicate(diagnostics_values(diagnostics[-1][1])[1]),
                          timeout), diagnostics_values(diagnostics[-1][1])
    return diagnostics_values(diagnostics[-1][1])[1]


def settled_counts(ros, diagnostics):
    """The simulator's values once two /diagnostics in a row, both newer than now, agree on the
    command counts (so no earlier command is still on its way)."""
    start, keys = len(diagnostics), ('commands_taken', 'commands_superseded')

    def settled():
        last = [diagnostics_values(m)[1] for _, m in diagnostics[start:][-2:]]
        return len(last) == 2 and all(a.get(k) == b.get(k) is not None
                                      for a, b in [last] for k in keys)
    assert ros.spin_until(settled)
    return diagnostics_values(diagnostics[-1][1])[1]


def test_amplitude_moves_the_regime_as_the_physics_says(rig, ros):
    """paper-regimes: 0 N m no separation, 10 N m drive-side impacts only, 16.5 N m back-side."""
    _, _, forces, _ = rig
    send(rig, ros, 0.0)
    quiet = chunks_at(ros, forces, 0.0, 10)
    assert all(m.drive_side_impacts == 0 and m.back_side_impacts == 0 for m in quiet)

    send(rig, ros, 10.0)
    periodic = chunks_at(ros, forces, 10.0, 10)
    assert all(m.drive_side_impacts > 0 and m.back_side_impacts == 0 for m in periodic)
    assert min(m.peak_force for m in periodic) > max(m.peak_force for m in quiet)

    send(rig, ros, 16.5)
    chaotic = chunks_at(ros, forces, 16.5, 10)
    assert sum(m.back_side_impacts for m in chaotic) > 0
    assert all(m.drive_side_impacts > 0 for m in chaotic)
    send(rig, ros, 0.0)


def test_bad_commands_are_rejected_or_clamped_and_counted(rig, ros):
    sim, _, forces, diagnostics = rig
    before = latest_diagnostics(ros, diagnostics, lambda v: 'commands_rejected' in v)
    rejected = int(before['commands_rejected'])
    for value in (math.nan, math.inf, -math.inf, -1.0):
        send(rig, ros, value)
        # one at a time: a command still queued when the next one comes is superseded, unjudged
        rejected += 1
        latest_diagnostics(ros, diagnostics,
                           lambda v, rejected=rejected: int(v['commands_rejected']) >= rejected)
    send(rig, ros, 1e9)
    clamped = chunks_at(ros, forces, MAX_AMPLITUDE, 1, skip=0)
    assert clamped[0].ultrasonic_amplitude == MAX_AMPLITUDE
    after = latest_diagnostics(
        ros, diagnostics,
        lambda v: int(v['commands_rejected']) >= int(before['commands_rejected']) + 4
        and int(v['commands_clamped']) >= int(before['commands_clamped']) + 1)
    assert after['integration'] == 'ok'
    # one summary line per diagnostics period, not one per bad command
    assert ros.spin_until(lambda: 'rejected (not finite and >= 0)' in sim.output())
    assert 'clamped to max_amplitude' in sim.output()
    send(rig, ros, 0.0)
    chunks_at(ros, forces, 0.0, 1, skip=0)


def test_a_burst_of_ten_thousand_commands_leaves_the_node_publishing(rig, ros):
    sim, command, forces, diagnostics = rig
    before = settled_counts(ros, diagnostics)
    values = (5.0, math.nan, -1.0, 1e9, 12.0)
    start = time.monotonic()
    for i in range(10_000):
        command.publish(Float64(data=values[i % len(values)]))
        # paced to at most 10,000 a second (the rate: benchmarks/command_flood.py)
        if i % 100 == 99:
            ros.executor.spin_once(timeout_sec=0.0)
            time.sleep(max(0.0, start + (i + 1) / 10_000 - time.monotonic()))
    send(rig, ros, 7.0)
    assert sim.alive(), sim.output()
    later = chunks_at(ros, forces, 7.0, 5, skip=0)
    sequences = [m.sequence for m in later]
    assert sequences == list(range(sequences[0], sequences[0] + 5))
    def accounted(v):   # every command either taken or superseded in the keep-last queue
        return sum(int(v[k]) - int(before[k]) for k in ('commands_taken', 'commands_superseded'))
    after = latest_diagnostics(ros, diagnostics, lambda v: accounted(v) >= 10_001)
    assert accounted(after) == 10_001, after
    # per chunk, not per message
    assert int(after['commands_taken']) - int(before['commands_taken']) < 5_000
    assert int(after['commands_rejected']) > int(before['commands_rejected'])
    assert int(after['commands_clamped']) > int(before['commands_clamped'])
    assert sim.alive()


def test_command_timeout_ramps_the_amplitude_to_zero(rig, ros):
    sim, _, forces, _ = rig
    assert all(r.successful for r in ros.set_parameters(
        sim.node_name, command_timeout=0.3, timeout_ramp_time=0.3))
    try:
        send(rig, ros, 8.0)
        chunks_at(ros, forces, 8.0, 1, skip=0)
        start = len(forces)
        assert ros.spin_until(lambda: any(m.ultrasonic_amplitude == 0.0 for _, m in forces[start:]))
        ramp = [m.ultrasonic_amplitude for _, m in forces[start:]]
        assert all(b <= a for a, b in zip(ramp, ramp[1:]))
        assert any(0.0 < a < 8.0 for a in ramp), 'no ramp: amplitude dropped at once'
        assert ros.get_parameters(sim.node_name, 'ultrasonic_amplitude') == [0.0]
        assert 'ramping T_a to 0' in sim.output()
    finally:
        assert all(r.successful for r in ros.set_parameters(sim.node_name, command_timeout=0.0))


def test_the_amplitude_parameter_reads_back_the_amplitude_in_force(rig, ros):
    sim, _, forces, _ = rig
    send(rig, ros, 7.0)
    chunks_at(ros, forces, 7.0, 1, skip=0)   # the first chunk at 7 N m: read back already
    assert ros.get_parameters(sim.node_name, 'ultrasonic_amplitude') == [7.0]
    assert ros.call(Trigger, 'lapping/reset').success   # back to the start-up T_a
    assert ros.get_parameters(sim.node_name, 'ultrasonic_amplitude') == [0.0]
    assert ros.set_parameters(sim.node_name, ultrasonic_amplitude=3.0)[0].successful
    chunks_at(ros, forces, 3.0, 1, skip=0)
    assert ros.get_parameters(sim.node_name, 'ultrasonic_amplitude') == [3.0]
    send(rig, ros, 0.0)
    chunks_at(ros, forces, 0.0, 1, skip=0)
