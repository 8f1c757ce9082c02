"""advance_exact: the exact kernel's driver; its loop (_steps) goes over the phases of a step
(see the package doc)."""

from __future__ import annotations

from numba import njit
import numpy as np

from lapping_sim.core.exact.call import I_SETTLED_STEPS, N_EXACT_INT_STATS, NO_REGION, set_up
from lapping_sim.core.exact.closed_form import (
    R_CONSTANT,
    R_FORCED2,
    R_SETTLED,
    contact_w_rate,
    particular,
    phases_at,
    phases_from_index,
    whole_step,
    whole_step_tangent,
)
from lapping_sim.core.exact.crossings import N_STACK_COLUMNS, STACK_ROWS
from lapping_sim.core.exact.settled import settled_run
from lapping_sim.core.exact.slow_step import slow_step
from lapping_sim.core.kernel_interface import (
    STATUS_BAD_ARGUMENT,
    STATUS_NONFINITE,
    STATUS_OK,
    borrowed,
    buffers_fit,
    clear_statistics,
    close_step,
    cycle_phase,
    end_of_call,
    finite,
    start_of_call,
)


@njit(cache=True, inline='always')
def junction_in_step(k, call):
    """Where in step k a parabolic TE's tooth-pair junction falls (h: not inside), and
    whether one falls at its end: on the step grid when the mesh cycle is a whole number
    of steps, else wherever the mesh phase completes a cycle."""
    h = call.h
    split, at_end = h, False
    if call.parabolic:
        if call.steps_per_mesh > 0:
            at_end = (k + 1) % call.steps_per_mesh == 0
        else:
            cycles_e = call.cycles[1]
            n0, f0 = cycle_phase(k, cycles_e)
            n1, _ = cycle_phase(k + 1, cycles_e)
            if n1 > n0:
                split = (1.0 - f0) / cycles_e * h
                if split >= h:
                    split, at_end = h, True
                elif split <= 0.0:
                    split = 0.0
    return split, at_end


@njit(cache=True, inline='always')
def fast_step(x, v, region, step_phases, settled_in, w_rate, rate_known, call, table, rows):
    """The common step: whole, certified to stay in its region (a settled contact, or both
    ends off the boundary by more than the dip a bound on |x''| allows; squared, no sqrt),
    and with no extremum of x or W inside that could count (x' and W' keep their signs).
    Returns whether it is one, x and x' one whole step on, W' at the step's end (in a
    contact that stays), and the contact settled in. A slow step maps a whole step by the
    same arithmetic, so where the choice falls changes nothing."""
    phases, phases1 = step_phases
    forcing = call.forcing
    ri = region + 1
    xe, ve = whole_step(rows, ri, x, v, phases)
    if not ((v > 0.0 and ve > 0.0) or (v < 0.0 and ve < 0.0)):
        return False, xe, ve, w_rate, settled_in
    if region == 0:
        _, vp = particular(table, ri, phases, forcing)
        m = abs(table[ri, R_CONSTANT] - forcing.two_zeta * (v - vp)) + table[ri, R_FORCED2]
        stays_off = 1.0 - max(abs(x), abs(xe)) > m * call.bounds.dip_per_bound
        return stays_off, xe, ve, w_rate, settled_in
    stays = settled_in == region
    if not stays:
        xp, vp = particular(table, ri, phases, forcing)
        dx = x - xp - table[ri, R_CONSTANT]
        dv = v - vp
        norm = dx * dx + dv * dv
        margin = table[ri, R_SETTLED]
        # the homogeneous part's (x, x') norm only decays: within the margin, the contact
        # holds for the rest of the call
        if margin > 0.0 and margin * margin > norm:
            settled_in = region
            stays = True
        else:
            q = ((min(region * x, region * xe) - 1.0) * call.bounds.inverse_dip
                 - table[ri, R_FORCED2])
            stays = q > 0.0 and q * q > call.bounds.gain_squared * norm
    if not stays:
        return False, xe, ve, w_rate, settled_in
    if not rate_known:
        w_rate = contact_w_rate(table[ri, R_CONSTANT], x, v, phases[1], phases[3], forcing)
    w_rate_end = contact_w_rate(table[ri, R_CONSTANT], xe, ve, phases1[1], phases1[3], forcing)
    fast = not (w_rate * region > 0.0 > w_rate_end * region)
    return fast, xe, ve, w_rate_end if fast else w_rate, settled_in


@njit(cache=True, nogil=True)
def advance_exact(state, clock, coefficients, layout, n_steps, decimation, with_tangent, buffers):
    """Integrate n_steps exactly from the carried state (kernel_interface's convention; the
    state slots hold x and x'). Strobes fall on steps (every steps_per_strobe); junctions of
    a parabolic TE on steps when steps_per_mesh > 0. int_stats also counts the kernel's work
    (call.I_*). Returns a status code."""
    _, steps_per_strobe, steps_per_mesh = layout
    clear_statistics(buffers)
    if steps_per_strobe < 1 or steps_per_mesh < 0 or not buffers_fit(
            buffers, n_steps, decimation, n_steps // steps_per_strobe + 1, N_EXACT_INT_STATS):
        return STATUS_BAD_ARGUMENT
    call, table, rows, nodes = set_up(coefficients, layout, decimation, with_tangent)
    # the call's tables live in this frame while _steps works on borrowed views of them
    return _steps(state, clock, call, (table, rows, nodes, np.empty((STACK_ROWS, N_STACK_COLUMNS))),
                  n_steps, buffers)


@njit(cache=True, nogil=True)
def _steps(state, clock, call, tables, n_steps, buffers):
    """advance_exact's loop over the steps; tables: the region table, the whole-step rows,
    the node table and the subdivision stack."""
    samples, strobes, work = borrowed(buffers[0]), borrowed(buffers[1]), borrowed(buffers[3])
    table, rows, nodes, stack = (borrowed(tables[0]), borrowed(tables[1]), borrowed(tables[2]),
                                 borrowed(tables[3]))
    with_tangent = call.with_tangent
    x, v, tangent, k, region, recording, statistics = start_of_call(
        state, clock, call.cadence.decimation, call.cadence.steps_per_strobe)
    phases = phases_from_index(k, call.rotation, call.cycles)
    status, done, settled_in, rate_known, w_rate = STATUS_OK, 0, NO_REGION, False, 0.0
    while done < n_steps:
        if not finite(x, v):
            status = STATUS_NONFINITE
            break
        step_phases = (phases, phases_at(k + 1, phases, call.rotation, call.cycles))
        split, jump_at_end = junction_in_step(k, call)
        fast, xe, ve = False, x, v
        if split >= call.h:
            fast, xe, ve, w_rate, settled_in = fast_step(x, v, region, step_phases, settled_in,
                                                         w_rate, rate_known, call, table, rows)
        rate_known = fast and region != 0   # W' at the step end is the next one's start
        if fast:
            if with_tangent:
                tangent = whole_step_tangent(rows, region + 1, tangent)
            x, v = xe, ve
        else:
            x, v, region, tangent, settled_in, statistics = slow_step(
                (x, v, region, tangent), step_phases, split, settled_in, statistics, call, table,
                rows, nodes, stack, work)
        if not finite(x, v):
            status = STATUS_NONFINITE
            break
        k, done, phases = k + 1, done + 1, step_phases[1]
        w = call.forcing.two_zeta * v + (0.0 if region == 0 else x - region)
        statistics, recording, tangent = close_step(k, x, v, w, statistics, recording, tangent,
                                                    with_tangent, call.cadence, samples, strobes)
        if jump_at_end:
            v += call.junction_jump
            settled_in = NO_REGION
            rate_known = False
        if fast and settled_in == region and done < n_steps:
            ran, carried, tally = settled_run(n_steps - done, (x, v, tangent, k, phases, w_rate),
                                              region, (statistics, recording), call, table, rows,
                                              samples, strobes)
            x, v, tangent, k, phases, w_rate = carried
            statistics, recording = tally
            done += ran
            work[I_SETTLED_STEPS] += ran
    end_of_call(state, clock, buffers, (x, v, tangent, k, region), statistics, recording, done)
    return status
