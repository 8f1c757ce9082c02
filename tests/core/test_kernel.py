"""Kernel behaviour: chunk invariance, TE junctions, status codes, the paper's regimes."""

import math

import numpy as np
import pytest

from lapping_sim.core import kernel
from lapping_sim.core.errors import ParameterError
from lapping_sim.core.rig import LappingRig


def run_in_chunks(params, amplitude, sizes, decimation=7):
    rig = LappingRig(params)
    rig.amplitude = amplitude
    chunks = [rig.advance(n, decimation=decimation, lyapunov=True) for n in sizes]
    return rig, {name: np.concatenate([getattr(c, name) for c in chunks])
                 for name in ('time', 'x', 'x_dot', 'force', 'strobe_time', 'strobe_x')}, chunks


@pytest.mark.parametrize('amplitude', [10.0, 16.5])
def test_chunking_never_changes_the_trajectory(regimes, amplitude):
    """Bit for bit, even in chaos, where any round-off difference would grow."""
    total = 3 * 4572 + 1234
    one_rig, whole, (single,) = run_in_chunks(regimes, amplitude, [total])
    sizes = [1, 6, 997, 4572, 3, 4000, total - 1 - 6 - 997 - 4572 - 3 - 4000]
    many_rig, pieces, chunks = run_in_chunks(regimes, amplitude, sizes)
    for name, values in whole.items():
        assert values.shape == pieces[name].shape, name
        np.testing.assert_array_equal(pieces[name], values, err_msg=name)
    assert many_rig.steps == one_rig.steps == total
    assert sum(c.drive_side_impacts for c in chunks) == single.drive_side_impacts
    assert sum(c.back_side_impacts for c in chunks) == single.back_side_impacts
    assert max(c.peak_force for c in chunks) == single.peak_force
    assert len(pieces['strobe_x']) == 3


def test_samples_sit_on_the_global_step_grid(regimes):
    rig = LappingRig(regimes)
    first = rig.advance(10, decimation=4)
    second = rig.advance(10, decimation=4)
    steps = np.round(np.concatenate([first.time, second.time]) / rig.grid.step_seconds)
    np.testing.assert_array_equal(steps, [4, 8, 12, 16, 20])


def test_parabolic_te_is_continuous_with_a_kink_at_junctions():
    phase = np.array([0.0, 1 - 1e-12, 0.5, 0.25])
    shape, slope = np.empty(4), np.empty(4)
    kernel.transmission_error(kernel.TE_PARABOLIC, phase, shape, slope)
    assert shape[0] == pytest.approx(-1.0) and shape[1] == pytest.approx(-1.0)
    assert shape[2] == 1.0 and shape[3] == pytest.approx(0.5)
    assert slope[0] == pytest.approx(8.0) and slope[1] == pytest.approx(-8.0)


def test_parabolic_te_drives_the_linear_rig_like_its_fourier_series(table):
    """Across many junctions the no-separation response matches the TE's Fourier series."""
    params = table.replace(te_kind='parabolic', te_amplitude=5e-6)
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
    assert np.max(np.abs(chunk.x - x)) < 2e-7    # series truncated at n = 400


def test_nonfinite_state_stops_and_is_reported(regimes):
    rig = LappingRig(regimes)
    rig._state[kernel.S_V] = math.nan          # as a corrupted restart would leave it
    chunk = rig.advance(100)
    assert chunk.status == kernel.STATUS_NONFINITE and chunk.steps == 0


def test_bad_amplitude_is_refused(regimes):
    rig = LappingRig(regimes)
    for bad in (math.nan, -1.0, math.inf):
        with pytest.raises(ParameterError, match='ultrasonic_amplitude'):
            rig.amplitude = bad


def settle(params, amplitude, seconds=0.1, window=0.05):
    rig = LappingRig(params)
    rig.amplitude = amplitude
    rig.advance(rig.steps_for(seconds))
    return rig, rig.advance(rig.steps_for(window), decimation=3, lyapunov=True)


def test_paper_regimes_no_separation_without_ultrasound(regimes):
    rig, chunk = settle(regimes, 0.0)
    assert chunk.drive_side_impacts == chunk.back_side_impacts == 0
    assert chunk.x.min() > 1.0
    assert chunk.lyapunov_exponent < 0


def test_paper_regimes_periodic_drive_side_impacts_at_10(regimes):
    rig, chunk = settle(regimes, 10.0)
    mesh_cycles = chunk.steps / rig.grid.steps_per_mesh
    assert chunk.drive_side_impacts / mesh_cycles == pytest.approx(32, abs=1)
    assert chunk.back_side_impacts == 0
    assert np.ptp(chunk.strobe_x) < 1e-8             # period one mesh cycle
    assert chunk.lyapunov_exponent < 0


def test_paper_regimes_chaos_with_back_side_impacts_at_16_5(regimes):
    rig, chunk = settle(regimes, 16.5)
    assert chunk.back_side_impacts > 0 and chunk.drive_side_impacts > 0
    assert chunk.x.min() < -1.0
    assert np.ptp(chunk.strobe_x) > 0.5
    assert chunk.lyapunov_exponent > 0.01 * rig.derived.natural_angular_frequency


def test_paper_table_never_separates_and_moves_by_nanometres(table):
    rig, quiet = settle(table, 0.0, seconds=0.2, window=0.02)
    rig.amplitude = 16.5
    rig.advance(rig.steps_for(0.2))
    loud = rig.advance(rig.steps_for(0.02), decimation=3)
    assert loud.drive_side_impacts == loud.back_side_impacts == 0
    assert loud.x.min() > 1.0
    ultrasonic_motion = np.max(np.abs(loud.deflection - quiet.deflection))
    assert 1e-9 < ultrasonic_motion < 20e-9
