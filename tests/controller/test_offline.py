"""The controller's loop against the real core (no middleware): where it settles on
paper-regimes, judged by the kernel's own tangent dynamics."""

import pytest

from controller_support import core_ramp
from lapping_sim.analysis.classify import REGIME_CHAOTIC, REGIME_PERIODIC_IMPACTS
from lapping_sim.control.offline import report, run_offline
from lapping_sim.control.search import SearchSettings
from lapping_sim.core.presets import load_preset

# The expected search histories were taken on the RK4 integrator's trajectory; near the
# onset of chaos the exact integrator's differs (a more accurate, not the same, orbit).
RK4 = load_preset().replace(integrator='rk4')


@pytest.fixture(scope='module')
def default_run():
    return run_offline(params=RK4)


def test_defaults_settle_just_below_the_onset_of_chaos(default_run):
    search = default_run.search
    assert search.done and search.verified
    assert 11.0 <= search.result <= 11.5
    assert [p.amplitude for p in search.history] == [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12,
                                                     11.5, 11.25, 11.375, 11.4375]
    first_chaotic = next(p for p in search.history if p.regime == REGIME_CHAOTIC)
    assert first_chaotic.amplitude == 12.0 and first_chaotic.verdicts == 4
    assert search.history[-1].regime == REGIME_PERIODIC_IMPACTS
    # chaos needs >= 1000 strobes after the settle time: 2 s of simulated time at 0.5 s refreshes
    assert default_run.sim_time < 12.0


def test_the_kernel_agrees_periodic_at_the_result_chaotic_just_above(default_run):
    result, tolerance = default_run.search.result, SearchSettings().tolerance
    first_chaotic = next(p.amplitude for p in default_run.search.history
                         if p.regime == REGIME_CHAOTIC)
    # on from where the run left the rig, as the kernel sees it
    settled, above, chaotic = core_ramp([result, result + 2 * tolerance, first_chaotic],
                                        rig=default_run.rig)
    assert settled.lyapunov < 0 and settled.impacts > 0, settled
    assert above.lyapunov > 0, above
    assert chaotic.lyapunov > 0, chaotic


def test_the_report_gives_the_force_at_the_settled_point(default_run):
    settled = report(default_run)
    assert settled.amplitude == 11.4375 and settled.verified
    assert settled.line.startswith('controller: settled amplitude=11.4375 regime=periodic_impacts '
                                   'probes=17: settled on T_a = 11.4375 N m (regime periodic '
                                   'impacts, peak force ')
    summary = default_run.loop.forces.summary(11.4375)
    assert 400 < summary.peak_force < 700 and 100 < summary.rms_force < 300


def test_same_settings_same_run(default_run):
    again = run_offline(params=RK4)
    assert again.search.history == default_run.search.history
    assert report(again) == report(default_run) and again.chunks == default_run.chunks


def test_coming_back_from_chaos_is_confirmed_on_the_core():
    run = run_offline(SearchSettings(start_amplitude=8.0, coarse_step=2.0, tolerance=0.5,
                                     margin=0.25))
    search = run.search
    assert [p.amplitude for p in search.history] == [8, 10, 12, 11, 11.5, 11.25]
    assert search.history[-1].phase == 'confirm' and search.verified
    assert run.sim_time < 7.0
