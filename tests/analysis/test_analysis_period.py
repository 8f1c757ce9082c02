"""Period detection on strobe series: known periods of the logistic map, noise, no period."""

import math

import numpy as np
import pytest

from analysis_support import logistic, quasi_periodic
from lapping_sim.analysis.errors import AnalysisError
from lapping_sim.analysis.period import (
    ABSOLUTE_TOLERANCE,
    RELATIVE_TOLERANCE,
    detect_period,
    detect_period_detail,
)


def test_constant_series_is_period_1():
    assert detect_period(np.full(500, 1.0668)) == 1


@pytest.mark.parametrize('r, period', [(3.2, 2), (3.5, 4), (3.55, 8)])
def test_logistic_map_periods(r, period):
    # period-doubling cascade: 2 at r = 3.2, 4 at r = 3.5, 8 at r = 3.55 (Feigenbaum)
    assert detect_period(logistic(r, 1000, skip=5000)) == period


def test_two_coordinates_and_a_longer_period():
    n = np.arange(600)
    points = np.column_stack((np.cos(2 * math.pi * n / 5), np.sin(2 * math.pi * n / 5)))
    assert detect_period(points) == 5


@pytest.mark.parametrize('r, period', [(3.2, 2), (3.5, 4)])
def test_noise_within_the_tolerance_keeps_the_period(r, period):
    series = logistic(r, 1000, skip=5000)
    tolerance = RELATIVE_TOLERANCE * np.ptp(series) + ABSOLUTE_TOLERANCE
    noisy = series + np.random.default_rng(7).uniform(-0.4, 0.4, series.size) * tolerance
    assert detect_period(noisy) == period


def test_noise_beyond_the_tolerance_hides_the_period():
    series = logistic(3.2, 1000)
    tolerance = RELATIVE_TOLERANCE * np.ptp(series) + ABSOLUTE_TOLERANCE
    noisy = series + np.random.default_rng(7).normal(0.0, 5 * tolerance, series.size)
    result = detect_period_detail(noisy)
    assert result.period == 0 and result.deviation > 1


@pytest.mark.parametrize('series', [quasi_periodic(1200), logistic(4.0, 1200)],
                         ids=['quasi-periodic', 'chaotic'])
def test_no_period_within_the_bound(series):
    assert detect_period(series) == 0


def test_a_period_needs_min_repeats():
    n = np.arange(40)
    series = np.sin(2 * math.pi * n / 12)
    assert detect_period(series, min_repeats=3) == 0      # 40 points < 4 x 12
    assert detect_period(series, min_repeats=2) == 12


def test_period_above_max_period_is_none():
    n = np.arange(1000)
    assert detect_period(np.sin(2 * math.pi * n / 17)) == 0
    assert detect_period(np.sin(2 * math.pi * n / 17), max_period=17) == 17


@pytest.mark.parametrize('points, options, name', [
    ([], {}, 'points'),
    ([1.0, math.nan, 1.0, 1.0, 1.0], {}, 'points'),
    (np.ones(50), {'max_period': 0}, 'max_period'),
    (np.ones(50), {'relative_tolerance': 0.0, 'absolute_tolerance': 0.0}, 'tolerance'),
])
def test_bad_input_raises(points, options, name):
    with pytest.raises(AnalysisError, match=f'^{name}'):
        detect_period(points, **options)
