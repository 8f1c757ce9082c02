"""AmplitudeSearch on synthetic regime maps: no rig, no middleware."""

import math

import pytest

from lapping_sim.analysis.classify import (
    REGIME_CHAOTIC,
    REGIME_INSUFFICIENT_DATA,
    REGIME_NO_SEPARATION,
    REGIME_PERIODIC_IMPACTS,
    REGIME_QUASI_PERIODIC,
    REGIME_TRANSIENT,
)
from lapping_sim.control.search import AmplitudeSearch, SearchSettings
from lapping_sim.core.errors import ParameterError

NONE, PERIODIC, CHAOS = REGIME_NO_SEPARATION, REGIME_PERIODIC_IMPACTS, REGIME_CHAOTIC


def paper_like(amplitude, onset=11.47):
    """The default preset's route, roughly: no separation, period 1, chaos, period 1 again."""
    if amplitude < 3.5:
        return NONE
    if amplitude < onset or amplitude >= 18.0:
        return PERIODIC
    return CHAOS


def run(regime_of, settings=SearchSettings(), unsettled=0, limit=200):
    """Drive a search to the end; `unsettled` INSUFFICIENT/TRANSIENT verdicts before each."""
    search = AmplitudeSearch(settings)
    for _ in range(limit):
        if search.done:
            return search
        for k in range(unsettled):
            search.observe(REGIME_TRANSIENT if k % 2 else REGIME_INSUFFICIENT_DATA)
            if search.done:
                return search
        search.observe(regime_of(search.current))
    raise AssertionError(f'not done after {limit} verdicts: {search.history}')


def amplitudes(search):
    return [p.amplitude for p in search.history]


def test_defaults_scan_up_then_bisect_onto_the_last_periodic_amplitude():
    search = run(paper_like)
    assert amplitudes(search) == [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12,
                                  11.5, 11.25, 11.375, 11.4375]
    assert [p.phase for p in search.history] == ['scan'] * 13 + ['bisect'] * 4
    assert search.result == 11.4375 and search.verified
    assert search.upper == 11.5 and search.upper - search.result <= 0.1
    assert search.current is None and search.phase == 'done'
    assert 'between 11.4375 and 11.5' in search.reason


@pytest.mark.parametrize('onset', [4.2, 7.77, 11.0, 11.05, 12.999, 15.5])
@pytest.mark.parametrize('step, tolerance', [(1.0, 0.1), (2.0, 0.5), (0.7, 0.05)])
def test_the_result_is_periodic_and_within_tolerance_below_the_onset(onset, step, tolerance):
    settings = SearchSettings(coarse_step=step, tolerance=tolerance)
    search = run(lambda a: paper_like(a, onset), settings)
    assert paper_like(search.result, onset) == PERIODIC
    assert onset - tolerance <= search.result < onset
    assert search.result == search.best.amplitude == search.lower
    searched = [p.amplitude for p in search.history if p.phase != 'confirm']
    assert len(searched) == len(set(searched)), 'a probe repeated'
    last = search.history[-1]   # the rig ends at the result, seen periodic there
    assert last.amplitude == search.result and last.regime == PERIODIC


def test_quasi_periodic_counts_as_beyond_the_onset():
    search = run(lambda a: PERIODIC if a < 5.3 else REGIME_QUASI_PERIODIC)
    assert 5.2 <= search.result < 5.3 and search.verified


def test_unsettled_verdicts_only_ask_for_more_data():
    plain, patient = run(paper_like), run(paper_like, unsettled=3)
    assert amplitudes(patient) == amplitudes(plain)
    assert all(p.verdicts == 4 for p in patient.history)
    assert patient.result == plain.result


def test_a_probe_that_never_settles_counts_as_beyond_the_onset():
    def regime_of(a):
        return PERIODIC if a < 9.5 else REGIME_INSUFFICIENT_DATA
    search = run(regime_of, SearchSettings(max_unsettled=3))
    first_stuck = next(p for p in search.history if p.regime == REGIME_INSUFFICIENT_DATA)
    assert first_stuck.amplitude == 10 and first_stuck.verdicts == 3
    assert first_stuck.beyond_onset and 'undecided' in first_stuck.regime_name
    assert 9.4 <= search.result < 9.5


def test_no_chaos_up_to_the_bound_settles_on_the_largest_periodic_amplitude():
    search = run(lambda a: NONE if a < 2 else PERIODIC, SearchSettings(max_amplitude=6.5))
    assert amplitudes(search) == [0, 1, 2, 3, 4, 5, 6, 6.5]   # the bound itself is probed
    assert search.result == 6.5 and search.verified
    assert 'no chaos up to max_amplitude = 6.5' in search.reason


def test_no_separation_between_periodic_and_chaos_keeps_the_scan_going():
    def regime_of(a):
        return PERIODIC if a < 4 else NONE if a < 6.6 else CHAOS
    search = run(regime_of)
    # the onset lies between 6 (no separation) and 7; periodic impacts only up to 3
    assert search.result == 3 and search.upper <= 7 and search.lower >= 6
    assert search.history[-1].phase == 'confirm' and search.history[-1].amplitude == 3
    assert search.verified


def test_nothing_but_no_separation_gives_no_result():
    search = run(lambda a: NONE, SearchSettings(max_amplitude=3))
    assert search.done and search.result is None and not search.verified
    assert 'no amplitude gave periodic impacts' in search.reason


def test_starting_beyond_the_onset_descends_first():
    search = run(paper_like, SearchSettings(start_amplitude=15.0))
    assert amplitudes(search)[:5] == [15, 14, 13, 12, 11]
    assert [p.phase for p in search.history[:5]] == ['scan'] + ['descend'] * 4
    assert 11.37 <= search.result < 11.47 and search.verified


def test_chaos_down_to_zero_gives_no_result():
    search = run(lambda a: CHAOS, SearchSettings(start_amplitude=2.5))
    assert amplitudes(search) == [2.5, 1.5, 0.5, 0]
    assert search.result is None and 'already at T_a = 0' in search.reason


def test_a_margin_is_confirmed_on_the_rig():
    search = run(paper_like, SearchSettings(margin=0.5))
    assert search.result == 11.4375 - 0.5
    assert search.history[-1].phase == 'confirm' and search.history[-1].amplitude == 10.9375
    assert search.verified


def test_the_result_is_probed_again_when_the_last_probe_was_chaotic():
    search = run(lambda a: paper_like(a, onset=11.3))   # 11.375 and 11.3125 chaotic: last
    assert [p.amplitude for p in search.history[-3:]] == [11.375, 11.3125, 11.25]
    assert search.history[-1].phase == 'confirm' and search.verified


def test_a_chaotic_attractor_that_persists_on_the_way_down_is_reported():
    """Hysteresis: once chaotic, the rig stays so down to 11.2 N m (as the sweep's
    downward branch does near the onset)."""
    state = {'chaotic': False}

    def regime_of(a):
        chaotic = a >= 11.47 or (state['chaotic'] and a >= 11.2)
        state['chaotic'] = chaotic
        return CHAOS if chaotic else PERIODIC
    search = run(regime_of, SearchSettings(start_amplitude=9.0, coarse_step=1.0, tolerance=0.3))
    # 9 10 11 12(chaos) 11.5(chaos) 11.25(still chaotic) -> result 11, probed again: periodic
    assert amplitudes(search) == [9, 10, 11, 12, 11.5, 11.25, 11.0]
    assert search.result == 11.0 and search.verified

    state['chaotic'] = False
    search = run(regime_of, SearchSettings(start_amplitude=11.0, coarse_step=0.6, tolerance=0.5))
    # 11 11.6(chaos) -> bracket 0.6 > 0.5: 11.3 chaotic (from chaos) -> result 11, confirm
    assert amplitudes(search) == [11.0, 11.6, 11.3, 11.0]
    assert search.verified

    state['chaotic'] = False
    search = run(regime_of, SearchSettings(start_amplitude=11.3, coarse_step=1.0, tolerance=0.2,
                                           margin=0.05))
    # 11.3 12.3(chaos) 11.8(chaos) 11.55(chaos) 11.425 -> result 11.25 - 0.05: still chaotic
    # (>= 11.2), so the confirm walks down by the tolerance: 11.05 periodic
    assert amplitudes(search)[-2:] == [11.25, 11.05]
    assert search.result == 11.05 and search.verified
    assert 'chaotic when the rig came back to 11.25 N m' in search.reason


def test_a_chaotic_attractor_below_the_confirm_walk_is_reported():
    """The confirm walks down at most a coarse step; chaos that persists further is reported."""
    state = {'chaotic': False}

    def regime_of(a):
        state['chaotic'] = a >= 11.47 or (state['chaotic'] and a >= 9.0)
        return CHAOS if state['chaotic'] else PERIODIC
    search = run(regime_of, SearchSettings(start_amplitude=9.0, coarse_step=1.0, tolerance=0.3))
    # 9 10 11 12(chaos) 11.5(chaos) 11.25(chaos) -> confirm 11: chaos, 10.7, 10.4, 10.1 chaos
    assert amplitudes(search) == [9, 10, 11, 12, 11.5, 11.25, 11.0, 10.7, 10.4, 10.1]
    assert search.result == 10.1 and not search.verified and search.settled_regime == CHAOS
    assert search.reason.endswith('still chaotic at 10.1 N m')


def test_scan_amplitudes_are_not_accumulated_rounding():
    search = run(lambda a: PERIODIC if a < 0.75 else CHAOS,
                 SearchSettings(start_amplitude=0.1, coarse_step=0.1, tolerance=0.01))
    assert amplitudes(search)[:8] == [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]


def test_same_settings_same_probes():
    a = run(paper_like, SearchSettings(coarse_step=0.37, tolerance=0.013))
    b = run(paper_like, SearchSettings(coarse_step=0.37, tolerance=0.013))
    assert a.history == b.history and a.result == b.result


def test_observe_refuses_after_done_and_unknown_codes():
    search = run(paper_like)
    with pytest.raises(RuntimeError):
        search.observe(PERIODIC)
    with pytest.raises(ValueError, match='unknown regime'):
        AmplitudeSearch().observe(17)


@pytest.mark.parametrize('changes, name', [
    (dict(coarse_step=0.0), 'coarse_step'), (dict(tolerance=-1.0), 'tolerance'),
    (dict(start_amplitude=math.nan), 'start_amplitude'), (dict(margin=math.inf), 'margin'),
    (dict(start_amplitude=40.0), 'start_amplitude'), (dict(max_unsettled=0), 'max_unsettled'),
    (dict(max_unsettled=2.0), 'max_unsettled'), (dict(coarse_step='1'), 'coarse_step'),
    (dict(tolerance=True), 'tolerance')])
def test_bad_settings_name_the_setting(changes, name):
    with pytest.raises(ParameterError, match=name):
        SearchSettings(**changes)


def test_settings_from_ros_parameters_take_integers_for_newton_metres():
    s = SearchSettings.from_parameters({'coarse_step': 2, 'tolerance': 1, 'max_unsettled': 3})
    assert s.coarse_step == 2.0 and isinstance(s.coarse_step, float)
    assert isinstance(s.max_unsettled, int)
    with pytest.raises(ParameterError):
        SearchSettings.from_parameters({'max_unsettled': 3.5})
