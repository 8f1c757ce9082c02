"""The chunk integrated ahead, without middleware: what the node takes from the worker thread
is bit for bit what integrating in place gives, and anything the chunk depends on that
changed in between (T_a, steps, decimation, state, the rig itself) discards it."""

import numpy as np

from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig
from lapping_sim.ros.nodes.simulator.chunk_ahead import ChunkAhead

N = 2000   # steps per chunk


def same(a, b):
    assert a.first_step == b.first_step and a.steps == b.steps and a.amplitude == b.amplitude
    for name in ('time', 'force', 'deflection', 'deflection_rate', 'strobe_time', 'strobe_x'):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert (a.peak_force, a.rms_force, a.drive_side_impacts, a.back_side_impacts) == \
        (b.peak_force, b.rms_force, b.drive_side_impacts, b.back_side_impacts)


def run(script, ahead=None):
    """Chunks of a script of (T_a, steps, decimation, reset before), each next one started
    ahead as the node does; and the rig at the end."""
    rig, chunks = LappingRig(load_preset()), []
    for i, (amplitude, n, decimation, reset) in enumerate(script):
        if reset:
            rig.reset()
        rig.amplitude = amplitude
        chunks.append(ahead.advance(rig, n, decimation) if ahead else rig.advance(n, decimation))
        if ahead and i + 1 < len(script):   # guesses: the T_a, steps and decimation of now
            ahead.start(rig, n, decimation)
            ahead.running.result()   # a tick period is longer than a chunk's integration
    return chunks, rig


def test_a_chunk_from_ahead_equals_the_chunk_integrated_in_place():
    script = [(10.0, N, 1, False)] * 6
    ahead = ChunkAhead()
    chunks, rig = run(script, ahead)
    reference, reference_rig = run(script)
    for a, b in zip(chunks, reference):
        same(a, b)
    assert rig.fingerprint() == reference_rig.fingerprint() and rig.state() == reference_rig.state()
    assert (ahead.taken, ahead.discarded) == (5, 0)


def test_any_change_of_what_a_chunk_depends_on_discards_it():
    script = [(10.0, N, 1, False), (10.0, N, 1, False),
              (12.5, N, 1, False),        # a command
              (12.5, N + 7, 1, False),    # another real_time_factor, or catch-up
              (12.5, N + 7, 2, False),    # another publish_sample_rate
              (12.5, N + 7, 2, True),     # a reset
              (12.5, N + 7, 2, False)]
    ahead = ChunkAhead()
    chunks, _ = run(script, ahead)
    reference, _ = run(script)
    for a, b in zip(chunks, reference):
        same(a, b)
    assert (ahead.taken, ahead.discarded) == (2, 4)


def test_another_rig_never_takes_the_chunk_even_with_equal_arrays():
    ahead, rig = ChunkAhead(), LappingRig(load_preset())
    rig.advance(N)
    ahead.start(rig, N, 1)
    other = rig.copy()   # as a rebuilt rig may be: its integrator and TE are no arrays
    assert other.fingerprint() == rig.fingerprint()
    chunk = ahead.advance(other, N, 1)
    assert (ahead.taken, ahead.discarded) == (0, 1)
    reference = LappingRig(load_preset())
    reference.advance(N)
    same(chunk, reference.advance(N))
    assert rig.steps == N   # the copy advanced in the worker, not the rig it came from


def test_at_most_one_chunk_is_in_the_worker():
    ahead, rig = ChunkAhead(), LappingRig(load_preset())
    ahead.start(rig, 200_000, 1)
    first = ahead.running
    rig.amplitude = 3.0
    ahead.advance(rig, 10, 1)   # discards the long one, which may still be running
    ahead.start(rig, 10, 1)
    assert ahead.running is first or first.done()
    first.result()
