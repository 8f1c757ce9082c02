"""The analyser's intake without middleware: deferred verdicts equal immediate ones, the
worker skips and counts, the pairer and the stream stay bounded, silence is noticed."""

from dataclasses import astuple
import math
import threading
from types import SimpleNamespace

import pytest

from lapping_sim.analysis.rig_stream import RigStream, SequencePairer
from lapping_sim.analysis.settings import AnalysisSettings
from lapping_sim.analysis.stream import Analyser
from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig
from lapping_sim.ros.messages import chunk_messages, poincare_message
from lapping_sim.ros.nodes.analyser.classifier_worker import ClassifierWorker, classification_row
from lapping_sim.ros.nodes.analyser.input_watch import InputWatch, stale_verdict
from waiting import TIMEOUT, wait_until


def same(a, b):
    """Verdicts equal field by field, NaN equal to NaN."""
    return all((isinstance(x, float) and math.isnan(x) and math.isnan(y)) or x == y
               for x, y in zip(astuple(a), astuple(b)))


@pytest.fixture(scope='module')
def messages():
    """The simulator node's messages for 1.2 s at 0 N m and 1.2 s at 10 N m, in its order."""
    rig = LappingRig(load_preset('paper-regimes'))
    decimation, out, strobes = rig.decimation_for(100_000.0), [], 0
    for sequence in range(1, 241):
        rig.amplitude = 0.0 if sequence <= 120 else 10.0
        c = rig.advance(rig.steps_for(0.01), decimation)
        force, deflection = chunk_messages(c, sequence, decimation * rig.grid.step_seconds,
                                           'mesh', rig.time)
        out += [('force', force), ('deflection', deflection)]
        if len(c.strobe_time):
            strobes += 1
            out.append(('poincare', poincare_message(c, strobes, rig, 'mesh')))
    return out


def stream(deferred=False):
    preset = load_preset('paper-regimes')
    return RigStream(Analyser(1.0 / preset.mesh_frequency, AnalysisSettings(
        backlash=preset.backlash)), 0.5, deferred=deferred)


def test_snapshots_evaluated_later_give_the_verdicts_taken_at_once(messages):
    now, later = stream(), stream(deferred=True)
    immediate = [v for kind, m in messages if (v := getattr(now, kind)(m)) is not None]
    snapshots = [s for kind, m in messages if (s := getattr(later, kind)(m)) is not None]
    # evaluated only after every chunk is in: the window has moved on meanwhile
    deferred = [later.analyser.evaluate(s) for s in snapshots]
    assert len(immediate) == len(deferred) == 4
    assert all(same(a, b) for a, b in zip(immediate, deferred))
    assert [v.regime_name for v in immediate][-1] != 'insufficient data'


def test_a_busy_worker_skips_and_counts_verdicts_never_chunks(messages):
    s = stream(deferred=True)
    busy, release, results = threading.Event(), threading.Event(), []

    def evaluate(snapshot):   # the first classification lasts until every snapshot is in
        busy.set()
        assert release.wait(TIMEOUT), 'the test never released the worker'
        return s.analyser.evaluate(snapshot)
    worker = ClassifierWorker(evaluate, lambda: None, extra_delay=0.3)
    try:
        for kind, m in messages:
            snapshot = getattr(s, kind)(m)
            if snapshot is not None:
                worker.submit(snapshot)
                results.append(snapshot)
                assert busy.wait(TIMEOUT), 'the worker took no snapshot'
        release.set()
        wait_until(lambda: worker.classified + worker.skipped == worker.submitted,
                   'the worker through its snapshots')
    finally:
        worker.stop()
    assert worker.submitted == len(results) == 4
    assert worker.skipped == 2       # the second and the third, replaced while the first ran
    assert worker.classified + worker.skipped == worker.submitted
    assert len(worker.results) == worker.classified
    last, _ = worker.results[-1]                    # the newest snapshot is never the one skipped
    assert same(last, s.analyser.evaluate(results[-1]))
    assert worker.max_cost >= 0.3
    name, level, text, values = classification_row('analyser', worker, last, {}, s)
    assert name == 'analyser: classification' and level == 1 and 'skipped' in text
    assert values['verdicts_skipped'] == str(worker.skipped)
    assert classification_row('analyser', worker, last, {}, s)[1] == 0   # WARN only when new


def test_late_strobes_are_counted(messages):
    s = stream()
    held = [m for kind, m in messages if kind == 'poincare'][60:80]    # 0.6 .. 0.8 s of strobes
    held_ids = {id(m) for m in held}
    for kind, m in messages:
        if id(m) not in held_ids:
            getattr(s, kind)(m)
    for m in held:          # after the 0.5 s .. 2 s verdicts were taken without them
        s.poincare(m)
    assert s.late == len(held)


def test_pending_chunks_are_bounded_when_one_stream_stops(messages):
    s = stream()
    s.max_pending = 50
    strobes = [m for kind, m in messages if kind == 'poincare']
    for m in strobes:       # no samples at all: nothing makes a verdict due
        assert s.poincare(m) is None
    assert len(s._pending) == 50 and s.overflow == len(strobes) - 50


def test_the_pairer_is_bounded_and_a_restarted_publisher_is_a_restart():
    pairer = SequencePairer(capacity=4)
    def msg(n):
        return SimpleNamespace(sequence=n)
    for n in range(100, 110):           # deflections lost: forces wait, the oldest go
        assert pairer.add_force(msg(n)) is None
    assert len(pairer._force) == 4 and pairer.unpaired == 6
    pairer.add_force(msg(1))             # a new simulator counts from 1 again
    assert pairer.restarts == 1 and set(pairer._force) == {1} and pairer.unpaired == 10


def message_info(sequence, gid):
    """What rclpy's MessageInfo holds of a message's publisher and its number."""
    return {'publication_sequence_number': sequence, 'publisher_gid': {'data': list(gid)}}


def test_silence_is_noticed_and_recovers():
    watch = InputWatch(['/lapping/force'], stale_timeout=2.0, now=100.0)
    assert watch.stale(101.0) == {}
    assert watch.rows('analyser', 101.0, {})[0][2] == 'waiting for data'
    assert set(watch.stale(102.5)) == {'/lapping/force'}      # nothing since start
    watch.update('/lapping/force', message_info(1, b'a'), 103.0)
    watch.update('/lapping/force', message_info(2, b'a'), 103.1)
    assert watch.stale(104.0) == {}
    name, level, text, values = watch.rows('analyser', 106.0, {'/lapping/force': 3})[0]
    assert name == 'analyser: /lapping/force' and level == 1 and text.startswith('stale')
    watch.update('/lapping/force', message_info(1, b'b'), 107.0)   # a restarted publisher
    name, level, text, values = watch.rows('analyser', 107.1, {})[0]
    assert level == 0 and values['restarts'] == 1 and values['dropped'] == 0
    watch.update('/lapping/force', message_info(5, b'c'), 108.0)   # one whose 1..4 never came
    name, level, text, values = watch.rows('analyser', 108.1, {})[0]
    assert level == 1 and values['restarts'] == 2 and values['dropped'] == 4
    verdict = stale_verdict({'/lapping/force': 2.5}, 2.0)
    assert verdict.regime_name == 'insufficient data' and 'stale' in verdict.evidence
    assert math.isnan(verdict.end_time)


def test_no_silence_check_when_the_timeout_is_zero():
    watch = InputWatch(['/lapping/force'], stale_timeout=0.0, now=0.0)
    assert watch.stale(1e6) == {}


def test_problems_between_verdicts_are_bounded():
    from lapping_sim.analysis.stream import MAX_PROBLEMS, SampleChunk
    analyser = Analyser(1e-3)
    for n in range(500):      # garbage chunks, no verdict taken meanwhile
        assert not analyser.add_samples(SampleChunk(n, math.nan, 1e-5, 0.0))
    assert len(analyser.window.problems) == MAX_PROBLEMS
    verdict = analyser.classify()
    assert f'{500 - MAX_PROBLEMS} more problems' in verdict.evidence
    assert verdict.evidence.count('dropped') == MAX_PROBLEMS
    assert analyser.window.problems == [] and analyser.window.unnoted == 0


def test_strobes_delayed_by_a_resend_still_give_the_offline_verdicts(messages):
    """Poincare messages 30 chunks (0.3 s simulated) behind the samples, as a strobe message
    repaired by a DDS resend arrives: the verdicts wait for them (strobe_wait)."""
    in_order, delayed = stream(), stream()
    expected = [v for kind, m in messages if (v := getattr(in_order, kind)(m)) is not None]
    strobes = [m for kind, m in messages if kind == 'poincare']
    samples = [(kind, m) for kind, m in messages if kind != 'poincare']
    got = []
    for i in range(0, len(samples), 2):
        for kind, m in samples[i:i + 2]:
            got.append(getattr(delayed, kind)(m))
        if i // 2 >= 30:
            got.append(delayed.poincare(strobes[i // 2 - 30]))
    got += [delayed.poincare(m) for m in strobes[len(samples) // 2 - 30:]]
    got = [v for v in got if v is not None]
    assert delayed.late == 0 and len(got) == len(expected)
    assert all(same(a, b) for a, b in zip(expected, got))
