"""The decision rules and their failure modes, on synthetic windows."""

import math

import numpy as np
import pytest

from analysis_support import logistic, lorenz_x, quasi_periodic
from lapping_sim.analysis.classify import (
    REGIME_CHAOTIC,
    REGIME_INSUFFICIENT_DATA,
    REGIME_NO_SEPARATION,
    REGIME_PERIODIC_IMPACTS,
    REGIME_QUASI_PERIODIC,
    REGIME_TRANSIENT,
    ChunkStats,
    classify,
)
from lapping_sim.analysis.contact import CONTACT_DOUBLE_SIDED, CONTACT_NONE
from lapping_sim.analysis.errors import AnalysisError
from lapping_sim.analysis.settings import AnalysisSettings

DT = 1e-5          # s, sample period
STROBE = 1e-3      # s, strobe period
MESH = 1e-3        # s
N_STROBES = 1100


def rattle(n=N_STROBES * 100):
    """x samples through both flanks, one oscillation per mesh cycle (a regular rattle)."""
    return 1.5 * np.sin(2 * math.pi * np.arange(n) * DT / MESH)


def window(strobe_x, x=None, **options):
    x = rattle() if x is None else x
    strobe_x = np.asarray(strobe_x, dtype=float)
    arguments = dict(x=x, force=np.maximum(0.0, x - 1.0) * 1e3, sample_period=DT,
                     strobe_x=strobe_x, strobe_x_dot=np.zeros(strobe_x.size),
                     mesh_period=MESH, strobe_period=STROBE, amplitude=12.0)
    arguments.update(options)
    return classify(**arguments)


def test_period_in_the_strobes_is_periodic_impacts():
    verdict = window(logistic(3.5, N_STROBES, skip=5000))
    assert (verdict.regime, verdict.period) == (REGIME_PERIODIC_IMPACTS, 4)
    assert verdict.regime_name == 'periodic impacts' and math.isnan(verdict.zero_one_k)
    assert verdict.contact_type == CONTACT_DOUBLE_SIDED
    assert verdict.drive_side_impacts_per_mesh_cycle == pytest.approx(1.0, abs=0.01)


def test_no_period_and_k_near_0_is_quasi_periodic():
    verdict = window(quasi_periodic(N_STROBES))
    assert verdict.regime == REGIME_QUASI_PERIODIC and verdict.period == 0
    assert verdict.zero_one_k < 0.2 and verdict.confidence >= 0.8


def test_k_near_1_with_positive_lyapunov_is_chaotic():
    x = lorenz_x(N_STROBES * 20) / 8.0        # a chaotic flow through both flanks
    verdict = window(logistic(4.0, N_STROBES), x=x, sample_period=0.01)
    assert verdict.regime == REGIME_CHAOTIC and verdict.zero_one_k > 0.7
    assert verdict.lyapunov_exponent > 0 and verdict.confidence > 0.9
    assert 'Lyapunov agrees' in verdict.evidence


@pytest.mark.parametrize('chaotic_flow', [True, False])
def test_undecided_k_is_settled_by_the_lyapunov_estimate(chaotic_flow):
    # thresholds moved so that the chaotic logistic map's K (~0.998) falls between them
    settings = AnalysisSettings(zero_one_regular_below=0.01, zero_one_chaotic_above=0.9999)
    x = lorenz_x(N_STROBES * 20) / 8.0 if chaotic_flow else rattle()
    verdict = window(logistic(4.0, N_STROBES), x=x, sample_period=0.01 if chaotic_flow else DT,
                     settings=settings)
    assert verdict.regime == (REGIME_CHAOTIC if chaotic_flow else REGIME_QUASI_PERIODIC)
    assert verdict.confidence < 0.6 and 'K undecided' in verdict.evidence


def test_no_separation_wins_whatever_the_strobes():
    verdict = window(np.full(N_STROBES, 1.07), x=np.full(100000, 1.07))
    assert verdict.regime == REGIME_NO_SEPARATION and verdict.contact_type == CONTACT_NONE
    assert verdict.period == 1


def test_counts_decide_contact_over_samples():
    stats = [ChunkStats(0.05, 0, 0, 10.0, 5.0, 1.05e-3 * 0.05, 1.08e-3 * 0.05)] * 4
    verdict = window(np.full(N_STROBES, 1.07), x=np.full(100000, 1.07), force=np.full(100000, 4.0),
                     chunk_stats=stats)
    assert verdict.regime == REGIME_NO_SEPARATION and 'per-step counts' in verdict.evidence
    assert verdict.peak_force == 10.0 and verdict.rms_force == 5.0


def test_too_soon_after_an_amplitude_change_is_transient():
    settings = AnalysisSettings()
    verdict = window(logistic(3.5, N_STROBES),
                     time_since_change=0.5 * settings.settle_strobes * STROBE)
    assert verdict.regime == REGIME_TRANSIENT and 'settle' in verdict.evidence


def test_few_strobes_without_a_period_is_insufficient():
    verdict = window(logistic(4.0, 500))
    assert verdict.regime == REGIME_INSUFFICIENT_DATA and verdict.confidence == 0.0
    assert '0-1 test needs 1000' in verdict.evidence


def test_too_short_window_is_insufficient():
    verdict = window(logistic(3.5, 10), x=rattle(2000))
    assert verdict.regime == REGIME_INSUFFICIENT_DATA and '10 strobes' in verdict.evidence


@pytest.mark.parametrize('field', ['x', 'force', 'strobe_x'])
def test_non_finite_samples_are_insufficient_data(field):
    values = {'x': rattle(), 'force': np.ones(N_STROBES * 100),
              'strobe_x': quasi_periodic(N_STROBES)}
    values[field] = values[field].copy()
    values[field][17] = math.nan
    verdict = window(values['strobe_x'], x=values['x'], force=values['force'])
    assert verdict.regime == REGIME_INSUFFICIENT_DATA
    assert f'{field} has 1 non-finite' in verdict.evidence


def test_empty_window_is_insufficient_data():
    verdict = classify([], [], DT, [], [], MESH, STROBE)
    assert verdict.regime == REGIME_INSUFFICIENT_DATA and 'contact unknown' in verdict.evidence


def test_mismatched_lengths_are_insufficient_data():
    verdict = window(quasi_periodic(N_STROBES), strobe_x_dot=np.zeros(3))
    assert verdict.regime == REGIME_INSUFFICIENT_DATA and 'strobe_x_dot' in verdict.evidence


@pytest.mark.parametrize('option, name', [({'sample_period': 0.0}, 'sample_period'),
                                          ({'mesh_period': -1.0}, 'mesh_period'),
                                          ({'time_since_change': math.nan}, 'time_since_change')])
def test_bad_scalar_arguments_raise(option, name):
    with pytest.raises(AnalysisError, match=f'^{name}'):
        window(quasi_periodic(N_STROBES), **option)


def test_settings_are_validated():
    with pytest.raises(AnalysisError, match='^window_strobes'):
        AnalysisSettings(window_strobes=500)
    with pytest.raises(AnalysisError, match='^zero_one thresholds'):
        AnalysisSettings(zero_one_regular_below=0.8)
    with pytest.raises(AnalysisError, match='^no_such'):
        AnalysisSettings().replace(no_such=1)
    assert AnalysisSettings().replace(max_period=8).max_period == 8
