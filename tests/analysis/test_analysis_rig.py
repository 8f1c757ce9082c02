"""The paper's regimes on paper-regimes, judged from the published data alone.

The analysis sees only what a rig publishes (deflection and force samples,
strobes, per-chunk statistics); the model's tangent Lyapunov exponent, which
a real rig cannot publish, is used only as the reference it must agree with.
"""

import numpy as np
import pytest

from analysis_support import NODE_SAMPLE_RATE, rig_run
from lapping_sim.analysis.classify import (
    REGIME_CHAOTIC,
    REGIME_NO_SEPARATION,
    REGIME_PERIODIC_IMPACTS,
    ChunkStats,
    classify,
)
from lapping_sim.analysis.contact import CONTACT_DOUBLE_SIDED, CONTACT_NONE, CONTACT_SINGLE_SIDED


def verdict_of(run, with_counts=False):
    c = run.chunk
    stats = [ChunkStats(c.steps * run.step_seconds, c.drive_side_impacts,
                        c.back_side_impacts, c.peak_force, c.rms_force, c.min_deflection,
                        c.max_deflection)] if with_counts else ()
    return classify(c.deflection / run.backlash, c.force, run.sample_period, c.strobe_x,
                    c.strobe_x_dot, run.mesh_period, run.strobe_period, amplitude=run.amplitude,
                    time_since_change=run.settle_elapsed, chunk_stats=stats)


@pytest.mark.parametrize('with_counts', [False, True], ids=['samples only', 'with counts'])
def test_paper_regimes(with_counts):
    quiet, periodic, chaotic = (verdict_of(rig_run(a), with_counts) for a in (0.0, 10.0, 16.5))

    assert quiet.regime == REGIME_NO_SEPARATION and quiet.contact_type == CONTACT_NONE

    assert periodic.regime == REGIME_PERIODIC_IMPACTS and periodic.period == 1
    assert periodic.contact_type == CONTACT_SINGLE_SIDED
    assert periodic.back_side_impacts_per_mesh_cycle == 0.0
    # one drive-side impact per ultrasonic cycle: f_a / f_mesh = 32 per mesh cycle
    assert periodic.drive_side_impacts_per_mesh_cycle == pytest.approx(32.0, abs=0.1)

    # a periodic motion's exponent is not positive, and a fit on it would measure noise
    for verdict in (quiet, periodic):
        assert np.isnan(verdict.lyapunov_exponent) and np.isnan(verdict.lyapunov_fit_quality)
        assert 'Lyapunov not estimated: the motion is periodic' in verdict.evidence

    assert chaotic.regime == REGIME_CHAOTIC and chaotic.period == 0
    assert chaotic.contact_type == CONTACT_DOUBLE_SIDED
    assert chaotic.back_side_impacts_per_mesh_cycle > 0.5
    assert chaotic.zero_one_k > 0.9 and chaotic.lyapunov_exponent > 0
    assert chaotic.strobes >= 1000 and chaotic.window_length == pytest.approx(1.55, rel=0.01)


def test_paper_regimes_at_the_node_publish_rate():
    # 20 kHz samples alias the 21 kHz excitation; the strobes and per-step counts carry the verdict
    quiet, periodic, chaotic = (verdict_of(rig_run(a, sample_rate=NODE_SAMPLE_RATE), True)
                                for a in (0.0, 10.0, 16.5))
    assert quiet.regime == REGIME_NO_SEPARATION
    assert (periodic.regime, periodic.period, periodic.contact_type) == (
        REGIME_PERIODIC_IMPACTS, 1, CONTACT_SINGLE_SIDED)
    assert periodic.drive_side_impacts_per_mesh_cycle == pytest.approx(32.0, abs=0.1)
    assert (chaotic.regime, chaotic.contact_type) == (REGIME_CHAOTIC, CONTACT_DOUBLE_SIDED)
    assert chaotic.lyapunov_exponent > 0
    sampled = verdict_of(rig_run(10.0, sample_rate=NODE_SAMPLE_RATE))
    assert 'samples per impact' in sampled.evidence   # the sample-based count says it is sparse


def test_sample_rates_agree_with_per_step_counts():
    for amplitude in (10.0, 16.5):
        run = rig_run(amplitude)
        from_samples, from_counts = verdict_of(run), verdict_of(run, with_counts=True)
        for side in ('drive', 'back'):
            name = f'{side}_side_impacts_per_mesh_cycle'
            assert getattr(from_samples, name) == pytest.approx(getattr(from_counts, name),
                                                                rel=0.02, abs=0.01)


def test_force_character_follows_the_paper():
    # smooth and low / periodic sharp pulses / broadband with high peaks
    quiet, periodic, chaotic = (verdict_of(rig_run(a), True) for a in (0.0, 10.0, 16.5))
    assert quiet.spectral_entropy < periodic.spectral_entropy < chaotic.spectral_entropy
    assert chaotic.spectral_entropy > 0.6 and quiet.spectral_entropy < 0.3
    assert quiet.crest_factor < periodic.crest_factor < chaotic.crest_factor
    assert quiet.rms_force < periodic.rms_force and quiet.peak_force < periodic.peak_force


def test_data_exponent_matches_the_tangent_exponent_in_chaos():
    run = rig_run(16.5)
    estimate = verdict_of(run).lyapunov_exponent
    assert estimate == pytest.approx(run.chunk.lyapunov_exponent, rel=0.35)


SWEEP = np.round(np.arange(10.0, 19.01, 0.25), 2)   # N m: periodic, onset of chaos, windows


def test_chaos_verdict_agrees_with_the_tangent_exponent_over_a_sweep():
    """Chaotic from data <=> positive tangent exponent, at >= 95 % of the sweep.

    Points within 0.1 zeta w_n (754 1/s) of zero are excluded: there the
    finite-window tangent exponent sits at a bifurcation and its sign is not
    a property of the attractor (e.g. -10 1/s at a period-adding point).
    """
    compared, agreed, excluded, disagreements = 0, 0, [], []
    for amplitude in SWEEP:
        run = rig_run(float(amplitude))
        reference = run.chunk.lyapunov_exponent
        if abs(reference) < 0.1 * run.damping_rate:
            excluded.append(float(amplitude))
            continue
        verdict = verdict_of(run)
        compared += 1
        if (verdict.regime == REGIME_CHAOTIC) == (reference > 0):
            agreed += 1
        else:
            disagreements.append((float(amplitude), reference, verdict.regime_name))
    assert compared >= 0.8 * SWEEP.size, f'too many points excluded: {excluded}'
    assert agreed >= 0.95 * compared, f'disagreements: {disagreements}'
