"""A step off the fast path, piece by piece and segment by segment.

A step is one piece, or two where a parabolic TE's tooth-pair junction falls inside it
(x' jumps there). A piece is mapped segment by segment, one per region: each segment's
end by the closed form, its first crossing certified and located (crossings), its
interior extremes screened and searched (extremes); at a crossing the state is put on
the boundary, the region changes (an impact if it enters a contact) and the rest of the
piece is the next segment.
"""

from __future__ import annotations

import math

from numba import njit

from lapping_sim.core.exact.call import (
    I_CROSSINGS,
    I_EVALUATIONS,
    I_SEARCHES,
    I_SLOW_STEPS,
    NO_REGION,
)
from lapping_sim.core.exact.closed_form import (
    R_FORCED2,
    R_FORCED3,
    R_FORCED4,
    R_FORCED5,
    R_FORCED7,
    R_FORCED8,
    R_FORCED9,
    contact_w_rate,
    homogeneous_curvature,
    mapped,
    phases_on,
    segment_from,
    transition_at,
    transition_tangent,
    whole_step,
)
from lapping_sim.core.exact.crossings import Search, at_root, first_crossing
from lapping_sim.core.exact.extremes import (
    EXTREME_TOLERANCE,
    cubic_screen,
    higher_bounds,
    search_extremes,
    septic_screen,
)
from lapping_sim.core.kernel_interface import I_BACK_IMPACTS, I_DRIVE_IMPACTS, Statistics, crossed

IDENTITY = (1.0, 0.0, 0.0, 1.0, 0.0, 0.0)


@njit(cache=True, inline='always')
def _segment_end(x, v, segment, ri, length, ends_step, whole, step_phases, forcing, rows, nodes):
    """x, x' at the end of a segment starting at (x, x'), the transition over it (for the
    tangent) and the closed-form evaluations made: a whole step as the fast path maps it;
    else the closed form, at the step end's phases when the segment ends the step."""
    if whole:
        p = (rows[ri, 0, 0], rows[ri, 0, 1], rows[ri, 1, 0], rows[ri, 1, 1], 0.0, 0.0)
        xe, ve = whole_step(rows, ri, x, v, step_phases[0])
        return xe, ve, p, 0
    if length > 0.0:
        p = transition_at(segment.contact, length, forcing, nodes)
        end_phases = step_phases[1] if ends_step else phases_on(length, segment.phases, forcing,
                                                                nodes)
        xe, ve = mapped(p, segment, end_phases, forcing)
        return xe, ve, p, 1
    return x, v, IDENTITY, 0


@njit(cache=True, inline='always')
def _segment_bounds(segment, table, ri, contact_gain, two_zeta):
    """Bounds on |x''| and |x^(3)| over a segment, and its curvature: in contact the
    homogeneous part's x'' and x^(3) at its start ((x'', x^(3)) of the homogeneous part is
    itself a solution, whose norm only decays), in the gap a bound on the homogeneous x''
    there (it decays as exp(-2 zeta t)) and 0."""
    forced2 = table[ri, R_FORCED2]
    if segment.contact:
        dx = segment.dx - segment.constant
        dv = segment.dv
        x2_bound = contact_gain * math.sqrt(dx * dx + dv * dv) + forced2
        curvature = homogeneous_curvature(segment, two_zeta)
        hom2, hom3 = curvature
        return x2_bound, math.sqrt(hom2 * hom2 + hom3 * hom3) + table[ri, R_FORCED3], curvature
    x2_bound = abs(segment.constant - two_zeta * segment.dv) + forced2
    return (x2_bound, two_zeta * (x2_bound - forced2) + table[ri, R_FORCED3],
            (x2_bound - forced2, 0.0))


@njit(cache=True, inline='always')
def _segment_turns(search, end, at_step_end, step_end_phases, statistics, call, table, nodes,
                   work):
    """The running extremes updated by the searched segment's interior extrema of x and
    of W, where the signs of x' and W' at its ends say one may lie inside and the screens
    cannot rule out that it beats them. end: the segment's end (offset, x, x', phases, and
    whether those phases are known: at a crossing or at the step's end)."""
    segment, region = search.segment, search.region
    x, v = search.ends[0], search.ends[1]
    t_end, x_end, v_end, end_phases, ends_known = end
    forcing = call.forcing
    two_zeta = forcing.two_zeta
    turn_x = (v > 0.0 > v_end) or (v < 0.0 < v_end)
    turn_w = False
    w0 = w1 = 0.0
    if segment.contact:
        w0 = contact_w_rate(segment.constant, x, v, segment.phases[1], segment.phases[3], forcing)
        if ends_known:
            w1 = contact_w_rate(segment.constant, x_end, v_end, end_phases[1], end_phases[3],
                                forcing)
            turn_w = w0 * region > 0.0 > w1 * region   # a maximum of W on the drive flank
        else:
            turn_w = w0 * region > 0.0
    if not (t_end > 0.0 and (turn_x or turn_w)):
        return statistics
    # the bound |x''| <= x2_bound first
    m = search.x2_bound
    extremes = (statistics.max_x, statistics.min_x, statistics.peak)
    slack = 0.125 * m * t_end * t_end
    top_x = max(x, x_end) + slack
    low_x = min(x, x_end) - slack
    speed = max(abs(v), abs(v_end)) + 0.5 * m * t_end
    top_w = 0.0
    if region == 1:
        top_w = top_x - 1.0 + two_zeta * speed
    elif region == -1:
        top_w = -1.0 - low_x + two_zeta * speed
    need_x = ((top_x > extremes[0] + EXTREME_TOLERANCE and v > 0.0 > v_end)
              or (low_x < extremes[1] - EXTREME_TOLERANCE and v < 0.0 < v_end))
    need_w = turn_w and top_w > extremes[2] + EXTREME_TOLERANCE
    if not (need_x or need_w):
        return statistics
    ri = region + 1
    bounds45 = higher_bounds(segment.contact, search.curvature,
                             (table[ri, R_FORCED4], table[ri, R_FORCED5]), two_zeta)
    ends = (x, v, x_end, v_end, t_end)
    need_x, screened_w = cubic_screen((need_x, need_w and ends_known), ends, (w0, w1), bounds45,
                                      region, extremes, two_zeta)
    if ends_known:
        need_w = screened_w
        if need_x or need_w:
            need_x, need_w = septic_screen(
                (need_x, need_w), ends, (segment.phases, end_phases), region, segment.constant,
                search.curvature,
                (table[ri, R_FORCED8], table[ri, R_FORCED9]), extremes, forcing)
    if not (need_x or need_w):
        return statistics
    work[I_SEARCHES] += 1
    (max_x, min_x, peak), evaluations = search_extremes(
        (need_x, need_w), (w0, w1), at_step_end, ends, region, segment, step_end_phases,
        extremes, forcing, nodes, call.h)
    work[I_EVALUATIONS] += evaluations
    return Statistics(peak, statistics.sum_squares, min_x, max_x)


@njit(cache=True, inline='always')
def _segment(motion, piece, step_phases, statistics, crossings, call, table, rows, nodes,
             stack, work):
    """One segment of a piece (start, end, phases at the start, whether it is the whole
    step) from motion (x, x', region, tangent): its end, its first crossing and its
    extremes. Returns whether it crossed, then x, x', the region, the tangent and the
    piece's rest (or the piece, if not crossed), and the statistics."""
    x, v, region, tangent = motion
    piece_start, piece_end, piece_phases, whole = piece
    forcing, h = call.forcing, call.h
    ri = region + 1
    length = piece_end - piece_start
    segment = segment_from(region, x, v, piece_phases, table, forcing)
    xe, ve, p, evaluated = _segment_end(x, v, segment, ri, length, piece_end == h, whole,
                                        step_phases, forcing, rows, nodes)
    x2_bound, x3_bound, curvature = _segment_bounds(segment, table, ri,
                                                    call.bounds.contact_gain, forcing.two_zeta)
    search = Search(segment, region, length, (x, v, xe, ve), x2_bound, x3_bound, curvature,
                    table[ri, R_FORCED7])
    root, boundary, last, polish, n = first_crossing(search, crossings, stack, forcing, nodes, h)
    work[I_EVALUATIONS] += evaluated + n
    at_step_end = root < 0.0 and piece_end == h
    vr, root_phases = 0.0, step_phases[1]
    if root < 0.0:
        end = (length, xe, ve, step_phases[1], at_step_end)
    else:
        vr, root_phases = at_root(root, last, polish, segment, forcing, nodes, h)
        end = (root, boundary, vr, root_phases, True)
    statistics = _segment_turns(search, end, at_step_end, step_phases[1], statistics, call,
                                table, nodes, work)
    if root < 0.0:
        if call.with_tangent:
            tangent = transition_tangent(p, tangent)
        return False, xe, ve, region, tangent, piece, statistics
    # the crossing: state on the boundary, phases moved on, new region
    work[I_CROSSINGS] += 1
    if call.with_tangent:
        tangent = transition_tangent(transition_at(segment.contact, root, forcing, nodes), tangent)
    region, drive, back = crossed(region, boundary, 0, 0)
    work[I_DRIVE_IMPACTS] += drive
    work[I_BACK_IMPACTS] += back
    return (True, boundary, vr, region, tangent, (piece_start + root, piece_end, root_phases,
                                                  False), statistics)


@njit(cache=True, inline='always')
def _region_of_state(region, x, work):
    """The region the state lies in: round-off at a tangency may leave x just outside the
    region its last crossing put it in (entering a contact so counts as an impact)."""
    if region == 0 and x > 1.0:
        work[I_DRIVE_IMPACTS] += 1
        return 1
    if region == 0 and x < -1.0:
        work[I_BACK_IMPACTS] += 1
        return -1
    if region == 1 and x < 1.0 or region == -1 and x > -1.0:
        return 0
    return region


@njit(cache=True, inline='always')
def slow_step(motion, step_phases, split, settled_in, statistics, call, table, rows, nodes,
              stack, work):
    """The step from motion (x, x', region, tangent) whose phases at start and end are
    step_phases, a junction at split (h: none inside). Returns x, x', the region, the
    tangent, the settled contact (none after a crossing or a junction) and the
    statistics."""
    x, v, region, tangent = motion
    work[I_SLOW_STEPS] += 1
    h = call.h
    phases = step_phases[0]
    piece_start, piece_phases = 0.0, phases
    crossings = 0
    for piece_index in range(2):
        piece_end = split if piece_index == 0 else h
        if piece_index == 1:
            if split >= h:
                break
            v += call.junction_jump
            settled_in = NO_REGION
            piece_phases = phases_on(split, phases, call.forcing, nodes)
            piece_start = split
        piece = (piece_start, piece_end, piece_phases, piece_start == 0.0 and piece_end == h)
        while True:
            crossed_one, x, v, region, tangent, piece, statistics = _segment(
                (x, v, region, tangent), piece, step_phases, statistics, crossings, call, table,
                rows, nodes, stack, work)
            if not crossed_one:
                break
            crossings += 1
    if crossings > 0:
        settled_in = NO_REGION
    return x, v, _region_of_state(region, x, work), tangent, settled_in, statistics
