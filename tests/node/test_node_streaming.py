"""The free-running simulator streams every topic, without gaps, never ahead of the requested
pace."""

import subprocess

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from lapping_msgs.msg import LappingForce, MeshDeflection, PoincareSection
import numpy as np
import pytest
from rosgraph_msgs.msg import Clock

from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig
from lapping_sim.ros.node_parameters import DEFAULT_SAMPLE_RATE
from lapping_sim.ros.topics import CLOCK_QOS, DIAGNOSTICS_QOS
from node_harness import diagnostics_values
from ros_run import find_executable

RTF = 2.0
CHUNKS = 50   # chunks of 10 ms x RTF each streamed before the tests look
STEP = LappingRig(load_preset()).grid.step_seconds


def stamp(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


@pytest.fixture(scope='module')
def stream(ros, start_simulator):
    topics = dict(force=ros.collect(LappingForce, 'lapping/force'),
                  deflection=ros.collect(MeshDeflection, 'lapping/deflection'),
                  poincare=ros.collect(PoincareSection, 'lapping/poincare'),
                  clock=ros.collect(Clock, '/clock', CLOCK_QOS),
                  diagnostics=ros.collect(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS))
    sim = start_simulator('-p', f'real_time_factor:={RTF}')
    assert ros.spin_until(lambda: all(len(v) >= 3 for v in topics.values())), sim.output()
    # a second of simulated time and a /diagnostics report after it, however long they take
    assert ros.spin_until(lambda: len(topics['force']) >= CHUNKS), sim.output()
    reports = len(topics['diagnostics'])
    assert ros.spin_until(lambda: len(topics['diagnostics']) > reports), sim.output()
    assert sim.alive(), sim.output()
    return topics


def test_help_lists_parameters_topics_and_services():
    out = subprocess.run([find_executable('lapping_sim', 'simulator'), '--help'],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    for word in ('lapping/force', 'lapping/deflection', 'lapping/poincare', '/clock',
                 '/diagnostics', 'lapping/ultrasonic_amplitude', 'lapping/step', 'lapping/reset',
                 'real_time_factor', 'publish_sample_rate', 'max_amplitude', 'mesh_stiffness',
                 'preset', 'N/m'):
        assert word in out.stdout


@pytest.mark.parametrize('topic', ['force', 'deflection', 'poincare'])
def test_sequences_have_no_gaps(stream, topic):
    sequences = [m.sequence for _, m in stream[topic]]
    assert len(sequences) > 20
    assert np.all(np.diff(sequences) == 1), sequences


def test_force_and_deflection_describe_the_same_chunks(stream):
    forces = {m.sequence: m for _, m in stream['force']}
    for _, d in stream['deflection']:
        f = forces.get(d.sequence)
        if f is None:
            continue
        assert f.header == d.header and f.header.frame_id == 'mesh'
        assert len(f.force) == len(d.deflection) == len(d.deflection_rate)
        assert (f.peak_force, f.drive_side_impacts) == (d.peak_force, d.drive_side_impacts)


def test_chunks_continue_the_sample_grid(stream):
    """Sample k of a chunk is at stamp + k dt; the next chunk continues the same grid."""
    messages = [m for _, m in stream['force']]
    dt = messages[0].sample_period
    assert dt == pytest.approx(round(1 / (DEFAULT_SAMPLE_RATE * STEP)) * STEP, rel=1e-12)
    for a, b in zip(messages, messages[1:]):
        assert len(a.force) > 0
        assert stamp(b) == pytest.approx(stamp(a) + len(a.force) * dt, abs=2e-9)


def test_poincare_strobes_are_one_strobe_period_apart(stream):
    messages = [m for _, m in stream['poincare']]
    period = messages[0].strobe_period
    assert period == pytest.approx(1 / 656.25, rel=1e-12)
    times = np.concatenate([m.first_strobe_time + period * np.arange(len(m.x)) for m in messages])
    assert np.allclose(np.diff(times), period, rtol=1e-6)
    for m in messages:
        assert stamp(m) == pytest.approx(m.first_strobe_time, abs=1e-9)
        assert len(m.x) == len(m.x_dot) == len(m.deflection) == len(m.deflection_rate) > 0


def test_clock_moves_on_with_the_chunks_and_never_back(stream):
    """How closely the pace follows the requested factor: benchmarks/node_bench.py."""
    clock = np.array([m.clock.sec + m.clock.nanosec * 1e-9 for _, m in stream['clock']])
    assert np.all(np.diff(clock) >= 0) and clock[-1] > clock[0]
    last = stream['force'][-1][1]
    assert clock[0] <= stamp(last) + len(last.force) * last.sample_period


def test_diagnostics_report_health(stream):
    status, values = diagnostics_values(stream['diagnostics'][-1][1])
    assert status is not None and status.name == 'simulator: rig'
    assert status.hardware_id == 'lapping_rig'
    assert status.level in (DiagnosticStatus.OK, DiagnosticStatus.WARN)
    for key in ('real_time_factor_window', 'real_time_factor_total', 'overruns',
                'commands_taken', 'commands_superseded', 'commands_rejected', 'commands_clamped',
                'refused_parameters', 'start', 'step_chunks_owed', 'sequence',
                'ultrasonic_amplitude', 'integration'):
        assert key in values
    assert values['integration'] == 'ok'
    assert float(values['real_time_factor_requested']) == RTF
    # a slow machine lags behind the requested pace; nothing may run ahead of it
    assert 0 < float(values['real_time_factor_total']) <= 1.05 * RTF
