"""The kernel against analytic and independent scipy solutions."""

import numpy as np
import pytest

import reference as ref
from lapping_sim.core.rig import LappingRig


def linear_steady_state(rig, amplitude, tau):
    """x(tau) when the teeth never separate: x'' + 2 zeta x' + x - 1 = Fm + Fa sin - eps''."""
    d, zeta = rig.derived, rig.params.damping_ratio
    x = 1 + d.mean_force + 0 * tau
    for force, w in ((amplitude * d.ultrasonic_force_per_torque, d.frequency_ratio),
                     (d.te_ratio * d.mesh_frequency_ratio ** 2, d.mesh_frequency_ratio)):
        response = force / complex(1 - w * w, 2 * zeta * w)
        x = x + np.imag(response * np.exp(1j * w * tau))
    return x


@pytest.mark.parametrize('amplitude', [0.0, 16.5])
def test_linear_case_matches_analytic_steady_state(table, amplitude):
    rig = LappingRig(table)
    rig.amplitude = amplitude
    rig.advance(rig.steps_for(0.2))            # 820 natural periods: transient below 1e-13
    chunk = rig.advance(rig.steps_for(0.01), decimation=7)
    assert chunk.drive_side_impacts == chunk.back_side_impacts == 0
    assert chunk.x.min() > 1.0
    tau = chunk.time * rig.derived.natural_angular_frequency
    assert np.max(np.abs(chunk.x - linear_steady_state(rig, amplitude, tau))) < 1e-9


def impacting_error(params, steps_per_period, amplitude, seconds=3e-3):
    rig = LappingRig(params.replace(steps_per_period=steps_per_period))
    rig.amplitude = amplitude
    chunk = rig.advance(rig.steps_for(seconds), decimation=max(1, steps_per_period // 20))
    truth = ref.reduced(params, rig.derived, amplitude, seconds * 1.02, *rig.equilibrium())
    return np.max(np.abs(chunk.x - truth(chunk.time) / params.backlash)), chunk


@pytest.mark.parametrize('te_kind, te_amplitude', [('sine', 2.5e-6), ('parabolic', 10e-6)])
def test_impacting_motion_matches_dop853_and_stays_fourth_order(regimes, te_kind, te_amplitude):
    params = regimes.replace(te_kind=te_kind, te_amplitude=te_amplitude)
    coarse, chunk = impacting_error(params, 100, 10.0)
    fine, _ = impacting_error(params, 200, 10.0)
    assert chunk.drive_side_impacts > 30          # impacting motion throughout the 3 ms
    assert coarse < 2e-5
    # halving the step divides the error by about 2^4 = 16; a kink handled to
    # first or second order would give 2 to 4
    assert coarse / fine > 12


def test_reduced_equation_equals_two_body_equations(regimes):
    rig = LappingRig(regimes)
    rig.amplitude = 10.0
    chunk = rig.advance(rig.steps_for(3e-3), decimation=5)
    delta = ref.two_body(regimes, rig.derived, 10.0, 3.1e-3, *rig.equilibrium())
    assert chunk.drive_side_impacts > 30
    assert np.max(np.abs(chunk.x - delta(chunk.time) / regimes.backlash)) < 1e-4
