"""Both integrators against analytic and independent scipy solutions."""

import math

import numpy as np
import pytest
from scipy.stats import ks_2samp

from lapping_sim.core.rig import LappingRig
import reference as ref

TE_CASES = [('none', 0.0), ('sine', 2.5e-6), ('parabolic', 10e-6)]


def linear_steady_state(rig, amplitude, tau):
    """x(tau) when the teeth never separate: x'' + 2 zeta x' + x - 1 = Fm + Fa sin - eps''."""
    d, zeta = rig.derived, rig.params.damping_ratio
    x = 1 + d.mean_force + 0 * tau
    for force, w in ((amplitude * d.ultrasonic_force_per_torque, d.frequency_ratio),
                     (d.te_ratio * d.mesh_frequency_ratio ** 2, d.mesh_frequency_ratio)):
        response = force / complex(1 - w * w, 2 * zeta * w)
        x = x + np.imag(response * np.exp(1j * w * tau))
    return x


@pytest.mark.parametrize('integrator, tolerance', [('exact', 1e-12), ('rk4', 1e-9)])
@pytest.mark.parametrize('amplitude', [0.0, 16.5])
def test_linear_case_matches_analytic_steady_state(table, amplitude, integrator, tolerance):
    rig = LappingRig(table.replace(integrator=integrator))
    rig.amplitude = amplitude
    rig.advance(rig.steps_for(0.2))            # 820 natural periods: transient below 1e-13
    chunk = rig.advance(rig.steps_for(0.01), decimation=7)
    assert chunk.drive_side_impacts == chunk.back_side_impacts == 0
    assert chunk.x.min() > 1.0
    tau = chunk.time * rig.derived.natural_angular_frequency
    assert np.max(np.abs(chunk.x - linear_steady_state(rig, amplitude, tau))) < tolerance


def against_dop853(params, amplitude, seconds=3e-3, decimation=1):
    rig = LappingRig(params)
    rig.amplitude = amplitude
    chunk = rig.advance(rig.steps_for(seconds), decimation=decimation)
    truth = ref.reduced(params, rig.derived, amplitude, rig.time * (1 + 1e-9), *rig.equilibrium())
    return np.abs(chunk.x - truth(chunk.time) / params.backlash), chunk, truth


@pytest.mark.parametrize('te_kind, te_amplitude', TE_CASES)
@pytest.mark.parametrize('amplitude', [0.0, 10.0])
def test_exact_matches_dop853_to_round_off(regimes, te_kind, te_amplitude, amplitude):
    params = regimes.replace(te_kind=te_kind, te_amplitude=te_amplitude)
    error, chunk, truth = against_dop853(params, amplitude)
    assert error.max() < 1e-10
    assert (chunk.drive_side_impacts, chunk.back_side_impacts) == (truth.drive_impacts,
                                                                    truth.back_impacts)
    if amplitude:
        assert chunk.drive_side_impacts > 50     # impacting throughout the 3 ms


@pytest.mark.parametrize('te_kind, te_amplitude', TE_CASES)
def test_exact_matches_dop853_in_chaos_up_to_the_predictability_horizon(
        regimes, te_kind, te_amplitude):
    """In chaos a round-off difference grows 1e4-fold in about 0.5 ms (two exact runs on
    different step grids part at 1e-10 after 0.8 ms): 1e-10 holds over the first 0.4 ms,
    and both solutions strike the same flanks the same number of times over 1.2 ms, while
    they still follow one orbit (1e-4)."""
    params = regimes.replace(te_kind=te_kind, te_amplitude=te_amplitude)
    error, chunk, truth = against_dop853(params, 16.5, seconds=1.2e-3)
    assert error[chunk.time <= 0.4e-3].max() < 1e-10
    assert error.max() < 1e-4
    assert (chunk.drive_side_impacts, chunk.back_side_impacts) == (truth.drive_impacts,
                                                                    truth.back_impacts)
    assert chunk.back_side_impacts > 0


@pytest.mark.parametrize('te_kind, te_amplitude', [('sine', 2.5e-6), ('parabolic', 10e-6)])
def test_rk4_matches_dop853_and_stays_fourth_order(regimes, te_kind, te_amplitude):
    params = regimes.replace(te_kind=te_kind, te_amplitude=te_amplitude, integrator='rk4')
    coarse, chunk, _ = against_dop853(params, 10.0, decimation=5)
    fine, _, _ = against_dop853(params.replace(steps_per_period=200), 10.0, decimation=10)
    assert chunk.drive_side_impacts > 30          # impacting motion throughout the 3 ms
    assert coarse.max() < 2e-5
    # halving the step divides the error by about 2^4 = 16; a kink handled to
    # first or second order would give 2 to 4
    assert coarse.max() / fine.max() > 12


@pytest.mark.parametrize('te_kind, te_amplitude', TE_CASES)
def test_exact_and_rk4_agree_within_rk4s_own_error(regimes, te_kind, te_amplitude):
    params = regimes.replace(te_kind=te_kind, te_amplitude=te_amplitude)
    exact, exact_chunk, _ = against_dop853(params, 10.0)
    rig = LappingRig(params.replace(integrator='rk4'))
    rig.amplitude = 10.0
    rk4 = rig.advance(rig.steps_for(3e-3))
    truth = ref.reduced(params, rig.derived, 10.0, rig.time * (1 + 1e-9), *rig.equilibrium())
    rk4_error = np.abs(rk4.x - truth(rk4.time) / params.backlash).max()
    # the exact samples interpolated onto the RK4 grid would add their own error:
    # compare where both grids have samples (every 30th RK4 step is 1e-5 s)
    common = np.isclose(rk4.time[:, None], exact_chunk.time[None, :], rtol=0, atol=1e-12)
    i, j = np.nonzero(common)
    assert len(i) >= 3
    assert np.abs(rk4.x[i] - exact_chunk.x[j]).max() <= 1.5 * rk4_error + 1e-10
    assert rk4.drive_side_impacts == exact_chunk.drive_side_impacts


@pytest.mark.parametrize('integrator, tolerance', [('exact', 1e-9), ('rk4', 1e-4)])
def test_reduced_equation_equals_two_body_equations(regimes, integrator, tolerance):
    rig = LappingRig(regimes.replace(integrator=integrator))
    rig.amplitude = 10.0
    chunk = rig.advance(rig.steps_for(3e-3), decimation=5)
    delta = ref.two_body(regimes, rig.derived, 10.0, rig.time * (1 + 1e-9), *rig.equilibrium())
    assert chunk.drive_side_impacts > 30
    assert np.max(np.abs(chunk.x - delta(chunk.time) / regimes.backlash)) < tolerance


@pytest.mark.parametrize('integrator, tolerance', [('exact', 2e-7), ('rk4', 2e-7)])
def test_parabolic_te_drives_the_linear_rig_like_its_fourier_series(table, integrator, tolerance):
    """Across many junctions the no-separation response matches the TE's Fourier series."""
    params = table.replace(te_kind='parabolic', te_amplitude=5e-6, integrator=integrator)
    rig = LappingRig(params)
    rig.advance(rig.steps_for(0.2))
    chunk = rig.advance(rig.steps_for(0.02), decimation=11)
    d, zeta = rig.derived, params.damping_ratio
    tau = chunk.time * d.natural_angular_frequency
    # eps(p) = eps_a (1 - 8 (p - 1/2)^2) = eps_a/3 - sum_n 8 eps_a/(pi n)^2 cos(2 pi n p).
    # u = x + eps is smooth, so its series converges fast; x = u - eps exactly.
    u = 1 + d.mean_force + d.te_ratio / 3 + 0 * tau
    for n in range(1, 400):
        w = n * d.mesh_frequency_ratio
        coefficient = -8 * d.te_ratio / (math.pi * n) ** 2
        u += np.real(coefficient * complex(1, 2 * zeta * w) / complex(1 - w * w, 2 * zeta * w)
                     * np.exp(1j * w * tau))
    phase = (tau * d.mesh_frequency_ratio / (2 * math.pi)) % 1.0
    x = u - d.te_ratio * (1 - 8 * (phase - 0.5) ** 2)
    assert chunk.x.min() > 1.0
    assert np.max(np.abs(chunk.x - x)) < tolerance    # series truncated at n = 400


def chaos_statistics(params, strobes=1000):
    rig = LappingRig(params)
    rig.amplitude = 16.5
    rig.advance(rig.steps_for(0.05))
    chunk = rig.advance(round(strobes * rig.grid.steps_per_strobe), decimation=1000)
    cycles = chunk.steps / rig.grid.steps_per_mesh
    return chunk, chunk.drive_side_impacts / cycles, chunk.back_side_impacts / cycles


def test_exact_and_rk4_agree_statistically_in_chaos(regimes):
    """Over 1000 strobes the two methods give the same impact rates per flank and the same
    distribution of strobe x (the trajectories themselves part within a millisecond)."""
    exact, exact_drive, exact_back = chaos_statistics(regimes)
    rk4, rk4_drive, rk4_back = chaos_statistics(regimes.replace(integrator='rk4'))
    assert len(exact.strobe_x) == len(rk4.strobe_x) == 1000
    assert exact_drive == pytest.approx(rk4_drive, rel=0.03)
    assert exact_back == pytest.approx(rk4_back, rel=0.10)
    assert ks_2samp(exact.strobe_x, rk4.strobe_x).pvalue > 0.001
    assert np.std(exact.strobe_x) == pytest.approx(np.std(rk4.strobe_x), rel=0.1)


@pytest.mark.parametrize('amplitude, missed', [(0.0, 1e-9), (10.0, 1e-5)])
def test_exact_chunk_statistics_are_the_extremes_not_samples(regimes, amplitude, missed):
    """Peak force and deflection extremes of a 10 us-step chunk equal the extremes sampled
    every 10 ns on a 1000 times finer grid (periodic motion: both grids give one orbit).
    At 0 N m every mesh cycle's turn equals the last, and most are not searched
    (exact.EXTREME_TOLERANCE)."""
    stats = []
    for sample_rate in (1e5, 1e8):
        rig = LappingRig(regimes, sample_rate=sample_rate)
        rig.amplitude = amplitude
        rig.advance(rig.steps_for(0.02))
        stats.append(rig.advance(rig.steps_for(3e-3)))
    coarse, fine = stats
    assert coarse.peak_force == pytest.approx(np.abs(fine.force).max(), rel=1e-6)
    assert coarse.peak_force == pytest.approx(fine.peak_force, rel=1e-11)
    assert coarse.max_deflection == pytest.approx(fine.deflection.max(), rel=1e-6)
    assert coarse.min_deflection == pytest.approx(fine.min_deflection, rel=1e-10)
    # the samples of the coarse chunk alone miss the peak between them (at 0 N m the slow
    # TE motion by 2e-8 of it)
    assert np.abs(coarse.force).max() < coarse.peak_force * (1 - missed)
