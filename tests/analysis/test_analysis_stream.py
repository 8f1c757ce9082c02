"""The streaming Analyser: amplitude changes, transients, gaps and garbage, never an exception."""

import math

import numpy as np
import pytest

from analysis_support import DECIMATION, SAMPLE_RATE
from lapping_sim.analysis.classify import (
    REGIME_CHAOTIC,
    REGIME_INSUFFICIENT_DATA,
    REGIME_NO_SEPARATION,
    REGIME_PERIODIC_IMPACTS,
    REGIME_TRANSIENT,
)
from lapping_sim.analysis.stream import Analyser, SampleChunk, StrobeChunk, chunks_from_rig

CHUNK_S = 0.05


class Feed:
    """A paper-regimes rig publishing 0.05 s chunks into an Analyser, as a node would."""

    def __init__(self):
        from lapping_sim.core.presets import load_preset
        from lapping_sim.core.rig import LappingRig
        self.rig = LappingRig(load_preset('paper-regimes'), sample_rate=SAMPLE_RATE)
        self.analyser = Analyser(1.0 / self.rig.params.mesh_frequency)
        self.sequence = 0

    def run(self, amplitude, seconds):
        self.rig.amplitude = amplitude
        for _ in range(round(seconds / CHUNK_S)):
            self.sequence += 1
            chunk = self.rig.advance(self.rig.steps_for(CHUNK_S), decimation=DECIMATION)
            self.analyser.add(*chunks_from_rig(chunk, self.sequence,
                                               DECIMATION * self.rig.grid.step_seconds,
                                               self.rig.derived.strobe_period))
        return self.analyser.classify()


def test_transient_after_each_amplitude_change_then_a_settled_verdict():
    feed = Feed()
    first = feed.run(10.0, CHUNK_S)
    assert first.regime == REGIME_TRANSIENT and first.ultrasonic_amplitude == 10.0
    settled = feed.run(10.0, 0.25)
    assert settled.regime == REGIME_PERIODIC_IMPACTS and settled.period == 1

    changed = feed.run(16.5, CHUNK_S)
    assert changed.regime == REGIME_TRANSIENT and changed.ultrasonic_amplitude == 16.5
    waiting = feed.run(16.5, 0.3)        # settled, but too few strobes for the 0-1 test
    assert waiting.regime == REGIME_INSUFFICIENT_DATA and '0-1 test needs' in waiting.evidence
    # nothing from before the change (or from its settle time) is in the window
    settle = feed.analyser.window.settle_time
    assert waiting.window_length <= 0.35 - settle + 1e-3
    chaotic = feed.run(16.5, 1.4)
    assert chaotic.regime == REGIME_CHAOTIC and chaotic.strobes >= 1000

    assert feed.run(0.0, CHUNK_S).regime == REGIME_TRANSIENT
    assert feed.run(0.0, 0.1).regime == REGIME_NO_SEPARATION


def test_window_is_bounded():
    feed = Feed()
    verdict = feed.run(10.0, 2.0)
    settings = feed.analyser.settings
    assert verdict.strobes == settings.window_strobes
    assert verdict.window_length == pytest.approx(
        settings.window_strobes * feed.rig.derived.strobe_period, rel=0.02)


def test_a_sequence_gap_restarts_the_sample_window():
    feed = Feed()
    feed.run(10.0, 0.3)
    feed.sequence += 1                    # the sample message of one chunk is lost
    lost = feed.rig.advance(feed.rig.steps_for(CHUNK_S), decimation=DECIMATION)
    _, strobes = chunks_from_rig(lost, feed.sequence, DECIMATION * feed.rig.grid.step_seconds,
                                 feed.rig.derived.strobe_period)
    feed.analyser.add_strobes(strobes)
    verdict = feed.run(10.0, CHUNK_S)
    assert 'gap' in verdict.evidence and 'sample window restarted' in verdict.evidence
    assert verdict.regime == REGIME_PERIODIC_IMPACTS   # the strobes and the new samples suffice
    assert verdict.window_length == pytest.approx(verdict.strobes * feed.rig.derived.strobe_period)


def test_a_rig_reset_restarts_the_window():
    feed = Feed()
    assert feed.run(10.0, 0.3).regime == REGIME_PERIODIC_IMPACTS
    feed.rig.reset()                      # back to t = 0, sequence numbers start again
    feed.sequence = 0
    restarted = feed.run(10.0, CHUNK_S)
    assert restarted.regime == REGIME_TRANSIENT and 'time went back' in restarted.evidence
    assert feed.run(10.0, 0.25).regime == REGIME_PERIODIC_IMPACTS


def chunk(**changes):
    fields = dict(sequence=1, stamp=0.0, sample_period=1e-5, amplitude=5.0,
                  force=np.ones(100), deflection=np.full(100, 1.07 * 0.05e-3))
    fields.update(changes)
    return SampleChunk(**fields)


@pytest.mark.parametrize('bad, words', [
    (chunk(stamp=math.nan), 'stamp'),
    (chunk(sample_period=0.0), 'sample_period'),
    (chunk(amplitude=math.inf), 'amplitude'),
    (chunk(force=np.ones(3)), '3 force but 100 deflection'),
    (chunk(force=np.zeros(0), deflection=np.zeros(0)), 'no samples'),
    (chunk(force='abc'), 'malformed'),
    (object(), 'malformed'),
    (None, 'malformed'),
])
def test_garbage_sample_chunks_are_reported_not_raised(bad, words):
    analyser = Analyser(1e-3)
    assert analyser.add_samples(bad) is False
    verdict = analyser.classify()
    assert verdict.regime == REGIME_INSUFFICIENT_DATA and words in verdict.evidence


@pytest.mark.parametrize('bad, words', [
    (StrobeChunk(1, 0.0, 0.0, np.ones(3), np.ones(3)), 'strobe_period'),
    (StrobeChunk(1, math.nan, 1e-3, np.ones(3), np.ones(3)), 'first_strobe_time'),
    (StrobeChunk(1, 0.0, 1e-3, np.ones(3), np.ones(2)), '3 x but 2 x_dot'),
    (42, 'malformed'),
])
def test_garbage_strobe_chunks_are_reported_not_raised(bad, words):
    analyser = Analyser(1e-3)
    assert analyser.add_strobes(bad) is False
    assert words in analyser.classify().evidence


def test_nan_samples_and_empty_analyser_give_insufficient_data():
    analyser = Analyser(1e-3)
    assert analyser.classify().regime == REGIME_INSUFFICIENT_DATA
    analyser.add_strobes(StrobeChunk(1, 0.0, 1e-3, np.full(200, 1.07), np.zeros(200)))
    broken = np.full(20000, 1.07 * 0.05e-3)
    broken[15000] = math.nan            # after the settle time (the first 0.05 s are dropped)
    analyser.add_samples(chunk(stamp=0.0, force=np.ones(20000), deflection=broken))
    analyser.add_samples(chunk(sequence=2, stamp=0.2, force=np.ones(20000),
                               deflection=np.full(20000, 1.07 * 0.05e-3)))
    verdict = analyser.classify()
    assert verdict.regime == REGIME_INSUFFICIENT_DATA and 'non-finite' in verdict.evidence
