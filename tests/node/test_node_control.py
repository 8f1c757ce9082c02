"""Pause, step, resume, reset, preset selection and run-time parameter changes."""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from lapping_msgs.msg import LappingForce
from lapping_msgs.srv import Step
import numpy as np
import pytest
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig
from lapping_sim.ros.node_parameters import DEFAULT_SAMPLE_RATE
from lapping_sim.ros.topics import CLOCK_QOS, DIAGNOSTICS_QOS
from node_harness import Simulator, diagnostics_values

CHUNK_PERIOD, RTF = 0.01, 1.0


def seconds(t):
    return t.sec + t.nanosec * 1e-9


def stamp(msg):
    return seconds(msg.header.stamp)


@pytest.fixture(scope='module')
def rig(ros, start_simulator):
    """A free-running node on the paper-table preset, with one rig parameter overridden."""
    forces = ros.collect(LappingForce, 'lapping/force')
    clock = ros.collect(Clock, '/clock', CLOCK_QOS)
    diagnostics = ros.collect(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
    # real_time_factor given as an integer on the command line: taken as the float 1.0
    sim = start_simulator('-p', 'preset:=paper-table', '-p', 'teeth_1:=30',
                          '-p', f'chunk_period:={CHUNK_PERIOD}', '-p', 'real_time_factor:=1',
                          '-p', 'diagnostics_period:=0.1')
    assert ros.spin_until(lambda: len(forces) > 3 and clock), sim.output()
    return sim, forces, clock, diagnostics


def sim_time_now(ros, clock):
    start = len(clock)
    assert ros.spin_until(lambda: len(clock) > start + 1)
    return seconds(clock[-1][1].clock)


def reports_after(ros, diagnostics, count):
    """The simulator's values in the next count /diagnostics reports."""
    start = len(diagnostics)
    assert ros.spin_until(lambda: len(diagnostics) >= start + count), 'no /diagnostics'
    return [diagnostics_values(m)[1] for _, m in diagnostics[start:start + count]]


def published_all(ros, forces, diagnostics, predicate):
    """The sequence the simulator reports in its first /diagnostics from now on whose values
    satisfy predicate, once every chunk up to it has come here. (A report may arrive after
    a service's reply that it came before: the predicate tells.)"""
    start = len(diagnostics)

    def sequence():
        return next((int(v['sequence']) for v in (diagnostics_values(m)[1]
                                                  for _, m in diagnostics[start:])
                     if predicate(v)), None)
    assert ros.spin_until(lambda: sequence() is not None), 'no such /diagnostics'
    assert ros.spin_until(lambda: forces and forces[-1][1].sequence >= sequence())
    return sequence()


def pause(ros, forces, diagnostics):
    """Pause; the sequence of the last chunk, which has come here."""
    assert ros.call(Trigger, 'lapping/pause').success
    return published_all(ros, forces, diagnostics, lambda v: v['paused'] == 'True')


def test_preset_values_are_defaults_and_overrides_win(rig, ros):
    sim = rig[0]
    preset, mesh_frequency, teeth_1, j1 = ros.get_parameters(
        sim.node_name, 'preset', 'mesh_frequency', 'teeth_1', 'j1')
    table = load_preset('paper-table')
    assert (preset, mesh_frequency, j1) == ('paper-table', table.mesh_frequency, table.j1)
    assert teeth_1 == 30


def test_pause_stops_simulated_time_and_step_advances_exact_chunks(rig, ros):
    sim, forces, clock, diagnostics = rig
    paused_at = pause(ros, forces, diagnostics)
    count, t_paused = len(forces), sim_time_now(ros, clock)
    later = reports_after(ros, diagnostics, 3)   # three reports while paused
    assert {(v['paused'], v['sequence']) for v in later} == {('True', str(paused_at))}
    assert len(forces) == count, 'chunks published while paused'
    assert sim_time_now(ros, clock) == t_paused, '/clock moved while paused'
    last = forces[-1][1]

    reply = ros.call(Step, 'lapping/step', Step.Request(chunks=5))
    assert reply.success
    assert ros.spin_until(lambda: len(forces) >= count + 5)
    assert published_all(ros, forces, diagnostics,   # and no more
                         lambda v: int(v['sequence']) >= last.sequence + 5) == last.sequence + 5
    stepped = [m for _, m in forces[count:]]
    assert [m.sequence for m in stepped] == list(range(last.sequence + 1, last.sequence + 6))
    assert reply.sequence == last.sequence + 5
    rig_grid = LappingRig(load_preset('paper-table', teeth_1=30)).grid
    steps = RTF * CHUNK_PERIOD / rig_grid.step_seconds
    step_seconds = CHUNK_PERIOD * RTF / steps
    assert seconds(reply.sim_time) - t_paused == pytest.approx(5 * CHUNK_PERIOD * RTF,
                                                               abs=1.01 * step_seconds)
    assert sim_time_now(ros, clock) == pytest.approx(seconds(reply.sim_time), abs=1e-9)

    assert ros.call(Trigger, 'lapping/resume').success
    refused = ros.call(Step, 'lapping/step', Step.Request(chunks=1))
    assert not refused.success and 'pause' in refused.message
    t_resumed = sim_time_now(ros, clock)
    assert ros.spin_until(lambda: seconds(clock[-1][1].clock) > t_resumed + 0.2 * RTF), \
        '/clock did not move on after resume'


def test_reset_returns_to_the_initial_condition(rig, ros):
    sim, forces, clock, diagnostics = rig
    pause(ros, forces, diagnostics)
    assert ros.call(Trigger, 'lapping/reset').success
    assert ros.spin_until(lambda: seconds(clock[-1][1].clock) == 0.0)
    count = len(forces)
    assert ros.call(Step, 'lapping/step', Step.Request(chunks=2)).success
    assert ros.spin_until(lambda: len(forces) >= count + 2)
    fresh = LappingRig(load_preset('paper-table', teeth_1=30))
    decimation = fresh.decimation_for(DEFAULT_SAMPLE_RATE)
    carry = 0.0
    for _, message in forces[count:count + 2]:
        carry += 1 * RTF * CHUNK_PERIOD / fresh.grid.step_seconds
        n = round(carry)
        carry -= n
        chunk = fresh.advance(n, decimation)
        assert stamp(message) == pytest.approx(chunk.time[0], abs=1e-9)
        np.testing.assert_allclose(message.force, chunk.force, rtol=1e-12, atol=1e-9)
    assert ros.call(Trigger, 'lapping/resume').success


@pytest.mark.parametrize('name, value', [
    ('backlash', -1.0),                 # outside the descriptor's range
    ('backlash', 0.0),                  # the range is open at 0: the core refuses it
    ('integrator', 'euler'),            # not one of exact, rk4 (any mesh frequency is valid now)
    ('te_kind', 'square'),
    ('publish_sample_rate', 1e8),       # above its range
    ('ultrasonic_amplitude', 31.0),     # above max_amplitude
    ('real_time_factor', 0.0),
    ('backlash', 1e-300),               # degenerate: the equation is not well scaled
    ('damping_ratoi', 0.5),             # a typo
    ('damping_ratio', 'high'),          # a wrong type
])
def test_a_bad_parameter_is_refused_naming_it_and_the_node_runs_on(rig, ros, name, value):
    sim, forces, _, _ = rig
    known = name != 'damping_ratoi'
    old = ros.get_parameters(sim.node_name, name)[0] if known else None
    result = ros.set_parameters(sim.node_name, **{name: value})[0]
    assert not result.successful
    assert f"'{name}'" in result.reason, result.reason
    if known:
        assert ros.get_parameters(sim.node_name, name)[0] == old
    count = len(forces)
    assert ros.spin_until(lambda: len(forces) > count + 2), 'the node stopped publishing'
    assert sim.alive()
    assert all(np.isfinite([m.peak_force, m.rms_force, m.min_deflection, m.max_deflection]).all()
               and np.isfinite(m.force).all() for _, m in forces)


def test_a_valid_physical_change_rebuilds_the_rig_at_the_current_state(rig, ros):
    sim, forces, _, _ = rig
    results = ros.set_parameters(sim.node_name, damping_ratio=0.05, real_time_factor=2)
    assert all(r.successful for r in results), results
    count = len(forces)
    assert ros.spin_until(lambda: len(forces) > count + 5)
    messages = [m for _, m in forces[count - 2:]]
    for a, b in zip(messages, messages[1:]):   # the sample grid and the time base go on
        assert stamp(b) == pytest.approx(stamp(a) + len(a.force) * a.sample_period, abs=2e-9)
    assert ros.get_parameters(sim.node_name, 'damping_ratio', 'real_time_factor') == [0.05, 2.0]
    assert 'rig rebuilt' in sim.output()


def test_a_factor_it_cannot_sustain_is_reported_not_hidden(rig, ros):
    sim, forces, _, diagnostics = rig
    start = len(diagnostics)
    assert ros.set_parameters(sim.node_name, real_time_factor=150.0)[0].successful
    try:
        def warned():
            return any(diagnostics_values(m)[0].level == DiagnosticStatus.WARN
                       and 'cannot keep up' in diagnostics_values(m)[0].message
                       for _, m in diagnostics[start:])
        assert ros.spin_until(warned)
        assert 'cannot keep up' in sim.output()
    finally:
        assert ros.set_parameters(sim.node_name, real_time_factor=RTF)[0].successful
    count = len(forces)
    assert ros.spin_until(lambda: len(forces) > count + 5)


@pytest.mark.parametrize('args, named', [
    (('-p', 'backlash:=0.0'), 'backlash'),
    (('-p', 'preset:=no-such-preset'), 'no-such-preset'),
    (('-p', 'teeth_1:=0'), 'teeth_1'),
])
def test_bad_start_up_parameters_stop_the_node_with_a_reason(tmp_path, args, named):
    sim = Simulator(tmp_path / 'simulator.log', *args)
    try:
        sim.proc.wait(60)
    finally:
        sim.stop()
    assert sim.proc.returncode == 2, sim.output()
    assert named in sim.output()
    assert 'Traceback' not in sim.output()


def test_parameters_carry_descriptors_from_the_core(rig, ros):
    client = ros._client(rig[0].node_name)
    future = client.describe_parameters(['backlash', 'teeth_1', 'te_kind', 'preset'])
    assert ros.spin_until(future.done, 30.0)
    backlash, teeth, te_kind, preset = future.result().descriptors
    assert '[m]' in backlash.description and 'backlash' in backlash.description
    assert (backlash.floating_point_range[0].from_value,
            backlash.floating_point_range[0].to_value) == (0.0, 0.1)
    assert (teeth.integer_range[0].from_value, teeth.integer_range[0].to_value) == (1, 500)
    assert 'parabolic' in te_kind.additional_constraints
    assert preset.read_only
