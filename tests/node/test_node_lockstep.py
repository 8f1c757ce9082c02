"""Lockstep: the published data equal the offline core's, bit for bit, in every run."""

import os

from diagnostic_msgs.msg import DiagnosticArray
from lapping_msgs.msg import LappingForce, MeshDeflection, PoincareSection
from lapping_msgs.srv import Step
import numpy as np
import pytest

from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig
from lapping_sim.ros.topics import DIAGNOSTICS_QOS
from node_harness import diagnostics_values
from ros_run import find_package_prefix

CHUNK_PERIOD, RTF, RATE = 0.01, 0.2, 50000.0   # 2 ms of simulated time per chunk
# (chunks to step, amplitude set through the ultrasonic_amplitude parameter before them)
SCRIPT = ((3, None), (2, 10.0), (5, None), (4, 16.5), (1, 0.0))


def run(ros, start_simulator, namespace, *extra):
    topics = dict(force=ros.collect(LappingForce, f'{namespace}/lapping/force'),
                  deflection=ros.collect(MeshDeflection, f'{namespace}/lapping/deflection'),
                  poincare=ros.collect(PoincareSection, f'{namespace}/lapping/poincare'))
    diagnostics = ros.collect(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
    sim = start_simulator('-p', 'lockstep:=true', '-p', f'chunk_period:={CHUNK_PERIOD}',
                          '-p', f'real_time_factor:={RTF}', '-p', f'publish_sample_rate:={RATE}',
                          '-p', 'wait_for_subscribers:=1', '-p', 'diagnostics_period:=0.1',
                          *extra, namespace=namespace)
    # no waiting here: the simulator's start gate holds the first step until this test's
    # subscriptions have acknowledged its first chunk
    replies = []
    for chunks, amplitude in SCRIPT:
        if amplitude is not None:
            assert ros.set_parameters(sim.node_name, ultrasonic_amplitude=amplitude)[0].successful
        replies.append(ros.call(Step, f'{namespace}/lapping/step', Step.Request(chunks=chunks)))
    total = sum(c for c, _ in SCRIPT)
    assert ros.spin_until(lambda: len(topics['force']) == total
                          and len(topics['deflection']) == total), sim.output()
    # nothing else may come, the rig advancing only when stepped: the simulators of this
    # module, idle by now, say in report after report that they published no more
    start = len(diagnostics)

    def published():
        return [int(diagnostics_values(m)[1]['sequence']) for _, m in diagnostics[start:]]
    assert ros.spin_until(lambda: published().count(total) >= 5), published()
    assert max(published()) == total and len(topics['force']) == total
    return {k: [m for _, m in v] for k, v in topics.items()}, replies


@pytest.fixture(scope='module')
def runs(ros, start_simulator):
    """Two runs side by side; the second configured from the installed preset file instead."""
    config = os.path.join(find_package_prefix('lapping_sim'), 'share', 'lapping_sim', 'config',
                          'paper-regimes.yaml')
    return (run(ros, start_simulator, '/run_a'),
            run(ros, start_simulator, '/run_b', '--params-file', config))


def offline():
    """The same amplitude history and chunking through the core, without ROS."""
    rig = LappingRig(load_preset(), RATE)   # as the node builds it: the step serves RATE
    decimation = round(1 / (RATE * rig.grid.step_seconds))
    carry, chunks = 0.0, []
    for count, amplitude in SCRIPT:
        if amplitude is not None:
            rig.amplitude = amplitude
        for _ in range(count):
            carry += 1 * RTF * CHUNK_PERIOD / rig.grid.step_seconds
            n = round(carry)
            carry -= n
            chunks.append(rig.advance(n, decimation))
    return rig, chunks


def stamp(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def test_step_replies_report_time_and_sequence(runs):
    rig, _ = offline()
    _, replies = runs[0]
    assert all(r.success for r in replies)
    assert [r.sequence for r in replies] == list(np.cumsum([c for c, _ in SCRIPT]))
    last = replies[-1].sim_time
    assert last.sec + last.nanosec * 1e-9 == pytest.approx(rig.time, abs=1e-9)


def test_published_samples_equal_the_offline_core(runs):
    data, _ = runs[0]
    _, chunks = offline()
    assert [m.sequence for m in data['force']] == list(range(1, len(chunks) + 1))
    scale = max(abs(c.force).max() for c in chunks)
    for f, d, c in zip(data['force'], data['deflection'], chunks):
        assert f.ultrasonic_amplitude == c.amplitude
        assert stamp(f) == pytest.approx(c.time[0], abs=1e-9)
        np.testing.assert_allclose(f.force, c.force, rtol=1e-12, atol=1e-12 * scale)
        np.testing.assert_allclose(d.deflection, c.deflection, rtol=1e-12, atol=1e-20)
        np.testing.assert_allclose(d.deflection_rate, c.deflection_rate, rtol=1e-12, atol=1e-15)
        assert (f.drive_side_impacts, f.back_side_impacts) == (c.drive_side_impacts,
                                                             c.back_side_impacts)
        assert f.peak_force == pytest.approx(c.peak_force, rel=1e-12)
        assert f.rms_force == pytest.approx(c.rms_force, rel=1e-12)
        assert (d.min_deflection, d.max_deflection) == pytest.approx(
            (c.min_deflection, c.max_deflection), rel=1e-12)
    strobes = np.concatenate([m.x for m in data['poincare']])
    np.testing.assert_allclose(strobes, np.concatenate([c.strobe_x for c in chunks]), rtol=1e-12)
    amplitudes = {c.amplitude for c in chunks}
    assert amplitudes == {0.0, 10.0, 16.5}
    assert any(c.back_side_impacts for c in chunks), 'the script should reach back-side impacts'


def test_two_runs_stepped_identically_publish_identical_data(runs):
    (a, replies_a), (b, replies_b) = runs
    assert [(r.sim_time, r.sequence) for r in replies_a] == [(r.sim_time, r.sequence)
                                                              for r in replies_b]
    for topic in ('force', 'deflection', 'poincare'):
        assert len(a[topic]) == len(b[topic]) > 0
        for ma, mb in zip(a[topic], b[topic]):
            assert ma == mb, topic
