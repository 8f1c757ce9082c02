"""Runs of whole steps in a settled contact.

A contact is settled once the homogeneous part's (x, x') norm, which only decays, is within
the margin by which the constant force less the harmonics' amplitudes keeps x off the
boundary (closed_form.R_SETTLED): it then holds for the rest of the call, so a step needs
no crossing certificate. The run goes on until a step's x or W could turn to an extremum
that counts, or a tooth-pair junction comes: advance_exact takes that step.
"""

from __future__ import annotations

from numba import njit

from lapping_sim.core.exact.closed_form import (
    R_CONSTANT,
    R_FORCED4,
    R_FORCED5,
    contact_w_rate,
    homogeneous_curvature,
    phases_at,
    segment_from,
    whole_step,
    whole_step_tangent,
)
from lapping_sim.core.exact.extremes import cubic_screen, higher_bounds
from lapping_sim.core.kernel_interface import Recording, Statistics, Tangent, borrowed, close_step


@njit(cache=True, inline='always')
def _turn_cannot_count(turns, ends, w_rates, region, phases, extremes, table, forcing):
    """Whether no interior extremum of x or W (turns: whether each turns) in a whole
    contact step can beat the running extremes by more than the tolerance: the cubic
    screen, as the slow step screens a segment."""
    x, v = ends[0], ends[1]
    segment = segment_from(region, x, v, phases, table, forcing)
    ri = region + 1
    bounds45 = higher_bounds(True, homogeneous_curvature(segment, forcing.two_zeta),
                             (table[ri, R_FORCED4], table[ri, R_FORCED5]), forcing.two_zeta)
    need_x, need_w = cubic_screen(turns, ends, w_rates, bounds45, region, extremes,
                                  forcing.two_zeta)
    return not (need_x or need_w)


@njit(cache=True, inline='always')
def _settled_steps(limit, carried, region, tally, call, arrays, kind):
    """Whole steps on in a settled contact, at most limit of them (see the module doc);
    their ends recorded as advance_exact records them. carried: (x, x', the Tangent, step
    index, phases, W' at the step start); tally: (Statistics, Recording); arrays: the
    region table, the whole-step rows, the sample and strobe buffers; kind:
    (with_tangent, parabolic), constants of each compiled loop. Returns the steps taken,
    carried and tally as they are after them. The values carried round the loop are
    scalars: LLVM keeps a tuple carried round a loop as one aggregate, which cost this
    loop a third of its speed."""
    with_tangent, parabolic = kind
    x, v, tangent, k, phases, w_rate = carried
    ca, sa, ce, se = phases
    tu, tv, log_growth = tangent
    peak, sum_squares, min_x, max_x = tally[0]
    n_samples, n_strobes, to_sample, to_strobe = tally[1]
    table, rows, samples, strobes = arrays
    forcing = call.forcing
    two_zeta = forcing.two_zeta
    ri = region + 1
    constant = table[ri, R_CONSTANT]
    ran = 0
    while ran < limit:
        k1 = k + 1
        if parabolic and (call.steps_per_mesh == 0 or k1 % call.steps_per_mesh == 0):
            break     # a junction may fall in this step: advance_exact takes it
        phases = (ca, sa, ce, se)
        phases1 = phases_at(k1, phases, call.rotation, call.cycles)
        # the same helpers as advance_exact's fast step: the same numbers, bit for bit
        xe, ve = whole_step(rows, ri, x, v, phases)
        turn_x = not ((v > 0.0 and ve > 0.0) or (v < 0.0 and ve < 0.0))
        w_rate_end = contact_w_rate(constant, xe, ve, phases1[1], phases1[3], forcing)
        turn_w = w_rate * region > 0.0 > w_rate_end * region
        if (turn_x or turn_w) and not _turn_cannot_count(
                (turn_x, turn_w), (x, v, xe, ve, call.h), (w_rate, w_rate_end), region, phases,
                (max_x, min_x, peak), table, forcing):
            break
        w_rate = w_rate_end
        if with_tangent:
            tu, tv, log_growth = whole_step_tangent(rows, ri, Tangent(tu, tv, log_growth))
        x, v = xe, ve
        k = k1
        ca, sa, ce, se = phases1
        ran += 1
        w = two_zeta * v + (x - region)    # as advance_exact takes it in contact
        statistics, recording, tangent = close_step(
            k, x, v, w, Statistics(peak, sum_squares, min_x, max_x),
            Recording(n_samples, n_strobes, to_sample, to_strobe), Tangent(tu, tv, log_growth),
            with_tangent, call.cadence, samples, strobes)
        peak, sum_squares, min_x, max_x = statistics
        n_samples, n_strobes, to_sample, to_strobe = recording
        tu, tv, log_growth = tangent
    return ran, (x, v, Tangent(tu, tv, log_growth), k, (ca, sa, ce, se), w_rate), (
        Statistics(peak, sum_squares, min_x, max_x),
        Recording(n_samples, n_strobes, to_sample, to_strobe))


@njit(cache=True, nogil=True)
def settled_run(limit, carried, region, tally, call, table, rows, samples, strobes):
    """_settled_steps in a function of its own, so that its few values stay in registers: in
    advance_exact's loop, beside the slow step's many, they are spilled to memory, and a step
    there costs about twice as much. Each case is a loop of its own, with with_tangent and
    parabolic constant in it: the tangent and the junction test would otherwise hold
    registers a quiet step needs."""
    arrays = (borrowed(table), borrowed(rows), borrowed(samples), borrowed(strobes))
    if call.with_tangent:
        return _settled_steps(limit, carried, region, tally, call, arrays, (True, call.parabolic))
    if call.parabolic:
        return _settled_steps(limit, carried, region, tally, call, arrays, (False, True))
    return _settled_steps(limit, carried, region, tally, call, arrays, (False, False))
