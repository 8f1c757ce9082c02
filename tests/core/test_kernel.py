"""Kernel behaviour: chunk invariance, TE junctions, status codes, the paper's regimes."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from lapping_sim.core import exact
from lapping_sim.core.errors import ParameterError
from lapping_sim.core.exact.closed_form import Forcing, Segment
from lapping_sim.core.exact.crossings import LastEvaluation, taylor_root
from lapping_sim.core.exact.extremes import septic_peak as exact_septic_peak
from lapping_sim.core.kernel_interface import (
    I_STEPS,
    S_V,
    STATUS_NONFINITE,
    STATUS_OK,
    TE_PARABOLIC,
    new_buffers,
)
from lapping_sim.core.rig import LappingRig
from lapping_sim.core.rk4 import transmission_error


def run_in_chunks(params, amplitude, sizes, decimation=7, lyapunov=True):
    rig = LappingRig(params)
    rig.amplitude = amplitude
    chunks = [rig.advance(n, decimation=decimation, lyapunov=lyapunov) for n in sizes]
    return rig, {name: np.concatenate([getattr(c, name) for c in chunks])
                 for name in ('time', 'x', 'x_dot', 'force', 'strobe_time', 'strobe_x')}, chunks


CHUNK_SIZES = [1, 6, 997, 4572, 3, 4000]


@pytest.mark.parametrize('lyapunov', [True, False])
@pytest.mark.parametrize('integrator', ['exact', 'rk4'])
@pytest.mark.parametrize('amplitude, changes', [
    (0.0, {}), (0.0, {'te_kind': 'parabolic', 'te_amplitude': 10e-6}), (10.0, {}), (16.5, {}),
    (16.5, {'te_kind': 'parabolic', 'te_amplitude': 10e-6}),
    (16.5, {'mesh_frequency': 656.3}), (16.5, {'poincare_section': 'ultrasonic'}),
    (16.5, {'mesh_frequency': 656.3, 'te_kind': 'parabolic', 'te_amplitude': 10e-6,
            'poincare_section': 'ultrasonic'})])
def test_chunking_never_changes_the_trajectory(regimes, amplitude, changes, integrator, lyapunov):
    """Bit for bit, even in chaos, where any round-off difference would grow; also with
    no common period (656.3 Hz), with strobes or junctions off the step grid, and in a
    settled contact (0 N m: the exact kernel's runs of whole steps cut by chunks), with
    and without the tangent (the settled runs have a loop for each)."""
    params = regimes.replace(integrator=integrator, **changes)
    # the exact step is 30 RK4 steps: keep the counts of strobes
    scale = 1 if integrator == 'rk4' else 15
    sizes = [max(1, n // scale) for n in CHUNK_SIZES]
    total = sum(sizes) + 5000 // scale
    one_rig, whole, (single,) = run_in_chunks(params, amplitude, [total], 1, lyapunov)
    many_rig, pieces, chunks = run_in_chunks(params, amplitude, sizes + [total - sum(sizes)], 1,
                                             lyapunov)
    for name, values in whole.items():
        assert values.shape == pieces[name].shape, name
        np.testing.assert_array_equal(pieces[name], values, err_msg=name)
    assert many_rig.steps == one_rig.steps == total
    assert many_rig.state() == one_rig.state()
    assert many_rig.fingerprint() == one_rig.fingerprint()   # the tangent and its growth too
    assert sum(c.drive_side_impacts for c in chunks) == single.drive_side_impacts
    assert sum(c.back_side_impacts for c in chunks) == single.back_side_impacts
    # each chunk's peak is exact to the kernel's tolerance (RK4's: its step ends, exactly)
    tolerance = (exact.EXTREME_TOLERANCE * one_rig.derived.force_scale if integrator == 'exact'
                 else 0)
    assert max(c.peak_force for c in chunks) == pytest.approx(single.peak_force, rel=0,
                                                              abs=tolerance)
    assert len(pieces['strobe_x']) >= 3


def _exact_kernel_counts(params, amplitude, with_tangent):
    """The exact kernel's work counters over 0.1 s (after 0.05 s to settle) at amplitude,
    from a call of advance_exact itself; and the steps it was asked for."""
    rig = LappingRig(params.replace(integrator='exact'))
    rig.amplitude = amplitude
    rig.advance(rig.steps_for(0.05))
    n, g = rig.steps_for(0.1), rig.grid
    buffers = new_buffers(n, 1, g.strobe_steps, 1.0 / g.steps_per_strobe,
                          int_slots=exact.N_EXACT_INT_STATS)
    status = exact.advance_exact(rig._state, rig._clock, rig._coefficients,
                                 (rig._te_code, g.strobe_steps, g.mesh_steps), n, 1,
                                 with_tangent, buffers)
    assert status == STATUS_OK
    return n, buffers[3]


@pytest.mark.parametrize('with_tangent', [False, True])
def test_a_quiet_rig_runs_on_the_exact_kernels_settled_path(regimes, with_tangent):
    """At 0 N m the contact never separates: once certified settled, nearly every step is
    taken in _settled_run (its speed is the exact kernel's at 0 N m, which only benchmarks
    would otherwise notice lost). Turns of x and W that cannot beat the running extremes
    stay in it; the first of a call leaves it (measured: 5 steps of 10041 outside, 2 slow,
    2 searches)."""
    n, counts = _exact_kernel_counts(regimes, 0.0, with_tangent)
    assert counts[I_STEPS] == n
    assert counts[exact.I_SETTLED_STEPS] > 0.999 * n
    assert counts[exact.I_SLOW_STEPS] < 0.001 * n
    assert 0 < counts[exact.I_SEARCHES] < 0.001 * n   # the chunk's extremes are searched once
    assert counts[exact.I_CROSSINGS] == 0


def septic_peak(*ends: float) -> float:
    """The septic screen's peak of one interval: f0..f3 at its start, g0..g3 at its end,
    length."""
    return exact_septic_peak(tuple(ends[:4]), tuple(ends[4:8]), ends[8])


def test_the_septic_screen_is_exact_for_a_septic_and_within_its_remainder_for_a_sine():
    """septic_peak interpolates f and three derivatives at both ends: a polynomial of
    degree 7 is its own interpolant (its maximum found from above, to 1e-8), one that turns
    three times is refused (NaN: searched), and for A sin(w t + p) the maximum A lies within
    A w^8 (L / 2)^8 / 8! of it."""
    f = np.polynomial.Polynomial([0.3, 0.9, -1.1, 0.2, 0.05, -0.02, 0.004, -0.0007])
    for length in (1.0, 1.6):
        assert f.deriv()(0.0) > 0.0 > f.deriv()(length)
        ends = [f.deriv(k)(tau) if k else f(tau) for tau in (0.0, length) for k in range(4)]
        turns = [r.real for r in f.deriv().roots() if abs(r.imag) < 1e-12 and 0 < r.real < length]
        assert len(turns) == 1
        # from above: three Newton steps, then twice the quadratic model's correction
        assert 0.0 <= septic_peak(*ends, length) - f(turns[0]) < 1e-8
    # three turns: maxima at 0.1 and 0.8, the second ten times higher, and Newton from the
    # chord root would find the first (measured: 0.0010 against 0.0096); a search instead
    g = np.polynomial.Polynomial.fromroots([0.1, 0.3, 0.8]).integ() * -1.0
    g_ends = [g.deriv(k)(tau) if k else g(tau) for tau in (0.0, 1.0) for k in range(4)]
    assert g(0.8) > 9 * g(0.1) > 0 and math.isnan(septic_peak(*g_ends, 1.0))
    for amplitude, w, phase, length in [(0.3, 0.7, 0.4, 1.877), (1.0, 1.0, -0.2, 2.5)]:
        derivs = [amplitude * w ** k * math.sin(w * tau + phase + k * math.pi / 2)
                  for tau in (0.0, length) for k in range(4)]
        bound = amplitude * w ** 8 * (length / 2) ** 8 / math.factorial(8)
        peak = septic_peak(*derivs, length)
        assert abs(peak - amplitude) <= bound
        assert abs(peak - amplitude) > 1e-3 * bound   # not exact: the bound is what holds


def test_the_taylor_root_of_a_free_contact_is_its_crossing_to_round_off():
    """The Taylor root from a point shortly before a crossing, for a free damped contact
    (x'' + 2 zeta x' + x = 0, no forcing: x = A exp(-zeta t) cos(w t)), against the
    crossing of that closed form found by scipy's brentq: the root and x' there to
    round-off, though Newton stops after the step that settles it."""
    zeta, amplitude = 0.04, 0.5
    w = math.sqrt(1.0 - zeta * zeta)

    def state(t: float) -> tuple[float, float]:
        decay = amplitude * math.exp(-zeta * t)
        return decay * math.cos(w * t), -decay * (zeta * math.cos(w * t) + w * math.sin(w * t))

    boundary = 0.2
    crossing = brentq(lambda t: state(t)[0] - boundary, 0.0, 2.0, xtol=1e-17, rtol=1e-15)
    for before in (3e-3, 1e-3):
        r = crossing - before
        xr, vr = state(r)
        # Halley's step from r, as the kernel takes it before the polynomial
        bend = -2.0 * zeta * vr - xr
        step = -(xr - boundary) / vr
        delta = step / (1.0 + 0.5 * bend * step / vr)
        # no forcing: Fa = 0, te_force = 0 (Omega 0.7, nu 0.02 only turn the phases)
        forcing = Forcing(zeta, w, 2.0 * zeta, 0.7, 0.02, 0.0, 0.0, 1.0)
        segment = Segment(True, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, (1.0, 0.0, 1.0, 0.0))
        settled, root, (polished, v_root, _) = taylor_root(
            LastEvaluation(r, xr, vr, (1.0, 0.0, 1.0, 0.0)), delta, boundary, (r, r + 0.1),
            2 * amplitude, segment, forcing)
        assert settled and polished
        assert abs(root - crossing) < 4e-16 * crossing
        assert abs(v_root - state(crossing)[1]) < 1e-15


@pytest.mark.parametrize('omega, nu', [(0.7000025968306723, 0.021875), (10.0, 0.3)])
def test_the_node_table_holds_the_closed_form_transitions_at_every_node(omega, nu):
    """The node table against the closed forms (the gap's through expm1, the contact's damped
    oscillator) and cos, sin at every node, to round-off (the kernel needs 1e-12), over the
    default rig's 21 nodes and the 190 of a fast drive. The reference's own (t - phi1) /
    (2 zeta) loses a few ulps of its value to cancellation; the kernel takes the gap's
    series there."""
    h, zeta = 1.877321978911208, 0.04
    damped = math.sqrt(1.0 - zeta * zeta)
    n_nodes = math.ceil((max(1.0, omega, nu) + 2.0 * zeta) * h / (2.0 * exact.NODE_RHO))
    nodes = exact.node_table(h, zeta, damped, omega, nu)
    assert nodes.shape == (n_nodes + 1, 17)
    for j in range(n_nodes + 1):
        t = h * j / n_nodes
        phi1 = -math.expm1(-2.0 * zeta * t) / (2.0 * zeta)
        gap = [1.0, phi1, 0.0, math.exp(-2.0 * zeta * t), (t - phi1) / (2.0 * zeta), phi1]
        e, c, s = math.exp(-zeta * t), math.cos(damped * t), math.sin(damped * t) / damped
        contact = [e * (c + zeta * s), e * s, -e * s, e * (c - zeta * s), 1.0 - e * (c + zeta * s),
                   e * s]
        turns = [math.cos(omega * t), math.sin(omega * t), math.cos(nu * t), math.sin(nu * t)]
        assert nodes[j, 0] == t
        np.testing.assert_allclose(nodes[j, 1:], gap + contact + turns, rtol=4e-15, atol=1e-15)


def test_the_septic_screen_leaves_few_extremum_searches_at_10_n_m(regimes):
    """At 10 N m (an impact per ultrasonic cycle) the cubic screen leaves nearly every turn
    of x and W to a search (measured 0.177 per step without the septic screen); the septic
    rules out all but the turns within about 5e-6 b of the running extremes (0.020 per
    step)."""
    n, counts = _exact_kernel_counts(regimes, 10.0, False)
    assert counts[exact.I_CROSSINGS] > 0.4 * n
    assert 0 < counts[exact.I_SEARCHES] < 0.05 * n


def test_a_pooled_sample_buffer_is_reused_only_once_no_chunk_holds_it(regimes):
    rig = LappingRig(regimes)
    rig.amplitude = 16.5
    kept = rig.advance(3000)
    copy = kept.x.copy()
    for _ in range(4):  # chunks dropped at once may share one buffer; the kept one may not
        rig.advance(3000)
    assert np.array_equal(kept.x, copy)
    # (the pool keeps its buffers alive, so equal ids are the same buffer)
    buffers = {id(rig.advance(3000).x.base) for _ in range(3)}
    assert len(buffers) == 1 and id(kept.x.base) not in buffers


def test_a_chunks_cost_stays_flat_at_a_mesh_frequency_without_common_period(regimes):
    """At 656.3 Hz (no common period with 21 kHz) a 10 ms chunk after 60 s of simulated time
    does the same work as the first: the phases come from the step index, not a replay."""
    params = regimes.replace(mesh_frequency=656.3)
    rig = LappingRig(params)
    early = rig.advance(rig.steps_for(0.01))
    rig.set_state(*rig.state(), step=rig.steps_for(60.0))   # jump the clock to 60 s
    late = rig.advance(rig.steps_for(0.01))
    assert late.steps == early.steps
    assert late.strobe_time[0] > 60.0
    assert len(late.strobe_time) == len(early.strobe_time)
    # at 16.5 N m (chaos) the work per chunk is the crossings' work, at 1 s as at 60 s
    loud = regimes.replace(mesh_frequency=656.3, ultrasonic_amplitude=16.5)
    work = []
    for seconds in (1.0, 60.0):
        rig = LappingRig(loud)
        rig.set_state(*rig.equilibrium(), step=rig.steps_for(seconds))
        rig.advance(rig.steps_for(0.05))
        work.append(sum(rig.advance(rig.steps_for(0.01)).evaluations for _ in range(10)))
    assert 0.8 < work[1] / work[0] < 1.25


def test_rk4_replays_at_most_a_resync_block(regimes):
    """The RK4 kernel, too, starts a chunk from the step index: its phases at a late step
    equal those reached by integrating up to it."""
    params = regimes.replace(integrator='rk4', mesh_frequency=656.3)
    rig = LappingRig(params)
    rig.amplitude = 5.0
    rig.advance(12345)
    x, x_dot = rig.state()
    jumped = LappingRig(params)
    jumped.amplitude = 5.0
    jumped.set_state(x, x_dot, step=12345)
    a, b = rig.advance(777, decimation=1), jumped.advance(777, decimation=1)
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12)


@pytest.mark.parametrize('integrator', ['exact', 'rk4'])
def test_samples_sit_on_the_global_step_grid(regimes, integrator):
    rig = LappingRig(regimes.replace(integrator=integrator))
    first = rig.advance(10, decimation=4)
    second = rig.advance(10, decimation=4)
    steps = np.round(np.concatenate([first.time, second.time]) / rig.grid.step_seconds)
    np.testing.assert_array_equal(steps, [4, 8, 12, 16, 20])


def test_parabolic_te_is_continuous_with_a_kink_at_junctions():
    phase = np.array([0.0, 1 - 1e-12, 0.5, 0.25])
    shape, slope = np.empty(4), np.empty(4)
    transmission_error(TE_PARABOLIC, phase, shape, slope)
    assert shape[0] == pytest.approx(-1.0) and shape[1] == pytest.approx(-1.0)
    assert shape[2] == 1.0 and shape[3] == pytest.approx(0.5)
    assert slope[0] == pytest.approx(8.0) and slope[1] == pytest.approx(-8.0)


@pytest.mark.parametrize('integrator', ['exact', 'rk4'])
def test_nonfinite_state_stops_and_is_reported(regimes, integrator):
    rig = LappingRig(regimes.replace(integrator=integrator))
    rig._state[S_V] = math.nan          # as a corrupted restart would leave it
    chunk = rig.advance(100)
    assert chunk.status == STATUS_NONFINITE and chunk.steps == 0


def test_bad_amplitude_is_refused(regimes):
    rig = LappingRig(regimes)
    for bad in (math.nan, -1.0, math.inf):
        with pytest.raises(ParameterError, match='ultrasonic_amplitude'):
            rig.amplitude = bad


@pytest.fixture(params=['exact', 'rk4'])
def integrator(request):
    return request.param


def settle(params, amplitude, seconds=0.1, window=0.05, decimation=3):
    rig = LappingRig(params)
    rig.amplitude = amplitude
    rig.advance(rig.steps_for(seconds))
    return rig, rig.advance(rig.steps_for(window), decimation=decimation, lyapunov=True)


def test_paper_regimes_no_separation_without_ultrasound(regimes, integrator):
    rig, chunk = settle(regimes.replace(integrator=integrator), 0.0)
    assert chunk.drive_side_impacts == chunk.back_side_impacts == 0
    assert chunk.x.min() > 1.0
    assert chunk.lyapunov_exponent < 0


def test_paper_regimes_periodic_drive_side_impacts_at_10(regimes, integrator):
    rig, chunk = settle(regimes.replace(integrator=integrator), 10.0)
    mesh_cycles = chunk.steps / rig.grid.steps_per_mesh
    assert chunk.drive_side_impacts / mesh_cycles == pytest.approx(32, abs=1)
    assert chunk.back_side_impacts == 0
    assert np.ptp(chunk.strobe_x) < 1e-8             # period one mesh cycle
    assert chunk.lyapunov_exponent < 0


def test_paper_regimes_chaos_with_back_side_impacts_at_16_5(regimes, integrator):
    rig, chunk = settle(regimes.replace(integrator=integrator), 16.5)
    assert chunk.back_side_impacts > 0 and chunk.drive_side_impacts > 0
    assert chunk.x.min() < -1.0
    assert np.ptp(chunk.strobe_x) > 0.5
    assert chunk.lyapunov_exponent > 0.01 * rig.derived.natural_angular_frequency


def test_paper_table_never_separates_and_moves_by_nanometres(table, integrator):
    rig, quiet = settle(table.replace(integrator=integrator), 0.0, seconds=0.2, window=0.02,
                        decimation=1)
    rig.amplitude = 16.5
    rig.advance(rig.steps_for(0.2))     # both chunks start at whole mesh and ultrasonic cycles
    loud = rig.advance(rig.steps_for(0.02))
    assert loud.drive_side_impacts == loud.back_side_impacts == 0
    assert loud.x.min() > 1.0
    ultrasonic_motion = np.max(np.abs(loud.deflection - quiet.deflection))
    assert 1e-9 < ultrasonic_motion < 20e-9


def test_a_borrowed_view_is_the_array_itself():
    """kernel_interface.borrowed: what the view reads and writes is the array, held by the
    caller (the kernels' tables and buffers)."""
    from numba import njit

    from lapping_sim.core.kernel_interface import borrowed

    @njit
    def double_through_view(values):
        view = borrowed(values)
        for i in range(view.shape[0]):
            view[i] *= 2.0
        return view.sum()

    values = np.arange(5.0)
    assert double_through_view(values) == 20.0
    np.testing.assert_array_equal(values, [0.0, 2.0, 4.0, 6.0, 8.0])
