"""Crossings of a region's boundaries inside a segment: certified, then located.

The homogeneous part of the motion only decays, which bounds |x''| and |x^(3)| over a
whole segment by their start values plus the harmonics' sums w^n |H| (the bounds x2_bound,
x3_bound). With them an interval of the segment is certified free of crossings (its lower
envelope stays off the boundary, or x is monotone there) or to hold exactly one, else it
is halved (a stack of intervals, left to right). A certified crossing is located to
round-off by Halley's iteration on the closed form (Traub, Iterative Methods for the
Solution of Equations, 1964, 8.2), started at the root of the cubic Hermite through the
interval's ends and safeguarded by bisection; x'' comes from the equation, so each
iteration costs one closed-form evaluation. Once Halley's step lies where a bound on
x^(7) puts the degree-6 Taylor polynomial at its last point within TAYLOR_TOLERANCE (its
derivatives from the equation), the root comes from that polynomial, with no further
evaluation.
"""

from __future__ import annotations

from collections import namedtuple
import math

from numba import njit
import numpy as np

from lapping_sim.core.exact.closed_form import (
    NODE_RHO,
    derivative_pair_on,
    derivatives,
    small_turn,
    state_at,
)

MAX_CROSSINGS_PER_STEP = 16
MAX_DEPTH = 48                # halvings of a step before an undecided interval is accepted
MAX_SPLITS = 400              # halvings per segment (a budget: undecided beyond it is accepted)
HALLEY_ACCEPT = 2e-6          # the last crossing step (of h) after which the root is taken
TAYLOR_TOLERANCE = 1e-17      # remainder allowed to the degree-6 Taylor polynomial at a root

# The subdivision stack: one row per interval waiting, its columns these.
ST_START = 0      # offset of the interval's start into the segment
ST_END = 1
ST_X_START = 2    # x and x' at both ends
ST_V_START = 3
ST_X_END = 4
ST_V_END = 5
ST_DEPTH = 6      # halvings that made it (exact as a float)
N_STACK_COLUMNS = 7
STACK_ROWS = MAX_DEPTH + 2

# Where Halley last evaluated the closed form: the offset, x, x' and the phases there.
LastEvaluation = namedtuple('LastEvaluation', ('offset', 'x', 'v', 'phases'))
# A segment to search: its closed form, region, length and x, x' at both ends, the bounds
# on |x''| and |x^(3)| over it, its curvature (slow_step._segment_bounds) and the particular
# part's bound on the 7th derivative.
Search = namedtuple('Search', ('segment', 'region', 'length', 'ends', 'x2_bound', 'x3_bound',
                               'curvature', 'forced7'))
# A root from the Taylor polynomial: whether there is one, and x' and the phases there.
NO_POLISH = (False, 0.0, (0.0, 0.0, 0.0, 0.0))


def new_stack() -> np.ndarray:
    return np.empty((STACK_ROWS, N_STACK_COLUMNS))


@njit(cache=True, inline='always')
def _verdict(ga, gb, da, db, m, m3, length, deep):
    """0: no crossing on the interval, 1: exactly one (g from > 0 to <= 0), 2: undecided.

    g is the distance to a boundary (> 0 inside), da, db its slopes at the ends,
    m, m3 bounds on |g''| and |g^(3)| over the interval.
    """
    # the slope lies within m L / 2 of its mean over the interval, and within m3 L^2 / 8
    # of the chord between its end values
    chord = 0.125 * m3 * length * length
    low_slope = max(0.5 * (da + db) - 0.5 * m * length, min(da, db) - chord)
    high_slope = min(0.5 * (da + db) + 0.5 * m * length, max(da, db) + chord)
    if gb <= 0.0:
        if ga > 0.0 and (high_slope < 0.0 or deep):
            return 1
        return 0 if (deep or ga < 0.0) else 2
    # |g''| <= m: g lies above the parabolas from each end (concave: their minimum on
    # their half of the interval is at an end of it), above its chord minus m L^2/8, and
    # a monotone g stays between its end values
    curve = 0.125 * m * length * length
    if ga < 0.0 or min(ga, gb) > curve or low_slope > 0.0 or high_slope < 0.0 or deep or min(
            ga + 0.5 * da * length, gb - 0.5 * db * length) > curve:
        return 0
    return 2


@njit(cache=True, inline='always')
def region_verdict(region, xa, xb, va, vb, bounds, length, deep):
    """_verdict for the boundaries of a region over an interval of x from xa to xb (slopes
    va, vb; bounds on |x''| and |x^(3)|): 0 no crossing, 1 exactly one, 2 undecided; and
    the boundary (+1 or -1) that one crossing is of."""
    m, m3 = bounds
    if region == 1:
        return _verdict(xa - 1.0, xb - 1.0, va, vb, m, m3, length, deep), 1.0
    if region == -1:
        return _verdict(-1.0 - xa, -1.0 - xb, -va, -vb, m, m3, length, deep), -1.0
    up = _verdict(1.0 - xa, 1.0 - xb, -va, -vb, m, m3, length, deep)
    low = _verdict(xa + 1.0, xb + 1.0, va, vb, m, m3, length, deep)
    if up == 0 and low == 0:
        return 0, 0.0
    if up == 1 and low == 0:
        return 1, 1.0
    if low == 1 and up == 0:
        return 1, -1.0
    return 2, 0.0


@njit(cache=True, inline='always')
def hermite_root(ga, gb, sa, sb):
    """Where, in (0, 1), the cubic Hermite of end values ga > 0 >= gb and end slopes sa, sb
    (per unit interval) vanishes: Newton from the chord's root, kept inside the interval."""
    s = ga / (ga - gb)
    for _ in range(2):
        s2 = s * s
        p = ga * (2.0 * s2 * s - 3.0 * s2 + 1.0) + sa * (s2 * s - 2.0 * s2 + s) + gb * (
            3.0 * s2 - 2.0 * s2 * s) + sb * (s2 * s - s2)
        dp = (6.0 * (ga - gb) * (s2 - s) + sa * (3.0 * s2 - 4.0 * s + 1.0)
              + sb * (3.0 * s2 - 2.0 * s))
        if dp == 0.0:
            break
        sn = s - p / dp
        if not (0.0 < sn < 1.0):
            break
        s = sn
    return s


@njit(cache=True, inline='always')
def _x7_bound(search, two_zeta):
    """A bound on |x^(7)| over the segment: in contact the homogeneous derivative pair
    taken five derivatives on (its norm only decays), in the gap x'' decaying as
    exp(-2 zeta t); plus the particular part's."""
    if search.segment.contact:
        y, y_rate = derivative_pair_on(search.curvature[0], search.curvature[1], two_zeta, 5)
        return math.sqrt(y * y + y_rate * y_rate) + search.forced7
    return two_zeta ** 5 * search.curvature[0] + search.forced7


@njit(cache=True, inline='always')
def taylor_root(last, delta, boundary, bracket, x7_bound, segment, forcing):
    """The crossing near last.offset + delta (delta: Halley's step from its last
    evaluation) as the root of x's degree-6 Taylor polynomial there, its derivatives from
    the equation: no further evaluation. Newton's iteration on it stops once its next step
    would move x by less than TAYLOR_TOLERANCE. Accepted when the bound on |x^(7)| puts
    the polynomial's x' (and so its x) within TAYLOR_TOLERANCE there and the root lies in
    bracket (lo, hi). Returns whether it was, the root, and x' and the phases there."""
    qca, qsa, qce, qse = last.phases
    fa, te_force, omega, nu, two_zeta = (forcing.fa, forcing.te_force, forcing.omega,
                                         forcing.nu, forcing.two_zeta)
    kappa = 1.0 if segment.contact else 0.0
    x2, x3, x4 = derivatives(last.x, last.v, last.phases, segment.constant, forcing, kappa)
    x5 = -(fa * omega ** 3 * qca + te_force * nu ** 3 * qce) - two_zeta * x4 - kappa * x3
    x6 = fa * omega ** 4 * qsa + te_force * nu ** 4 * qse - two_zeta * x5 - kappa * x4
    c0, c1, c2, c3 = last.x - boundary, last.v, 0.5 * x2, x3 / 6.0
    c4, c5, c6 = x4 / 24.0, x5 / 120.0, x6 / 720.0
    d = delta
    settled = False
    v_root = 0.0
    for _ in range(4):
        value = c0 + d * (c1 + d * (c2 + d * (c3 + d * (c4 + d * (c5 + d * c6)))))
        slope = c1 + d * (2.0 * c2 + d * (3.0 * c3 + d * (4.0 * c4 + d * (5.0 * c5
                                                                         + d * 6.0 * c6))))
        curve = 2.0 * c2 + d * (6.0 * c3 + d * (12.0 * c4 + d * (20.0 * c5 + d * 30.0 * c6)))
        if slope == 0.0:
            break
        step = value / slope
        d -= step
        # Newton's next step would move x by about curve step^2 / 2: below TAYLOR_TOLERANCE
        # (the step itself short enough that the cubic term is smaller still) the root is
        # settled without it, and x' there follows from this point to the same order
        if abs(curve) * step * step <= TAYLOR_TOLERANCE and abs(step) <= 1e-6:   # of tau
            settled = True
            v_root = slope - curve * step
            break
    d2 = d * d
    root = last.offset + d
    lo, hi = bracket
    if not (settled and x7_bound * d2 * d2 * d2 <= 720.0 * TAYLOR_TOLERANCE and lo < root < hi
            and abs(omega * d) <= NODE_RHO and abs(nu * d) <= NODE_RHO):
        return False, root, NO_POLISH
    rc, rs = small_turn(omega * d)
    rs *= omega * d
    qca, qsa = qca * rc - qsa * rs, qsa * rc + qca * rs
    rc, rs = small_turn(nu * d)
    rs *= nu * d
    qce, qse = qce * rc - qse * rs, qse * rc + qce * rs
    return True, root, (True, v_root, (qca, qsa, qce, qse))


@njit(cache=True, inline='always')
def locate(interval, boundary, search, forcing, nodes, h):
    """The crossing of boundary certified in interval (start, end, x and x' at both) of the
    searched segment: Halley's iteration on the closed form from the Hermite root,
    safeguarded by bisection, and polished by the Taylor root once near. Returns the root,
    the LastEvaluation, the evaluations and the polish (see NO_POLISH)."""
    a, bb, xa, va, xb, vb = interval
    segment, region = search.segment, search.region
    kappa = 1.0 if segment.contact else 0.0
    sign = 1.0 if (region == 1 or (region == 0 and boundary < 0.0)) else -1.0
    span = bb - a
    lo, hi = a, bb
    ga = sign * (xa - boundary)
    gb = sign * (xb - boundary)
    r = a + span * hermite_root(ga, gb, sign * va * span, sign * vb * span)
    last = LastEvaluation(r, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0))
    evaluations = 0
    x7_bound = -1.0   # made once needed
    for _ in range(60):
        xr, vr, phases = state_at(r, segment, forcing, nodes)
        last = LastEvaluation(r, xr, vr, phases)
        evaluations += 1
        g = sign * (xr - boundary)
        if g == 0.0:
            break
        if g > 0.0:
            lo = r
        else:
            hi = r
        rate = sign * vr
        if rate != 0.0:
            # Halley: x'' from the equation, no evaluation
            bend = sign * (segment.constant + forcing.fa * phases[1] + forcing.te_force * phases[3]
                           - forcing.two_zeta * vr - kappa * xr)
            step = -g / rate
            den = 1.0 + 0.5 * bend * step / rate
            if den > 0.5:
                step /= den
            rn = r + step
        else:
            rn = 0.5 * (lo + hi)
        if not (lo < rn < hi):
            rn = 0.5 * (lo + hi)
        elif rate != 0.0 and abs(rn - r) > HALLEY_ACCEPT * h:
            # near enough, the root to round-off from the Taylor polynomial at r, without a
            # further evaluation
            if x7_bound < 0.0:
                x7_bound = _x7_bound(search, forcing.two_zeta)
            accepted, root, polish = taylor_root(last, rn - r, boundary, (lo, hi), x7_bound,
                                                  segment, forcing)
            if accepted:
                return root, last, evaluations, polish
        # cubic convergence: a step below HALLEY_ACCEPT h leaves an error of order its cube
        if abs(rn - r) <= HALLEY_ACCEPT * h or hi - lo <= 4e-16 * h:
            r = rn
            break
        r = rn
    return r, last, evaluations, NO_POLISH


@njit(cache=True, inline='always')
def _push(stack, top, interval, depth):
    a, b, xa, va, xb, vb = interval
    top += 1
    stack[top, ST_START], stack[top, ST_END] = a, b
    stack[top, ST_X_START], stack[top, ST_V_START] = xa, va
    stack[top, ST_X_END], stack[top, ST_V_END] = xb, vb
    stack[top, ST_DEPTH] = depth
    return top


@njit(cache=True, inline='always')
def first_crossing(search, crossings, stack, forcing, nodes, h):
    """The first crossing in the searched segment, certifying it left to right: the
    whole segment at once first (the common case), halving what is undecided. Returns
    the root (-1 if none), its boundary, Halley's LastEvaluation, the polish and the
    closed-form evaluations made."""
    root, boundary, polish = -1.0, 0.0, NO_POLISH
    last = LastEvaluation(0.0, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0))
    evaluations = 0
    bounds = (search.x2_bound, search.x3_bound)
    x, v, xe, ve = search.ends
    quick = region_verdict(search.region, x, xe, v, ve, bounds, search.length, False)
    if quick[0] == 0 or crossings >= MAX_CROSSINGS_PER_STEP or search.length <= 0.0:
        return root, boundary, last, polish, evaluations
    splits = 0
    top = _push(stack, -1, (0.0, search.length, x, v, xe, ve), 0.0)
    whole_segment = True
    while top >= 0:
        a, bb = stack[top, ST_START], stack[top, ST_END]
        xa, va = stack[top, ST_X_START], stack[top, ST_V_START]
        xb, vb = stack[top, ST_X_END], stack[top, ST_V_END]
        depth = stack[top, ST_DEPTH]
        top -= 1
        span = bb - a
        if whole_segment:
            verdict, side = quick
            whole_segment = False
        else:
            deep = depth >= MAX_DEPTH or splits >= MAX_SPLITS
            verdict, side = region_verdict(search.region, xa, xb, va, vb, bounds, span, deep)
        if verdict == 0:
            continue
        if verdict == 1:
            boundary = side
            root, last, n, polish = locate((a, bb, xa, va, xb, vb), boundary, search, forcing,
                                           nodes, h)
            evaluations += n
            break
        mid = 0.5 * (a + bb)
        splits += 1
        xm, vm, _ = state_at(mid, search.segment, forcing, nodes)
        evaluations += 1
        top = _push(stack, top, (mid, bb, xm, vm, xb, vb), depth + 1.0)
        top = _push(stack, top, (a, mid, xa, va, xm, vm), depth + 1.0)
    return root, boundary, last, polish, evaluations


@njit(cache=True, inline='always')
def at_root(root, last, polish, segment, forcing, nodes, h):
    """x' and the phases at a located root: from the Taylor polynomial that gave it; else
    from Halley's last evaluation by a short Taylor step when the root lies within
    HALLEY_ACCEPT h of it (to O(shift^3), round-off); else from the closed form."""
    polished, v_root, phases = polish
    if polished:
        return v_root, phases
    shift = root - last.offset
    if abs(shift) <= HALLEY_ACCEPT * h:
        qca, qsa, qce, qse = last.phases
        kappa = 1.0 if segment.contact else 0.0
        acc = (segment.constant + forcing.fa * qsa + forcing.te_force * qse
               - forcing.two_zeta * last.v - kappa * last.x)
        jerk = (forcing.fa * forcing.omega * qca + forcing.te_force * forcing.nu * qce
                - forcing.two_zeta * acc - kappa * last.v)
        vr = last.v + shift * (acc + 0.5 * jerk * shift)
        ta, tb = forcing.omega * shift, forcing.nu * shift
        return vr, (qca * (1.0 - 0.5 * ta * ta) - qsa * ta, qsa * (1.0 - 0.5 * ta * ta) + qca * ta,
                    qce * (1.0 - 0.5 * tb * tb) - qse * tb, qse * (1.0 - 0.5 * tb * tb) + qce * tb)
    _, vr, phases = state_at(root, segment, forcing, nodes)
    return vr, phases
