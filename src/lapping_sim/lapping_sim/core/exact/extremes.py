"""Exact per-chunk extremes: the peak |W| and the extremes of x inside a segment.

Where x' (for x) or W' = 2 zeta x'' + x' (for W, in contact) changes sign inside a
segment, its interior extremum could beat the running one. Screens first, cheapest
first: a bound from |x''| <= x2_bound, then the cubic Hermite through the ends within its
remainder M4 L^4 / 384, then the septic Hermite through the ends' first three
derivatives (from the equation) within M8 (L/2)^8 / 8! (Burden and Faires, Numerical
Analysis, 3.4); only what they cannot rule out by more than EXTREME_TOLERANCE is
searched, by Halley's iteration on the slope of the closed form (its derivatives from
the equation), the value taken from the cubic Taylor polynomial at the last point.
"""

from __future__ import annotations

import math

from numba import njit

from lapping_sim.core.exact.closed_form import closed_form, derivative_pair_on, derivatives
from lapping_sim.core.exact.crossings import hermite_root

# An interior extremum is searched only where it could beat the running one by more than
# this (non-dimensional: of b for x, of k_m b for W): a periodic motion's every turn
# equals the last to round-off, which no bound can rule out, and a search per turn took
# a fifth of the 0 N m run. The states themselves are exact to about 1e-13 over a chunk.
EXTREME_TOLERANCE = 1e-12


@njit(cache=True, inline='always')
def higher_bounds(contact, curvature, forced45, two_zeta):
    """Bounds on |x^(4)| and |x^(5)| over a segment: the homogeneous part's (in contact
    from its x'' and x^(3) now, see derivative_pair_on; in the gap from the bound on its
    x'', which decays as exp(-2 zeta t)) plus forced45, the particular part's."""
    if contact:
        y, y_rate = derivative_pair_on(curvature[0], curvature[1], two_zeta, 2)
        m4 = math.sqrt(y * y + y_rate * y_rate)
        y, y_rate = derivative_pair_on(y, y_rate, two_zeta, 1)
        m5 = math.sqrt(y * y + y_rate * y_rate)
    else:
        m4 = two_zeta * two_zeta * curvature[0]
        m5 = two_zeta * m4
    return m4 + forced45[0], m5 + forced45[1]


@njit(cache=True, inline='always')
def hermite_extreme(y0, s0, y1, s1, length):
    """The cubic Hermite of end values y0, y1 and end slopes s0, s1 (of opposite signs) at
    its critical point inside the interval: with a bound M on the fourth derivative of y
    there, the extremum of y lies within M length^4 / 384 of it (the interpolation's
    remainder). NaN if the critical point cannot be found."""
    d = y0 - y1
    a = 6.0 * d + 3.0 * length * (s0 + s1)
    b = -6.0 * d - length * (4.0 * s0 + 2.0 * s1)
    c = length * s0
    if a == 0.0:
        u = -c / b
    else:
        root = math.sqrt(max(0.0, b * b - 4.0 * a * c))
        q = -0.5 * (b + math.copysign(root, b))
        u = q / a
        if not (0.0 <= u <= 1.0):
            u = c / q
    if not (0.0 <= u <= 1.0):
        return math.nan
    u2 = u * u
    u3 = u2 * u
    return (y0 * (2.0 * u3 - 3.0 * u2 + 1.0) + length * s0 * (u3 - 2.0 * u2 + u)
            + y1 * (3.0 * u2 - 2.0 * u3) + length * s1 * (u3 - u2))


@njit(cache=True, inline='always')
def cubic_screen(needs, ends, w_rates, bounds45, region, extremes, two_zeta):
    """Which of the interior extrema of x and of W (needs: whether each turns) the cubic
    Hermite through the segment's ends, within its remainder, leaves able to beat the
    running extremes (max x, min x, peak |W|) by more than EXTREME_TOLERANCE.
    ends: x, x' at both ends and the length; w_rates: W' at both ends; bounds45: on |x^(4)|
    and |x^(5)| (y = W + region = 2 zeta x' + x has its 4th bounded by 2 zeta m5 + m4)."""
    need_x, need_w = needs
    x, v, x_end, v_end, length = ends
    max_x, min_x, peak = extremes
    m4, m5 = bounds45
    remainder = length ** 4 / 384.0
    if need_x:
        xh = hermite_extreme(x, v, x_end, v_end, length)
        rest = m4 * remainder + 1e-13
        if v > 0.0:
            need_x = not (xh + rest <= max_x + EXTREME_TOLERANCE)    # NaN: it may count
        else:
            need_x = not (xh - rest >= min_x - EXTREME_TOLERANCE)
    if need_w:
        yh = hermite_extreme(two_zeta * v + x, w_rates[0], two_zeta * v_end + x_end,
                             w_rates[1], length)
        reach = abs(yh - region) + (two_zeta * m5 + m4) * remainder
        need_w = not (reach + 1e-13 <= peak + EXTREME_TOLERANCE)
    return need_x, need_w


@njit(cache=True, inline='always')
def septic_peak(f, g, length):
    """The septic Hermite P of f and its first three derivatives at both ends of an
    interval (f = f0..f3 at its start, g = g0..g3 at its end; f' from > 0 to < 0), at its
    maximum inside: found from the chord root of f' by three Newton steps on P' and
    corrected by what P' and P'' there say is left. NaN where P may turn more than once
    (the Bernstein coefficients of P' change sign more than once) or the maximum is not
    found: the caller then searches."""
    f0, f1, f2, f3 = f
    g0, g1, g2, g3 = g
    l2 = length * length
    t0, t1, t2, t3 = f0, length * f1, 0.5 * l2 * f2, l2 * length * f3 / 6.0
    # P = t0 + t1 u + t2 u^2 + t3 u^3 + u^4 (a0 + a1 u + a2 u^2 + a3 u^3) on u in [0, 1]:
    # the end conditions leave a 4 x 4 system in a0..a3, inverted once (exact rationals)
    r0 = g0 - (t0 + t1 + t2 + t3)
    r1 = length * g1 - (t1 + 2.0 * t2 + 3.0 * t3)
    r2 = l2 * g2 - (2.0 * t2 + 6.0 * t3)
    r3 = l2 * length * g3 - 6.0 * t3
    a0 = 35.0 * r0 - 15.0 * r1 + 2.5 * r2 - r3 / 6.0
    a1 = -84.0 * r0 + 39.0 * r1 - 7.0 * r2 + 0.5 * r3
    a2 = 70.0 * r0 - 34.0 * r1 + 6.5 * r2 - 0.5 * r3
    a3 = -20.0 * r0 + 10.0 * r1 - 2.0 * r2 + r3 / 6.0
    # one turn, certified: P''s Bernstein coefficients on [0, 1] change sign once (at
    # most as many roots there as sign changes; zeros skipped)
    c1, c2, c3, c4, c5, c6 = 2.0 * t2, 3.0 * t3, 4.0 * a0, 5.0 * a1, 6.0 * a2, 7.0 * a3
    changes = 0
    last = t1
    for b in (t1 + c1 / 6.0, t1 + c1 / 3.0 + c2 / 15.0, t1 + 0.5 * c1 + 0.2 * c2 + 0.05 * c3,
              t1 + c1 * (2.0 / 3.0) + 0.4 * c2 + 0.2 * c3 + c4 / 15.0,
              t1 + c1 * (5.0 / 6.0) + c2 * (2.0 / 3.0) + 0.5 * c3 + c4 / 3.0 + c5 / 6.0,
              t1 + c1 + c2 + c3 + c4 + c5 + c6):
        if b != 0.0:
            changes += (b > 0.0) != (last > 0.0)
            last = b
    if changes != 1:
        return math.nan
    u = t1 / (t1 - length * g1)
    d1 = d2 = 0.0
    for newton in range(4):
        d1 = t1 + u * (2.0 * t2 + u * (3.0 * t3 + u * (4.0 * a0 + u * (5.0 * a1 + u * (
            6.0 * a2 + u * 7.0 * a3)))))
        d2 = 2.0 * t2 + u * (6.0 * t3 + u * (12.0 * a0 + u * (20.0 * a1 + u * (
            30.0 * a2 + u * 42.0 * a3))))
        if not d2 < 0.0:
            return math.nan
        if newton < 3:
            u -= d1 / d2
            if not 0.0 < u < 1.0:
                return math.nan
    value = t0 + u * (t1 + u * (t2 + u * (t3 + u * (a0 + u * (a1 + u * (a2 + u * a3))))))
    return value - d1 * d1 / d2


@njit(cache=True)   # out of line: its code stays off the loop
def septic_screen(needs, ends, phase_pair, region, constant, curvature, forced89, extremes,
                  forcing):
    """Which interior extrema the cubic screen left (needs) the septic Hermite through the
    segment's ends (x, x' at both and the length; phase_pair: the phases at both) and their
    first three derivatives, within its remainder, still leaves able to beat the running
    extremes by more than EXTREME_TOLERANCE (about 5e-6 b over a whole contact step,
    against 1e-2 for the cubic). curvature: a contact's homogeneous x'' and x^(3) at the
    start, or in the gap the bound on its x'' there (and 0); forced89: the particular
    part's bounds on the 8th and 9th derivatives."""
    need_x, need_w = needs
    x, v, x_end, v_end, length = ends
    max_x, min_x, peak = extremes
    two_zeta = forcing.two_zeta
    kappa = 0.0 if region == 0 else 1.0
    a0, j0, q0 = derivatives(x, v, phase_pair[0], constant, forcing, kappa)
    a1, j1, q1 = derivatives(x_end, v_end, phase_pair[1], constant, forcing, kappa)
    if region == 0:
        m8 = two_zeta ** 6 * curvature[0]
        m9 = two_zeta * m8
    else:
        y, y_rate = derivative_pair_on(curvature[0], curvature[1], two_zeta, 6)
        m8 = math.sqrt(y * y + y_rate * y_rate)
        y, y_rate = derivative_pair_on(y, y_rate, two_zeta, 1)
        m9 = math.sqrt(y * y + y_rate * y_rate)
    m8 += forced89[0]
    m9 += forced89[1]
    remainder = (0.5 * length) ** 8 / 40320.0
    if need_x:    # a minimum of x as the maximum of -x; NaN: search
        f = 1.0 if v > 0.0 else -1.0
        x_peak = septic_peak((f * x, f * v, f * a0, f * j0), (f * x_end, f * v_end, f * a1, f * j1),
                              length)
        if v > 0.0:
            need_x = not (x_peak + m8 * remainder + 1e-13 <= max_x + EXTREME_TOLERANCE)
        else:
            need_x = not (-x_peak - m8 * remainder - 1e-13 >= min_x - EXTREME_TOLERANCE)
    if need_w:    # y = W + region = 2 zeta x' + x, its maximum on the drive flank
        side = 1.0 if region == 1 else -1.0
        w_peak = septic_peak(
            (side * (two_zeta * v + x), side * (two_zeta * a0 + v), side * (two_zeta * j0 + a0),
             side * (two_zeta * q0 + j0)),
            (side * (two_zeta * v_end + x_end), side * (two_zeta * a1 + v_end),
             side * (two_zeta * j1 + a1), side * (two_zeta * q1 + j1)), length)
        reach = w_peak - 1.0 + (two_zeta * m9 + m8) * remainder
        need_w = not (reach + 1e-13 <= peak + EXTREME_TOLERANCE)
    return need_x, need_w


@njit(cache=True, inline='always')
def _extremum(of_force, bracket, t, h, segment, forcing, nodes):
    """The extremum inside bracket (t0, t1, and the slope at both, of opposite signs) of x
    (of_force False) or of W + region = 2 zeta x' + x (in contact): Halley's iteration on
    the slope from t (cubic convergence: the slope's first two derivatives come with it),
    safeguarded by bisection, on the closed form. Once a step is below 1e-4 h the value
    follows from the cubic Taylor polynomial at the last point, to O(step^4): no further
    evaluation."""
    lo, hi, g_lo, _ = bracket
    two_zeta = forcing.two_zeta
    y = 0.0
    for _ in range(60):
        x, v, a, j, q = closed_form(t, segment, forcing, nodes)
        if of_force:
            y, g, dg, ddg = two_zeta * v + x, two_zeta * a + v, two_zeta * j + a, two_zeta * q + j
        else:
            y, g, dg, ddg = x, v, a, j
        if g == 0.0 or abs(hi - lo) <= 4e-16 * h:
            break
        if (g > 0.0) == (g_lo > 0.0):
            lo, g_lo = t, g
        else:
            hi = t
        step = math.inf
        if dg != 0.0:
            step = -g / dg
            bent = dg + 0.5 * ddg * step
            if bent != 0.0 and abs(0.5 * ddg * step) < 0.5 * abs(dg):
                step = -g / bent
        tn = t + step
        if not (min(lo, hi) < tn < max(lo, hi)):
            t = 0.5 * (lo + hi)
        elif abs(step) <= 1e-4 * h:
            return y + step * (g + step * (0.5 * dg + step * ddg / 6.0))
        else:
            t = tn
    return y


@njit(cache=True)   # out of line: called for 2 % of steps, inlined it cost the loop 4 to 8 %
def search_extremes(needs, w_rates, at_step_end, ends, region, segment, end_phases, extremes,
                    forcing, nodes, h):
    """The running extremes (max x, min x, peak |W|) updated by the interior extremum of x
    and of |W| that needs asks for in a segment (w_rates: W' at its ends, the end's known
    only at_step_end), and the closed-form evaluations done. ends: x, x' at both ends and
    the length; end_phases: the step end's."""
    need_x, need_w = needs
    w0, w1 = w_rates
    x, v, x_end, v_end, t_end = ends
    max_x, min_x, peak = extremes
    ca, sa, ce, se = segment.phases
    ca1, sa1, ce1, se1 = end_phases
    fa, te_force, omega, nu = forcing.fa, forcing.te_force, forcing.omega, forcing.nu
    evaluations = 0
    two_zeta = forcing.two_zeta
    c = segment.constant
    kappa = 1.0 if segment.contact else 0.0
    # first guesses: the Hermite cubic's root where the end slopes are known from the
    # equation (at a step's end, whose phases are known), else the chord's
    a0 = c + fa * sa + te_force * se - two_zeta * v - kappa * x
    a1 = c + fa * sa1 + te_force * se1 - two_zeta * v_end - kappa * x_end
    if need_x:
        guess = t_end * v / (v - v_end)
        if at_step_end:
            guess = t_end * hermite_root(abs(v), -abs(v_end), math.copysign(t_end * a0, v),
                                         math.copysign(t_end * a1, v))
        xt = _extremum(False, (0.0, t_end, v, v_end), guess, h, segment, forcing, nodes)
        max_x = max(max_x, xt)
        min_x = min(min_x, xt)
        evaluations += 1
    if need_w and not at_step_end:
        _, v1, a1, _, _ = closed_form(t_end, segment, forcing, nodes)
        w1 = two_zeta * a1 + v1
        need_w = w1 * region < 0.0
        evaluations += 1
    if need_w:
        guess = t_end * w0 / (w0 - w1)
        if at_step_end:
            j0 = fa * omega * ca + te_force * nu * ce - two_zeta * a0 - kappa * v
            j1 = fa * omega * ca1 + te_force * nu * ce1 - two_zeta * a1 - kappa * v_end
            guess = t_end * hermite_root(abs(w0), -abs(w1),
                                         math.copysign(t_end * (two_zeta * j0 + a0), w0),
                                         math.copysign(t_end * (two_zeta * j1 + a1), w0))
        wt = _extremum(True, (0.0, t_end, w0, w1), guess, h, segment, forcing, nodes)
        peak = max(peak, abs(wt - region))
        evaluations += 1
    return (max_x, min_x, peak), evaluations
