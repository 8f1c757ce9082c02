"""The controller loop's bookkeeping without middleware: schedule, gate, force log, decisions."""

import itertools
import math
from types import SimpleNamespace

import pytest

from lapping_sim.analysis.classify import (
    REGIME_CHAOTIC,
    REGIME_INSUFFICIENT_DATA,
    REGIME_PERIODIC_IMPACTS,
)
from lapping_sim.analysis.rig_stream import RigStream
from lapping_sim.control.loop import (
    DONE,
    PROBE,
    STEP,
    ChunkForce,
    ControlLoop,
    ForceLog,
    LockstepGate,
    RefreshSchedule,
)
from lapping_sim.control.search import AmplitudeSearch, SearchSettings

CHUNK = 0.01


class CountingAnalyser:
    """Stands in for the Analyser: counts classify() calls."""

    def __init__(self):
        self.verdicts = 0

    def add(self, chunk):
        pass

    def classify(self):
        self.verdicts += 1
        return self.verdicts


def stamp_of(seconds):
    sec, nanosec = divmod(round(seconds * 1e9), 10**9)
    return SimpleNamespace(sec=sec, nanosec=nanosec)


def messages(sequence, start):
    """LappingForce, MeshDeflection and PoincareSection look-alikes of one chunk."""
    header = SimpleNamespace(stamp=stamp_of(start))
    common = dict(header=header, sequence=sequence, sample_period=1e-5, ultrasonic_amplitude=1.0,
                  peak_force=1.0, rms_force=1.0, min_deflection=0.0, max_deflection=1e-5,
                  drive_side_impacts=0, back_side_impacts=0)
    return (SimpleNamespace(force=[1.0] * 10, **common),
            SimpleNamespace(deflection=[1e-6] * 10, deflection_rate=[0.0] * 10, **common),
            SimpleNamespace(sequence=sequence, strobe_period=1 / 656.25,
                            first_strobe_time=start + 0.0003, x=[1.0], x_dot=[0.0]))


def chunk_starts(n, offset=9.999e-06):
    """Starts of n chunks as the simulator makes them: whole steps, fraction carried."""
    step, carry, steps, starts = 1 / 2.1e6 * 0.7, 0.0, 0, []
    for _ in range(n):
        starts.append(offset + steps * step)
        carry += CHUNK / step
        steps += round(carry)
        carry -= round(carry)
    return starts


@pytest.mark.parametrize('period', [0.5, 0.25, 0.1])
def test_the_schedule_owes_a_verdict_exactly_where_the_analyser_publishes_one(period):
    starts = chunk_starts(400) + chunk_starts(120, offset=2e-5)   # and a reset
    analyser = CountingAnalyser()
    stream, schedule = RigStream(analyser, period), RefreshSchedule(period)
    for sequence, start in enumerate(starts, 1):
        force, deflection, poincare = messages(sequence, start)
        before = analyser.verdicts
        for handler, message in ((stream.poincare, poincare), (stream.force, force),
                                 (stream.deflection, deflection)):
            handler(message)
        due = schedule.add(force.header.stamp.sec + force.header.stamp.nanosec * 1e-9)
        assert (due is not None) == (analyser.verdicts > before), f'chunk at {start:.9f} s'
        assert analyser.verdicts - before <= 1


def test_batches_never_step_past_a_boundary_but_on_their_last_chunk():
    starts, gate, i, crossings = chunk_starts(2000), LockstepGate(0.5), 0, 0
    while i < len(starts) - 60:
        batch = gate.batch(50)
        for k in range(batch):
            i += 1
            if gate.schedule.add(starts[i - 1]) is not None:
                assert k == batch - 1, f'boundary crossed inside a batch at chunk {i}'
                crossings += 1
    assert crossings == math.floor(starts[i - 1] / 0.5)


def test_the_gate_waits_for_the_due_verdict_in_any_arrival_order():
    verdict = SimpleNamespace(name='due')
    stale = SimpleNamespace(name='stale')
    events = ['stepped', 'chunk', 'verdict']
    for order in itertools.permutations(events):
        gate = LockstepGate(0.5)
        gate.verdict(0.2, stale)                     # latched from some earlier run
        for sequence, start in enumerate(chunk_starts(50), 1):
            assert gate.chunk(sequence, start) is None
        answers = []
        for event in order:
            if event == 'stepped':
                answers.append(gate.stepped(51))
            elif event == 'chunk':
                answers.append(gate.chunk(51, 0.5000075))
            else:
                answers.append(gate.verdict(0.50009, verdict))
        assert answers[:2] == [None, None], order
        assert answers[2] == [(0.50009, verdict)], order
        assert gate.stepped(52) is None and gate.chunk(52, 0.51) == [], 'steps on, nothing due'


def test_two_verdicts_due_in_one_step_is_an_error():
    gate = LockstepGate(0.5)
    gate.chunk(1, 0.0)
    gate.chunk(2, 0.5)
    with pytest.raises(RuntimeError, match='due in one step'):
        gate.chunk(3, 1.0)


def test_force_summary_over_a_window_at_one_amplitude():
    log = ForceLog(capacity=5)
    for k in range(8):
        log.add(ChunkForce(k * CHUNK, 2.0 if k < 4 else 3.0, 10.0 + k, 3.0 + (k % 2),
                           k, 1))
    assert len(log.chunks) == 5
    s = log.summary(3.0, 0.045, 0.065)
    assert s.chunks == 2 and s.peak_force == 16.0 and s.impacts == 5 + 6 + 2
    assert s.rms_force == pytest.approx(math.sqrt((4.0 ** 2 + 3.0 ** 2) / 2))
    assert log.summary(7.0).chunks == 0 and math.isnan(log.summary(7.0).peak_force)


def verdict(amplitude, regime, end, window=0.41):
    return SimpleNamespace(ultrasonic_amplitude=amplitude, regime=regime, window_length=window,
                           regime_name={REGIME_PERIODIC_IMPACTS: 'periodic impacts',
                                        REGIME_CHAOTIC: 'chaotic'}.get(regime, 'transient'))


def force(sequence, amplitude):
    return SimpleNamespace(sequence=sequence, ultrasonic_amplitude=amplitude, peak_force=500.0,
                           rms_force=190.0, drive_side_impacts=20, back_side_impacts=0)


def test_the_loop_in_lockstep_steps_until_the_probe_is_decided():
    lines = []
    loop = ControlLoop(AmplitudeSearch(SearchSettings(start_amplitude=11.0, coarse_step=1.0,
                                                      tolerance=1.0)), log=lines.append)
    starts, sequence = chunk_starts(400), 0

    def step_to_boundary(amplitude):
        nonlocal sequence
        for _ in range(loop.batch(50)):
            sequence += 1
            assert loop.chunk(force(sequence, amplitude), starts[sequence - 1]) is None
        return loop.stepped(sequence)

    def until_due(amplitude):
        """Step while told to; the number of steps it took to make a verdict due."""
        steps = 1
        while (action := step_to_boundary(amplitude)) == STEP:
            steps += 1
        assert action is None
        return steps

    # 1 chunk, 1 more (its length is not known from one stamp), 48 (half a chunk short of the
    # boundary), then the 1 that crosses it: a verdict is due, wait for it
    assert [step_to_boundary(11.0) for _ in range(4)] == [STEP, STEP, STEP, None]
    assert sequence == 51
    assert loop.verdict(verdict(11.0, REGIME_PERIODIC_IMPACTS, 0.5), 0.50009) == PROBE
    assert loop.search.current == 12.0
    for regime in (REGIME_INSUFFICIENT_DATA, REGIME_INSUFFICIENT_DATA):
        assert until_due(12.0) == 2                  # 49 chunks, then the 1 crossing
        assert loop.verdict(verdict(12.0, regime, 0.0), 0.0) is None   # not the due one
        end = starts[sequence - 1] - 0.005
        assert loop.verdict(verdict(12.0, regime, end), end) == STEP
    assert until_due(12.0) == 2
    end = starts[sequence - 1] - 0.005
    assert loop.verdict(verdict(12.0, REGIME_CHAOTIC, end), end) == PROBE
    assert loop.search.phase == 'confirm' and loop.search.current == 11.0   # back from chaos
    assert until_due(11.0) == 2
    end = starts[sequence - 1] - 0.005
    assert loop.verdict(verdict(11.0, REGIME_PERIODIC_IMPACTS, end), end) == DONE
    settled = loop.report()
    assert settled.amplitude == 11.0 and settled.verified
    assert settled.line == ('controller: settled amplitude=11.0 regime=periodic_impacts '
                            'probes=3: settled on T_a = 11 N m (regime periodic impacts, '
                            'peak force 500.0 N, RMS 190.0 N)')
    assert 'verdict at T_a = 12 N m: chaotic (window 0.410 s)' in lines


def test_the_loop_free_running_takes_verdicts_for_the_probe_only():
    loop = ControlLoop(AmplitudeSearch(SearchSettings(start_amplitude=3.0, max_amplitude=4.0)),
                       lockstep=False)
    assert loop.chunk(force(1, 3.0), 0.0) is None
    assert loop.verdict(verdict(2.0, REGIME_PERIODIC_IMPACTS, 0.5), 0.5) is None   # old T_a
    assert loop.verdict(verdict(3.0, REGIME_PERIODIC_IMPACTS, 1.0), 1.0) == PROBE
    assert loop.verdict(verdict(4.0, REGIME_PERIODIC_IMPACTS, 1.5), 1.5) == DONE
    assert loop.verdict(verdict(4.0, REGIME_PERIODIC_IMPACTS, 2.0), 2.0) is None
    assert loop.report().amplitude == 4.0


def test_an_error_settles_on_zero():
    loop = ControlLoop(AmplitudeSearch())
    settled = loop.report('step failed')
    assert settled.amplitude == 0.0 and not settled.verified
    assert settled.line.startswith('controller: settled amplitude=0.0 regime=unknown probes=0')
    assert 'peak force nan N' in settled.text
