"""The chunk integrated ahead, over DDS: with integrate_ahead on (the default) a command sent
between two ticks is in the very next chunk, sequence numbers run on without a gap, and
the published samples are the offline core's, bit for bit, at the T_a each chunk reports."""

import signal

from diagnostic_msgs.msg import DiagnosticArray
from lapping_msgs.msg import LappingForce, MeshDeflection, PoincareSection
import numpy as np
from std_msgs.msg import Float64

from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig
from lapping_sim.ros.node_parameters import DEFAULT_SAMPLE_RATE
from lapping_sim.ros.topics import DIAGNOSTICS_QOS
from node_harness import diagnostics_values

# a long tick, so that a command sent as a chunk arrives lands well before the next tick
CHUNK_PERIOD, RTF = 0.25, 0.2
# T_a commanded after each received chunk (None: no command; repeats change nothing)
SCRIPT = (None, 4.0, None, None, 4.0, 9.5, None, 0.0, 0.0, 12.0, None, None)


def test_commands_apply_at_the_next_chunk_and_the_data_are_the_cores(ros, start_simulator):
    force = ros.collect(LappingForce, '/ahead/lapping/force')
    deflection = ros.collect(MeshDeflection, '/ahead/lapping/deflection')
    ros.collect(PoincareSection, '/ahead/lapping/poincare')   # the start gate waits for it too
    diagnostics = ros.collect(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
    sim = start_simulator('-p', f'chunk_period:={CHUNK_PERIOD}', '-p', f'real_time_factor:={RTF}',
                          '-p', 'wait_for_subscribers:=1', '-p', 'diagnostics_period:=0.5',
                          namespace='/ahead')
    command = ros.publisher(Float64, '/ahead/lapping/ultrasonic_amplitude')
    assert ros.spin_until(lambda: len(force) >= 2), sim.output()
    expected = {}   # chunk sequence -> the T_a it must carry
    for value in SCRIPT:
        last = force[-1][1].sequence
        if value is not None:
            command.publish(Float64(data=value))
            expected[last + 1] = value
        assert ros.spin_until(lambda last=last: force[-1][1].sequence > last), sim.output()
    assert ros.spin_until(lambda: len(deflection) >= len(force)
                          and deflection[len(force) - 1][1].sequence == force[-1][1].sequence, 10.0)
    reports = len(diagnostics)   # one more, counting every chunk published
    assert ros.spin_until(lambda: len(diagnostics) > reports), 'no /diagnostics'
    assert sim.stop(signal.SIGTERM) == 0, sim.output()[-3000:]

    messages = [m for _, m in force]
    assert [m.sequence for m in messages] == list(range(1, len(messages) + 1))
    by_sequence = {m.sequence: m for m in messages}
    for sequence, value in expected.items():
        assert by_sequence[sequence].ultrasonic_amplitude == value, (sequence, value)

    rig = LappingRig(load_preset(), DEFAULT_SAMPLE_RATE)   # the node's rig: decimation 1
    assert rig.decimation_for(DEFAULT_SAMPLE_RATE) == 1
    for m, (_, d) in zip(messages, deflection):
        rig.amplitude = m.ultrasonic_amplitude
        c = rig.advance(len(m.force))
        assert np.array_equal(np.array(m.force), c.force), m.sequence
        assert d.sequence == m.sequence and np.array_equal(np.array(d.deflection), c.deflection)
        assert m.peak_force == c.peak_force and m.rms_force == c.rms_force

    _, values = diagnostics_values(diagnostics[-1][1])
    taken, discarded = int(values['chunks_taken_ahead']), int(values['chunks_discarded_ahead'])
    # every change of T_a discards the chunk ahead; most chunks with none come from ahead
    changes = sum(1 for s, v in expected.items() if by_sequence[s - 1].ultrasonic_amplitude != v)
    assert discarded >= changes >= 4 and taken >= len(messages) // 2, (taken, discarded)
