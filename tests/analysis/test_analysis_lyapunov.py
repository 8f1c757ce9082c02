"""Rosenstein's largest Lyapunov exponent on maps and flows with known exponents."""

import math

import numpy as np
import pytest

from analysis_support import henon, logistic, lorenz_x, quasi_periodic
from lapping_sim.analysis.errors import AnalysisError, InsufficientDataError
from lapping_sim.analysis.lyapunov import (
    delay_embedding,
    embedding_lag,
    flow_lyapunov,
    mean_period,
    rosenstein,
)


def test_logistic_r4_gives_ln2():
    estimate = rosenstein(logistic(4.0, 3000))
    assert estimate.exponent_per_sample == pytest.approx(math.log(2), rel=0.15)
    assert estimate.fit_quality > 0.95 and estimate.significant


def test_henon_map():
    # largest exponent of the Henon map (a = 1.4, b = 0.3): 0.419 per iteration
    assert rosenstein(henon(3000)).exponent_per_sample == pytest.approx(0.419, rel=0.15)


@pytest.mark.parametrize('r', [3.2, 3.5])
def test_periodic_logistic_is_not_positive(r):
    estimate = rosenstein(logistic(r, 3000))
    assert estimate.exponent_per_sample <= 0.02 and not estimate.significant


def test_quasi_periodic_has_no_exponential_divergence():
    estimate = rosenstein(quasi_periodic(3000))
    assert estimate.exponent_per_sample < 0.05 and not estimate.significant


def test_per_second_uses_the_sample_period():
    series = logistic(4.0, 3000)
    per_sample = rosenstein(series).exponent_per_sample
    assert rosenstein(series, sample_period=1e-3).exponent == pytest.approx(per_sample * 1e3)


def test_lorenz_flow_from_x_samples():
    # Lorenz (10, 28, 8/3): largest exponent 0.906 per unit time
    dt = 0.01
    estimate = flow_lyapunov(lorenz_x(8000, dt), dt)
    assert estimate.exponent == pytest.approx(0.906, rel=0.2)
    assert estimate.step > 1   # strided by the autocorrelation delay


def test_sampled_sine_flow_is_not_chaotic():
    t = np.arange(20000) * 0.01
    estimate = flow_lyapunov(np.sin(2 * math.pi * t) + 0.3 * np.sin(6 * math.pi * t), 0.01)
    assert not estimate.significant


def test_5000_points_give_ln2_as_3000_do():
    """How long they take: benchmarks/analysis_bench.py (rosenstein_5000_ms)."""
    estimate = rosenstein(logistic(4.0, 5000), max_points=5000)
    assert estimate.exponent_per_sample == pytest.approx(math.log(2), rel=0.15)
    assert estimate.significant


def test_delay_embedding_rows():
    rows = delay_embedding(np.arange(10.0), 3, 2)
    assert rows.shape == (6, 3)
    assert rows[1].tolist() == [1.0, 3.0, 5.0]


def test_autocorrelation_lags_of_a_sine():
    t = np.arange(4000)
    sine = np.sin(2 * math.pi * t / 40.0)
    # acf = cos(2 pi k / 40): below 1 - 1/e at k > 40 acos(0.632) / (2 pi) = 5.6
    assert embedding_lag(sine, 'rosenstein') == 6
    assert embedding_lag(sine, 'first_minimum') == 20
    assert mean_period(sine) == pytest.approx(40.0, rel=0.05)


def test_explicit_fit_range_is_used():
    estimate = rosenstein(logistic(4.0, 3000), fit_range=(1, 4))
    assert estimate.fit_range == (1, 4)
    assert estimate.exponent_per_sample == pytest.approx(math.log(2), rel=0.1)


@pytest.mark.parametrize('values, options, error', [
    ([], {}, AnalysisError),
    (np.r_[logistic(4.0, 500), math.nan], {}, AnalysisError),
    (logistic(4.0, 30), {}, InsufficientDataError),
    (logistic(4.0, 3000), {'fit_range': (5, 2)}, AnalysisError),
    (logistic(4.0, 3000), {'sample_period': -1.0}, AnalysisError),
])
def test_bad_input_raises(values, options, error):
    with pytest.raises(error):
        rosenstein(values, **options)


def test_bad_lag_method_is_named():
    with pytest.raises(AnalysisError, match='^method'):
        embedding_lag(np.sin(np.arange(100.0)), 'mutual_information')
