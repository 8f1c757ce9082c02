"""Force character: crest factor and spectral entropy tell smooth, pulsed and broadband apart."""

import math

import numpy as np
import pytest

from lapping_sim.analysis.errors import AnalysisError
from lapping_sim.analysis.spectrum import force_character, spectral_entropy

DT = 1e-5
N = 1 << 16


def test_pure_sine_has_low_entropy():
    t = np.arange(N) * DT
    assert spectral_entropy(np.sin(2 * math.pi * 1234.5 * t), DT) < 0.3


def test_white_noise_has_entropy_near_1():
    assert spectral_entropy(np.random.default_rng(3).standard_normal(N), DT) > 0.95


def test_pulse_train_lies_between():
    t = np.arange(N) * DT
    sine = spectral_entropy(np.sin(2 * math.pi * 1000 * t), DT)
    pulses = spectral_entropy(np.maximum(0.0, np.sin(2 * math.pi * 1000 * t)) ** 8, DT)
    noise = spectral_entropy(np.random.default_rng(3).standard_normal(N), DT)
    assert sine < pulses < noise


def test_constant_force_has_no_spectrum():
    assert math.isnan(spectral_entropy(np.full(4096, 12.0), DT))


def test_crest_factor_of_a_sine_is_sqrt2():
    t = np.arange(N) * DT
    character = force_character(100.0 * np.sin(2 * math.pi * 1000 * t), DT)
    assert character.peak == pytest.approx(100.0, rel=1e-3)
    assert character.rms == pytest.approx(100.0 / math.sqrt(2), rel=1e-3)
    assert character.crest_factor == pytest.approx(math.sqrt(2), rel=1e-3)


def test_per_step_statistics_override_the_samples():
    character = force_character(np.ones(100), DT, peak=4.0, rms=2.0)
    assert (character.peak, character.rms, character.crest_factor) == (4.0, 2.0, 2.0)


def test_zero_force_has_undefined_crest_factor():
    assert math.isnan(force_character(np.zeros(100), DT).crest_factor)


@pytest.mark.parametrize('values, period, name', [
    ([], DT, 'signal'),
    ([1.0] * 10 + [math.nan], DT, 'signal'),
    (np.ones(100), 0.0, 'sample_period'),
])
def test_bad_input_raises(values, period, name):
    with pytest.raises(AnalysisError, match=f'^{name}'):
        spectral_entropy(values, period)
