"""The 0-1 test for chaos: known answers and agreement with the paper's formulas."""

import math

import numpy as np
import pytest

from analysis_support import logistic, quasi_periodic
from lapping_sim.analysis.errors import AnalysisError
from lapping_sim.analysis.zero_one import _k_correlation, zero_one_k, zero_one_test


def k_by_definition(phi, c, lags):
    """Gottwald & Melbourne (2009) eqs. for p, q, M_c, D_c and K_c, one lag at a time."""
    j = np.arange(1, phi.size + 1)
    out = []
    for cc in c:
        p, q = np.cumsum(phi * np.cos(j * cc)), np.cumsum(phi * np.sin(j * cc))
        d = [np.mean((p[n:] - p[:-n]) ** 2 + (q[n:] - q[:-n]) ** 2)
             - phi.mean() ** 2 * (1 - math.cos(n * cc)) / (1 - math.cos(cc))
             for n in range(1, lags + 1)]
        out.append(np.corrcoef(np.arange(1, lags + 1), d)[0, 1])
    return np.array(out)


@pytest.mark.parametrize('series', [logistic(3.9, 1200), quasi_periodic(1200)],
                         ids=['chaotic', 'quasi-periodic'])
def test_fft_implementation_matches_the_definition(series):
    c = np.array([0.7, 1.3, 2.1, 2.4])
    assert _k_correlation(series, c, 120) == pytest.approx(k_by_definition(series, c, 120),
                                                           abs=1e-9)


def test_periodic_logistic_gives_k_near_0():
    assert abs(zero_one_k(logistic(3.2, 2000))) < 0.1


def test_chaotic_logistic_gives_k_near_1():
    assert zero_one_k(logistic(4.0, 2000)) > 0.9


def test_quasi_periodic_gives_k_near_0():
    assert abs(zero_one_k(quasi_periodic(2000))) < 0.1


def test_constant_series_is_regular():
    assert zero_one_k(np.full(1500, 1.0668)) == 0.0


def test_seed_makes_the_result_reproducible():
    series = logistic(3.7, 1500)
    first, second = zero_one_test(series, rng=5), zero_one_test(series, rng=5)
    assert first.k == second.k and np.array_equal(first.c_values, second.c_values)
    assert np.all((first.c_values > math.pi / 5) & (first.c_values < 4 * math.pi / 5))
    assert first.lags == 150


def test_too_short_series_gives_nan():
    result = zero_one_test(logistic(4.0, 999))
    assert math.isnan(result.k) and not result.sufficient


@pytest.mark.parametrize('phi, options, name', [
    ([], {}, 'phi'),
    (np.r_[logistic(4.0, 1500), math.inf], {}, 'phi'),
    (logistic(4.0, 1500), {'c_low': 0.0}, 'c range'),
    (logistic(4.0, 1500), {'lag_fraction': 1.5}, 'lag_fraction'),
])
def test_bad_input_raises(phi, options, name):
    with pytest.raises(AnalysisError, match=f'^{name}'):
        zero_one_test(phi, **options)
