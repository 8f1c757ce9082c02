"""Compiled exact kernel: the rig's motion in closed form between impacts.

In each region (drive contact x > 1, gap, back contact x < -1) the equation in
the deflection x is linear with constant coefficients,

    x'' + 2 zeta x' + kappa x = C + Fa sin(Omega tau) + eps nu^2 sin(nu tau),

kappa = 1 in contact (C = Fm + region), 0 in the gap (C = Fm); the harmonic of
nu is the sine TE's -eps''. A parabolic TE has a constant -eps'' = 16 eps
(nu/2 pi)^2 within each mesh cycle (added to C), and at each tooth-pair junction
x' jumps by -16 eps nu/(2 pi) (u' = x' + eps' is continuous): a forced split.

A step maps the state by the region's homogeneous transition, plus the
particular solutions of the harmonics (bounded trigonometric terms) and of the
constant (anchored at the step start, through expm1 in the gap, whose roots are
0 and -2 zeta). A whole step is one precomputed row per output on (x, x', the
phases' cos and sin, 1). Partial lengths need no exp, sin or cos: transitions
and rotations are tabled at nodes spaced over a step, and the rest (within half
a spacing, where no motion turns by more than NODE_RHO) comes from short
series. Harmonic phases come from the step index alone (exact every
RESYNC_EXACT_STEPS, rotated in between), so chunking changes nothing, bit for bit.

Most steps take a fast path: whole, both ends off the boundary by more than the
dip the bound below allows, and x' and W' keeping their signs (no interior
extremum to take). A contact is settled once the homogeneous part's (x, x') norm,
which only decays, is within the margin by which the constant force less the
harmonics' amplitudes keeps x off the boundary: it then holds for the rest of the
call, the fast path needs no bound, and a run of such steps goes on in
_settled_run, a small function whose values stay in registers. Either way a step
maps the state by the same arithmetic (hence no FMA contraction, below), so
where a choice falls changes nothing.

Crossings: a step whose ends lie in one region may still leave it (grazing).
The homogeneous part only decays, which bounds |x''| over a whole piece of a
step by its start values plus the harmonics' sum of w^2 |H|; with that bound a
sub-interval is certified free of crossings (its lower envelope stays off the
boundary, or x is monotone there) or to hold exactly one, else it is halved.
A certified crossing is located to round-off by Halley on the closed form,
from the root of the cubic Hermite through the interval's ends, safeguarded by
bisection; once Halley's step lies where a bound on x^(7) puts the degree-6 Taylor
polynomial at its last point within TAYLOR_TOLERANCE (derivatives from the equation),
the root comes from the polynomial, with no further evaluation. The step resumes in
the new region, its rest mapped by the closed form. The tangent vector is mapped by
the same homogeneous transitions (the vector field is continuous at |x| = 1: no
saltation).

Per-chunk statistics: peak |W| and the extremes of x are exact to EXTREME_TOLERANCE:
where x' (for x) or W' = 2 zeta x'' + x' (for W, in contact) changes sign in a segment
and neither screen (the cubic Hermite through its ends, then the septic through their
first three derivatives, each within its remainder) rules out that its interior
extremum beats the running one by more, that extremum is located by Halley's iteration
on the closed form (its derivatives from the equation), the value taken from the cubic at
the last point. The septic screens, and the searches they leave, are deferred to a batch
(_septic_batch: when SEPTIC_ROWS segments wait, before a settled run, at the call's end)
whose septic peaks are one vectorised loop; the running extremes it judges them by then
include the step ends since, which can only rule more out. The sum of W^2 (RMS) is taken
at step ends.

Conventions as kernel.advance: flat arrays, status codes, no exceptions; the
state slots S_U, S_V hold x and x' here (not u = x + eps). No FMA contraction: one
expression at two places in the code (a fast and a slow step, a run and the loop) must
round alike, or chunking would change the trajectory in the last bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .kernel import (K_REGION, K_STEP, N_FLOAT_STATS, N_INT_STATS, S_LOG_GROWTH,
                     S_TANGENT_U, S_TANGENT_V, S_U, S_V, SAMPLE_ROWS, STATUS_BAD_ARGUMENT,
                     STATUS_NONFINITE, STATUS_OK, STROBE_ROWS, TE_PARABOLIC, TE_SINE, TWO_PI,
                     C_EPS, C_FA, C_FM, C_MESH_CYCLES, C_NU, C_OMEGA,
                     C_STEP, C_ULTRASONIC_CYCLES, C_WN, C_ZETA, cycle_phase, cos_sin_at,
                     record_sample, record_strobe, renormalised, write_back, crossed)

MAX_CROSSINGS_PER_STEP = 16
MAX_DEPTH = 48                # halvings of a step before an undecided interval is accepted
MAX_SPLITS = 400              # halvings per segment (a budget: undecided beyond it is accepted)
NODE_RHO = 0.05               # the most any motion turns (rad) over half a node spacing
STACK = MAX_DEPTH + 2
HALLEY_ACCEPT = 2e-6          # the last crossing step (of h) after which the root is taken
TAYLOR_TOLERANCE = 1e-17      # remainder allowed to the degree-6 Taylor polynomial at a root
SETTLED_SLACK = 1e-9          # round-off allowance of the settled-contact certificate
NO_REGION = 2
# An interior extremum is searched only where it could beat the running one by more than
# this (non-dimensional: of b for x, of k_m b for W): a periodic motion's every turn
# equals the last to round-off, which no bound can rule out, and a search per turn took
# a fifth of the 0 N m run. The states themselves are exact to about 1e-13 over a chunk.
EXTREME_TOLERANCE = 1e-12
# Phases are computed exactly (Dekker's product and two sincos) every
# RESYNC_EXACT_STEPS steps and rotated in between; the rotations drift by about 5e-15 over
# 128 (measured), far inside the kernel's 1e-12. Every 32 steps (kernel.RESYNC_STEPS, the
# RK4 kernel's, whose steps are 30 times shorter) the sincos took 7 % of a quiet step.
RESYNC_EXACT_STEPS = 128

# Counters of the work done (int_stats slots after the kernel's own).
I_EVALUATIONS = N_INT_STATS   # evaluations at a partial length (halvings, Halley, extremes)
I_CROSSINGS = N_INT_STATS + 1  # crossings located
I_SLOW_STEPS = N_INT_STATS + 2  # steps off the fast path
I_SEARCHES = N_INT_STATS + 3   # segments whose interior extremum (of x, of W) was searched
I_SETTLED_STEPS = N_INT_STATS + 4  # steps taken in _settled_run
I_SEPTIC_SCREENS = N_INT_STATS + 5  # segments screened by the septic (in _septic_batch)
N_EXACT_INT_STATS = N_INT_STATS + 6

# The gap's transition for 2 zeta L < 0.25 from series in q = 2 zeta L, to q^17: their terms
# 1/(n+1)! and 2/(n+2)!, tabled (a global tuple is a constant to numba)
GAP_SERIES_TERMS = 18
_GAP_SERIES1 = tuple(1.0 / math.factorial(n + 1) for n in range(GAP_SERIES_TERMS))
_GAP_SERIES2 = tuple(2.0 / math.factorial(n + 2) for n in range(GAP_SERIES_TERMS))


@njit(cache=True, inline='always')
def _transition(contact, length, zeta, damped):
    """Homogeneous map (p11, p12, p21, p22) over length, and (kx, kv): the response
    to a unit constant force from rest. Exact at zeta = 0 and zeta = 1."""
    if contact:
        e = math.exp(-zeta * length)
        y = damped * length
        if y < 1e-4:
            sn = length * (1.0 - y * y / 6.0)
            cs = 1.0 - 0.5 * y * y + y * y * y * y / 24.0
        else:
            sn = math.sin(y) / damped
            cs = math.cos(y)
        p11 = e * (cs + zeta * sn)
        p21 = -e * sn
        return p11, e * sn, p21, e * (cs - zeta * sn), 1.0 - p11, -p21
    a = 2.0 * zeta
    q = a * length
    if q < 0.25:
        # phi1 = (1 - e^-q)/a = L sum (-q)^n/(n+1)! and phi2 = (L - phi1)/a = L^2 sum
        # (-q)^n/(n+2)! by their series: no cancellation. Horner in -q on tabled terms (a
        # division per term was two thirds of the node table, which every kernel call makes)
        s1 = 0.0
        s2 = 0.0
        for n in range(GAP_SERIES_TERMS - 1, -1, -1):
            s1 = s1 * -q + _GAP_SERIES1[n]
            s2 = s2 * -q + _GAP_SERIES2[n]
        phi1 = length * s1
        phi2 = 0.5 * length * length * s2
    else:
        phi1 = -math.expm1(-q) / a
        phi2 = (length - phi1) / a
    return 1.0, phi1, 0.0, math.exp(-q), phi2, phi1


@njit(cache=True, inline='always')
def _small_turn(y):
    """cos y and sin(y) / y for |y| <= NODE_RHO, to round-off: their Taylor series to
    y^10, by Estrin's scheme in y^2 (three short chains instead of one long one)."""
    z = y * y
    z2 = z * z
    z4 = z2 * z2
    c = ((1.0 - z * (1.0 / 2.0)) + z2 * (1.0 / 24.0 - z * (1.0 / 720.0))
         + z4 * (1.0 / 40320.0 - z * (1.0 / 3628800.0)))
    s = ((1.0 - z * (1.0 / 6.0)) + z2 * (1.0 / 120.0 - z * (1.0 / 5040.0))
         + z4 * (1.0 / 362880.0 - z * (1.0 / 39916800.0)))
    return c, s


@njit(cache=True, inline='always')
def _decay_series(q):
    """(1 - e^-q) / q and (q - 1 + e^-q) / q^2 for |q| <= NODE_RHO, to round-off: the
    series sum (-q)^n / (n + 1)! and sum (-q)^n / (n + 2)! to q^9, by Estrin's scheme."""
    q2 = q * q
    q4 = q2 * q2
    q8 = q4 * q4
    s1 = ((1.0 - q * (1.0 / 2.0)) + q2 * (1.0 / 6.0 - q * (1.0 / 24.0))
          + q4 * ((1.0 / 120.0 - q * (1.0 / 720.0)) + q2 * (1.0 / 5040.0 - q * (1.0 / 40320.0)))
          + q8 * (1.0 / 362880.0 - q * (1.0 / 3628800.0)))
    s2 = ((1.0 / 2.0 - q * (1.0 / 6.0)) + q2 * (1.0 / 24.0 - q * (1.0 / 120.0))
          + q4 * ((1.0 / 720.0 - q * (1.0 / 5040.0)) + q2 * (1.0 / 40320.0 - q * (1.0 / 362880.0)))
          + q8 * (1.0 / 3628800.0 - q * (1.0 / 39916800.0)))
    return s1, s2


@njit(cache=True, inline='always')
def _transition_at(contact, t, zeta, damped, nodes, nodes_per_length):
    """_transition over t (at most a step) without exp, sin or cos: the nearest node's
    tabled transition composed with the rest's, from short series (P(t) = P(r) P_j,
    K(t) = P(r) K_j + K(r))."""
    j = min(nodes.shape[0] - 1, int(t * nodes_per_length + 0.5))
    r = t - nodes[j, 0]
    if contact:
        s1, _ = _decay_series(zeta * r)
        e = 1.0 - zeta * r * s1
        cs, sinc = _small_turn(damped * r)
        sn = r * sinc
        q11, q12, q21, q22 = e * (cs + zeta * sn), e * sn, -e * sn, e * (cs - zeta * sn)
        kx, kv = 1.0 - q11, -q21
        o = 7
    else:
        s1, s2 = _decay_series(2.0 * zeta * r)
        phi1 = r * s1
        q11, q12, q21, q22 = 1.0, phi1, 0.0, 1.0 - 2.0 * zeta * phi1
        kx, kv = r * r * s2, phi1
        o = 1
    p11, p12, p21, p22 = nodes[j, o], nodes[j, o + 1], nodes[j, o + 2], nodes[j, o + 3]
    return (q11 * p11 + q12 * p21, q11 * p12 + q12 * p22, q21 * p11 + q22 * p21,
            q21 * p12 + q22 * p22, q11 * nodes[j, o + 4] + q12 * nodes[j, o + 5] + kx,
            q21 * nodes[j, o + 4] + q22 * nodes[j, o + 5] + kv)


@njit(cache=True, inline='always')
def _phases_on(t, ca, sa, ce, se, omega, nu, nodes, nodes_per_length):
    """Both phases moved on by t (at most a step): the nearest node's tabled rotation,
    then a small turn for the rest; no sin or cos called."""
    j = min(nodes.shape[0] - 1, int(t * nodes_per_length + 0.5))
    r = t - nodes[j, 0]
    rc, rs = nodes[j, 13], nodes[j, 14]
    ca, sa = ca * rc - sa * rs, sa * rc + ca * rs
    rc, rs = _small_turn(omega * r)
    rs *= omega * r
    ca, sa = ca * rc - sa * rs, sa * rc + ca * rs
    rc, rs = nodes[j, 15], nodes[j, 16]
    ce, se = ce * rc - se * rs, se * rc + ce * rs
    rc, rs = _small_turn(nu * r)
    rs *= nu * r
    ce, se = ce * rc - se * rs, se * rc + ce * rs
    return ca, sa, ce, se


@njit(cache=True)
def _node_table(h, zeta, damped, omega, nu):
    """Per node j h / n_nodes of a step: its offset, the gap's and the contact's
    transitions (columns 1-6, 7-12) and both rotations (13-16); n_nodes + 1 nodes, so that
    an offset lies within half a spacing of one, over which the fastest motion turns by
    NODE_RHO at most. Each node's from the last by one spacing's (off by a few ulps at the
    last node): the table is made on every call, and 88 calls of cos and sin, then 44 of
    exp, sin and cos, were most of its time."""
    n_nodes = max(1, int(math.ceil((max(1.0, omega, nu) + 2.0 * zeta) * h / (2.0 * NODE_RHO))))
    nodes = np.empty((n_nodes + 1, 17))
    spacing = h / n_nodes
    turn_ca, turn_sa = math.cos(omega * spacing), math.sin(omega * spacing)
    turn_ce, turn_se = math.cos(nu * spacing), math.sin(nu * spacing)
    ca, sa, ce, se = 1.0, 0.0, 1.0, 0.0
    g11, g12, g21, g22, gx, gv = _transition(False, spacing, zeta, damped)
    c11, c12, c21, c22, cx, cv = _transition(True, spacing, zeta, damped)
    gap = (1.0, 0.0, 0.0, 1.0, 0.0, 0.0)
    contact = (1.0, 0.0, 0.0, 1.0, 0.0, 0.0)
    for j in range(n_nodes + 1):
        nodes[j, 0] = h * j / n_nodes
        for i in range(6):
            nodes[j, 1 + i] = gap[i]
            nodes[j, 7 + i] = contact[i]
        nodes[j, 13], nodes[j, 14], nodes[j, 15], nodes[j, 16] = ca, sa, ce, se
        # P(t + s) = P(s) P(t); K(t + s) = P(s) K(t) + K(s) (the response from rest)
        p11, p12, p21, p22, kx, kv = gap
        gap = (g11 * p11 + g12 * p21, g11 * p12 + g12 * p22, g21 * p11 + g22 * p21,
               g21 * p12 + g22 * p22, g11 * kx + g12 * kv + gx, g21 * kx + g22 * kv + gv)
        p11, p12, p21, p22, kx, kv = contact
        contact = (c11 * p11 + c12 * p21, c11 * p12 + c12 * p22, c21 * p11 + c22 * p21,
                   c21 * p12 + c22 * p22, c11 * kx + c12 * kv + cx, c21 * kx + c22 * kv + cv)
        ca, sa = ca * turn_ca - sa * turn_sa, sa * turn_ca + ca * turn_sa
        ce, se = ce * turn_ce - se * turn_se, se * turn_ce + ce * turn_se
    return nodes


@njit(cache=True, inline='always')
def _state_at(t, contact, zeta, damped, dx, dv, c, har, hai, her, hei, omega, nu, ca, sa, ce, se,
              nodes, nodes_per_length):
    """x and x' at offset t into a segment, from the closed form anchored at its start
    (see _closed_form), with the phases there."""
    p11, p12, p21, p22, kx, kv = _transition_at(contact, t, zeta, damped, nodes, nodes_per_length)
    ca, sa, ce, se = _phases_on(t, ca, sa, ce, se, omega, nu, nodes, nodes_per_length)
    x = p11 * dx + p12 * dv + har * sa + hai * ca + her * se + hei * ce + c * kx
    v = p21 * dx + p22 * dv + omega * (har * ca - hai * sa) + nu * (her * ce - hei * se) + c * kv
    return x, v, ca, sa, ce, se


@njit(cache=True, inline='always')
def _equation_derivatives(x, v, ca, sa, ce, se, c, fa, te_force, omega, nu, two_zeta, kappa):
    """x'', x^(3) and x^(4) from the equation at (x, x') and the phases there."""
    a = c + fa * sa + te_force * se - two_zeta * v - kappa * x
    j = fa * omega * ca + te_force * nu * ce - two_zeta * a - kappa * v
    q = -(fa * omega * omega * sa + te_force * nu * nu * se) - two_zeta * j - kappa * a
    return a, j, q


@njit(cache=True, inline='always')
def _closed_form(t, contact, zeta, damped, dx, dv, c, har, hai, her, hei, omega, nu, fa, te_force,
                 ca, sa, ce, se, nodes, nodes_per_length):
    """x and its first four derivatives at offset t into a segment, from the closed form
    anchored at its start: dx, dv the state less the harmonics' particular solution there,
    c the constant force, (ca, sa), (ce, se) the ultrasonic and mesh phases at the start.
    Tabled transitions and rotations at the nearest node and short series for the rest:
    no exp, sin or cos."""
    x, v, ca, sa, ce, se = _state_at(t, contact, zeta, damped, dx, dv, c, har, hai, her, hei, omega,
                                     nu, ca, sa, ce, se, nodes, nodes_per_length)
    a, j, q = _equation_derivatives(x, v, ca, sa, ce, se, c, fa, te_force, omega, nu,
                                    2.0 * zeta, 1.0 if contact else 0.0)
    return x, v, a, j, q


@njit(cache=True, inline='always')
def _extremum(of_force, t0, t1, g0, g1, t, h, contact, zeta, damped, dx, dv, c, har, hai, her,
              hei, omega, nu, fa, te_force, ca, sa, ce, se, nodes, nodes_per_length):
    """The extremum between t0 and t1 of x (of_force False) or of W + region = 2 zeta x' + x
    (in contact), whose slope goes from g0 to g1 of opposite signs: Halley's iteration on
    the slope from t (cubic convergence: the slope's first two derivatives come with it),
    safeguarded by bisection, on the closed form. Once a step is below 1e-4 h the value
    follows from the cubic Taylor polynomial at the last point, to O(step^4): no further
    evaluation."""
    lo, hi, g_lo = t0, t1, g0
    y = 0.0
    for _ in range(60):
        x, v, a, j, q = _closed_form(t, contact, zeta, damped, dx, dv, c, har, hai, her, hei, omega,
                                     nu, fa, te_force, ca, sa, ce, se, nodes, nodes_per_length)
        if of_force:
            y, g, dg, ddg = 2.0 * zeta * v + x, 2.0 * zeta * a + v, 2.0 * zeta * j + a, 2.0 * zeta * q + j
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


@njit(cache=True, inline='always')
def _hermite_root(ga, gb, sa, sb):
    """Where, in (0, 1), the cubic Hermite of end values ga > 0 >= gb and end slopes sa, sb
    (per unit interval) vanishes: Newton from the chord's root, kept inside the interval."""
    s = ga / (ga - gb)
    for _ in range(2):
        s2 = s * s
        p = ga * (2.0 * s2 * s - 3.0 * s2 + 1.0) + sa * (s2 * s - 2.0 * s2 + s) + gb * (
            3.0 * s2 - 2.0 * s2 * s) + sb * (s2 * s - s2)
        dp = 6.0 * (ga - gb) * (s2 - s) + sa * (3.0 * s2 - 4.0 * s + 1.0) + sb * (3.0 * s2 - 2.0 * s)
        if dp == 0.0:
            break
        sn = s - p / dp
        if not (0.0 < sn < 1.0):
            break
        s = sn
    return s


@njit(cache=True, inline='always')
def _taylor_root(r, delta, xr, vr, phases, boundary, lo, hi, m7, forcing):
    """The crossing near r + delta (delta: Halley's step from r, whose x, x' and phases are
    known) as the root of x's degree-6 Taylor polynomial at r, its derivatives from the
    equation: no further evaluation. Newton's iteration on it stops once its next step
    would move x by less than TAYLOR_TOLERANCE. Accepted when the bound m7 on |x^(7)| puts
    the polynomial's x' (and so its x) within TAYLOR_TOLERANCE there and the root lies in
    (lo, hi). Returns whether it was, the root, x' and the phases there."""
    qca, qsa, qce, qse = phases
    c, fa, te_force, omega, nu, two_zeta, kappa = forcing
    x2, x3, x4 = _equation_derivatives(xr, vr, qca, qsa, qce, qse, c, fa, te_force, omega, nu,
                                       two_zeta, kappa)
    x5 = -(fa * omega ** 3 * qca + te_force * nu ** 3 * qce) - two_zeta * x4 - kappa * x3
    x6 = fa * omega ** 4 * qsa + te_force * nu ** 4 * qse - two_zeta * x5 - kappa * x4
    c0, c1, c2, c3 = xr - boundary, vr, 0.5 * x2, x3 / 6.0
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
    root = r + d
    if not (settled and m7 * d2 * d2 * d2 <= 720.0 * TAYLOR_TOLERANCE and lo < root < hi
            and abs(omega * d) <= NODE_RHO and abs(nu * d) <= NODE_RHO):
        return False, root, 0.0, qca, qsa, qce, qse
    rc, rs = _small_turn(omega * d)
    rs *= omega * d
    qca, qsa = qca * rc - qsa * rs, qsa * rc + qca * rs
    rc, rs = _small_turn(nu * d)
    rs *= nu * d
    qce, qse = qce * rc - qse * rs, qse * rc + qce * rs
    return True, root, v_root, qca, qsa, qce, qse


@njit(cache=True, inline='always')
def _hermite_extreme(y0, s0, y1, s1, length):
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
def _region_verdict(region, xa, xb, va, vb, m, m3, length, deep):
    """_verdict for the boundaries of a region over an interval of x from xa to xb (slopes
    va, vb): 0 no crossing, 1 exactly one, 2 undecided; and the boundary (+1 or -1) that
    one crossing is of."""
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


@njit(cache=True)   # out of line: called for 2 % of steps, inlined it cost the loop 4 to 8 %
def _segment_extremes(need_x, need_w, w0, w1, at_step_end, ends, region, h, segment, phases,
                      max_x, min_x, peak, nodes, nodes_per_length):
    """The running extremes updated by the interior extremum of x (need_x) and of |W|
    (need_w; w0, w1 the slopes of W at the segment's ends, w1 known only at_step_end) in
    a segment; also the closed-form evaluations done. ends: x, x' at both ends and the
    segment's length; segment: its region's constants and start state less the
    particular solution; phases: at its start and at the step's end. (Tuples keep the
    call within the 30 arguments an inlined call may take.)"""
    x, v, x_end, v_end, t_end = ends
    contact, zeta, damped, c, dx, dv, har, hai, her, hei, omega, nu, fa, te_force = segment
    ca, sa, ce, se, ca1, sa1, ce1, se1 = phases
    evaluations = 0
    two_zeta = 2.0 * zeta
    kappa = 1.0 if contact else 0.0
    # first guesses: the Hermite cubic's root where the end slopes are known from the
    # equation (at a step's end, whose phases are known), else the chord's
    a0 = c + fa * sa + te_force * se - two_zeta * v - kappa * x
    a1 = c + fa * sa1 + te_force * se1 - two_zeta * v_end - kappa * x_end
    if need_x:
        guess = t_end * v / (v - v_end)
        if at_step_end:
            guess = t_end * _hermite_root(abs(v), -abs(v_end), math.copysign(t_end * a0, v),
                                          math.copysign(t_end * a1, v))
        xt = _extremum(False, 0.0, t_end, v, v_end, guess, h, contact, zeta, damped, dx, dv, c,
                       har, hai, her, hei, omega, nu, fa, te_force, ca, sa, ce, se, nodes,
                       nodes_per_length)
        max_x = max(max_x, xt)
        min_x = min(min_x, xt)
        evaluations += 1
    if need_w and not at_step_end:
        _, v1, a1, _, _ = _closed_form(t_end, contact, zeta, damped, dx, dv, c, har, hai, her,
                                       hei, omega, nu, fa, te_force, ca, sa, ce, se, nodes,
                                       nodes_per_length)
        w1 = two_zeta * a1 + v1
        need_w = w1 * region < 0.0
        evaluations += 1
    if need_w:
        guess = t_end * w0 / (w0 - w1)
        if at_step_end:
            j0 = fa * omega * ca + te_force * nu * ce - two_zeta * a0 - kappa * v
            j1 = fa * omega * ca1 + te_force * nu * ce1 - two_zeta * a1 - kappa * v_end
            guess = t_end * _hermite_root(abs(w0), -abs(w1),
                                          math.copysign(t_end * (two_zeta * j0 + a0), w0),
                                          math.copysign(t_end * (two_zeta * j1 + a1), w0))
        wt = _extremum(True, 0.0, t_end, w0, w1, guess, h, contact, zeta, damped, dx, dv, c, har,
                       hai, her, hei, omega, nu, fa, te_force, ca, sa, ce, se, nodes,
                       nodes_per_length)
        peak = max(peak, abs(wt - region))
        evaluations += 1
    return max_x, min_x, peak, evaluations


@njit(cache=True)
def _whole_step_rows(full, har, hai, her, hei, const, omega, nu, rot_ca, rot_sa, rot_ce, rot_se):
    """Per region, (x, x') at a step's end as rows on (x, x', cos, sin of the ultrasonic
    phase, cos, sin of the mesh phase, 1) at its start: the transition applied to the state
    less the harmonics' particular solution, plus that solution one step on. One dot
    product per output instead of rebuilding the particular solution at both ends."""
    rows = np.zeros((3, 2, 7))
    for ri in range(3):
        # particular (x, x') per (ca, sa, ce, se), at the start and one step on (tuples: the
        # table is made on every call, and six small arrays per region were most of its time)
        ar, ai, er, ei = har[ri], hai[ri], her[ri], hei[ri]
        start_x = (ai, ar, ei, er)
        start_v = (omega * ar, -omega * ai, nu * er, -nu * ei)
        end_x = (ar * rot_sa + ai * rot_ca, ar * rot_ca - ai * rot_sa,
                 er * rot_se + ei * rot_ce, er * rot_ce - ei * rot_se)
        end_v = (omega * (ar * rot_ca - ai * rot_sa), -omega * (ar * rot_sa + ai * rot_ca),
                 nu * (er * rot_ce - ei * rot_se), -nu * (er * rot_se + ei * rot_ce))
        for out in range(2):
            a, b = full[ri, 2 * out], full[ri, 2 * out + 1]
            end = end_x if out == 0 else end_v
            rows[ri, out, 0] = a
            rows[ri, out, 1] = b
            for j in range(4):
                rows[ri, out, 2 + j] = end[j] - a * start_x[j] - b * start_v[j]
            rows[ri, out, 6] = const[ri] * full[ri, 4 + out]
    return rows


@njit(cache=True, inline='always')
def _whole_step(rows, ri, x, v, ca, sa, ce, se):
    """(x, x') one whole step on in region ri + 1 (see _whole_step_rows). The state's terms
    come last, so that the chain from one step's x to the next stays short."""
    xe = ((rows[ri, 0, 2] * ca + rows[ri, 0, 3] * sa + rows[ri, 0, 4] * ce
           + rows[ri, 0, 5] * se + rows[ri, 0, 6]) + (rows[ri, 0, 0] * x + rows[ri, 0, 1] * v))
    ve = ((rows[ri, 1, 2] * ca + rows[ri, 1, 3] * sa + rows[ri, 1, 4] * ce
           + rows[ri, 1, 5] * se + rows[ri, 1, 6]) + (rows[ri, 1, 0] * x + rows[ri, 1, 1] * v))
    return xe, ve


@njit(cache=True, inline='always')
def _phases_at(k, ca, sa, ce, se, rotation, cycles_a, cycles_e):
    """The phases' cos and sin at step k from those at k - 1: exact every
    RESYNC_EXACT_STEPS, else rotated by one step (rotation: its cos and sin for each). One
    place for this arithmetic, so that every caller rounds alike."""
    if k % RESYNC_EXACT_STEPS == 0:
        ca, sa = cos_sin_at(k, cycles_a)
        ce, se = cos_sin_at(k, cycles_e)
        return ca, sa, ce, se
    rot_ca, rot_sa, rot_ce, rot_se = rotation
    return (ca * rot_ca - sa * rot_sa, sa * rot_ca + ca * rot_sa,
            ce * rot_ce - se * rot_se, se * rot_ce + ce * rot_se)


@njit(cache=True, inline='always')
def _contact_w_rate(c, x, v, sa, se, fa, te_force, two_zeta):
    """W' = 2 zeta x'' + x' in contact (x'' from the equation, constant force c), at phases
    whose ultrasonic and mesh sines are sa, se."""
    return two_zeta * (c + fa * sa + te_force * se - two_zeta * v - x) + v


@njit(cache=True, inline='always')
def _pair_on(dx, dv, two_zeta, n):
    """A contact's homogeneous derivative pair (y, y') taken n derivatives on, from the
    equation y'' = -y - 2 zeta y'. Each such pair is itself a solution, whose norm only
    decays: its norm now bounds |y| from now on."""
    for _ in range(n):
        dx, dv = dv, -dx - two_zeta * dv
    return dx, dv


@njit(cache=True, inline='always')
def _contact_bounds45(hom2, hom3, two_zeta):
    """Bounds on |x^(4)| and |x^(5)| of a contact's homogeneous part from now on, from its
    x'' and x^(3) now (see _pair_on)."""
    dx, dv = _pair_on(hom2, hom3, two_zeta, 2)
    m4 = math.sqrt(dx * dx + dv * dv)
    dx, dv = _pair_on(dx, dv, two_zeta, 1)
    return m4, math.sqrt(dx * dx + dv * dv)


@njit(cache=True, inline='always')
def _turn_cannot_count(turn_x, turn_w, x, v, xe, ve, w0, w1, region, c, h, phases, turn,
                       extremes):
    """Whether no interior extremum of x (turn_x: x' changes sign) or of W (turn_w) in a
    whole contact step can beat the running extremes by more than EXTREME_TOLERANCE: the
    cubic Hermite through the ends, within its remainder, as advance_exact screens a
    segment. phases: at the step's start; turn: the region's particular coefficients and
    the forcing's bounds on the 4th and 5th derivatives."""
    ca, sa, ce, se = phases
    har, hai, her, hei, omega, nu, two_zeta, forced4, forced5 = turn
    max_x, min_x, peak = extremes
    dx = x - (har * sa + hai * ca + her * se + hei * ce) - c
    dv = v - (omega * (har * ca - hai * sa) + nu * (her * ce - hei * se))
    hom2 = -dx - two_zeta * dv
    m4, m5 = _contact_bounds45(hom2, -dv - two_zeta * hom2, two_zeta)
    m4 += forced4
    m5 += forced5
    remainder = h ** 4 / 384.0
    if turn_x:
        xh = _hermite_extreme(x, v, xe, ve, h)
        rest = m4 * remainder + 1e-13
        if v > 0.0:
            if not (xh + rest <= max_x + EXTREME_TOLERANCE):    # NaN: it may count
                return False
        elif not (xh - rest >= min_x - EXTREME_TOLERANCE):
            return False
    if turn_w:
        yh = _hermite_extreme(two_zeta * v + x, w0, two_zeta * ve + xe, w1, h)
        reach = abs(yh - region) + (two_zeta * m5 + m4) * remainder
        if not (reach + 1e-13 <= peak + EXTREME_TOLERANCE):
            return False
    return True


@njit(cache=True, error_model='numpy')   # no zero checks: a loop without branches
def _septic_peaks(ends, out, n):
    """For each of n columns of ends (f0..f3 at an interval's start, g0..g3 at its end, its
    length; f' from > 0 to < 0) the septic Hermite P of f and its first three derivatives
    at both ends, at its maximum inside: found from the chord root of f' by three Newton
    steps on P' and corrected by what P' and P'' there say is left. With a bound M on
    |f^(8)|, f's interior maximum lies within M (length / 2)^8 / 8! of it (the
    interpolation's remainder). NaN where P may turn more than once or the maximum is not
    found (the caller then searches). Written without branches, so that the loop is
    vectorised: 26 against 86 ns a peak, taken one by one."""
    for i in range(n):
        f0, f1, f2, f3 = ends[0, i], ends[1, i], ends[2, i], ends[3, i]
        g0, g1, g2, g3, length = ends[4, i], ends[5, i], ends[6, i], ends[7, i], ends[8, i]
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
        # most as many roots there as sign changes; zeros skipped), so the maximum found is
        # P's over the interval
        c1, c2, c3, c4, c5, c6 = 2.0 * t2, 3.0 * t3, 4.0 * a0, 5.0 * a1, 6.0 * a2, 7.0 * a3
        changes = 0
        last = t1
        for b in (t1 + c1 / 6.0, t1 + c1 / 3.0 + c2 / 15.0, t1 + 0.5 * c1 + 0.2 * c2 + 0.05 * c3,
                  t1 + c1 * (2.0 / 3.0) + 0.4 * c2 + 0.2 * c3 + c4 / 15.0,
                  t1 + c1 * (5.0 / 6.0) + c2 * (2.0 / 3.0) + 0.5 * c3 + c4 / 3.0 + c5 / 6.0,
                  t1 + c1 + c2 + c3 + c4 + c5 + c6):
            counted = b != 0.0
            changes += counted and ((b > 0.0) != (last > 0.0))
            last = b if counted else last
        found = changes == 1
        u = t1 / (t1 - length * g1)
        d1 = d2 = 0.0
        for newton in range(4):
            d1 = t1 + u * (2.0 * t2 + u * (3.0 * t3 + u * (4.0 * a0 + u * (5.0 * a1 + u * (
                6.0 * a2 + u * 7.0 * a3)))))
            d2 = 2.0 * t2 + u * (6.0 * t3 + u * (12.0 * a0 + u * (20.0 * a1 + u * (
                30.0 * a2 + u * 42.0 * a3))))
            found = found and d2 < 0.0
            if newton < 3:
                u -= d1 / d2
                found = found and 0.0 < u < 1.0
        value = t0 + u * (t1 + u * (t2 + u * (t3 + u * (a0 + u * (a1 + u * (a2 + u * a3))))))
        out[i] = value - d1 * d1 / d2 if found else math.nan


# A segment the cubic screen leaves to the septic is deferred to _septic_batch, a row of:
# region, x, x' at its start, x, x' at its end, its length, the phases (ca, sa, ce, se) at
# its start and at its end, whether it ends the step, need_x, need_w, the homogeneous
# part's x'' and x^(3) at its start (a contact; |x''| and 0 in the gap), W' at both ends.
SEPTIC_COLUMNS = 21
SEPTIC_ROWS = 128       # segments deferred before a batch (about 700 steps at 10 N m)
SEPTIC_ROOM = 2 * (MAX_CROSSINGS_PER_STEP + 1)   # the most one step can defer


@njit(cache=True, inline='always')
def _defer_septic(deferred, n, region, ends, phases, ends_step, needs, hom, w_rates):
    """Row n of deferred (see SEPTIC_COLUMNS) from the slow step's values."""
    x, v, x_end, v_end, length = ends
    ca, sa, ce, se, eca, esa, ece, ese = phases
    row = (float(region), x, v, x_end, v_end, length, ca, sa, ce, se, eca, esa, ece, ese,
           1.0 if ends_step else 0.0, 1.0 if needs[0] else 0.0, 1.0 if needs[1] else 0.0,
           hom[0], hom[1], w_rates[0], w_rates[1])
    for j in range(SEPTIC_COLUMNS):
        deferred[n, j] = row[j]
    return n + 1


@njit(cache=True)   # out of line, once per SEPTIC_ROWS segments: its code stays off the loop
def _septic_batch(deferred, n, tables, forcing, nodes_per_length, running):
    """The septic screens of n deferred segments (the cubic could not rule their interior
    extremum out), by the septic Hermite of x (of y = W + region = 2 zeta x' + x) through
    each segment's ends within its remainder (about 5e-6 b over a whole contact step,
    against 1e-2 for the cubic): all their peaks in one vectorised loop, then, segment by
    segment in order, the decision against the running extremes and the search where it
    could beat them by more than EXTREME_TOLERANCE. forcing: zeta, damped, omega, nu, fa,
    te_force, h; tables: the per-region har, hai, her, hei, const, forced8, forced9 and the
    node table. running: the extremes (max_x, min_x, peak) and the work counted so far
    (evaluations, searches, septic screens), returned with this batch's added."""
    har, hai, her, hei, const, forced8, forced9, nodes = tables
    max_x, min_x, peak, evaluations, searches, screened = running
    zeta, damped, omega, nu, fa, te_force, h = forcing
    two_zeta = 2.0 * zeta
    x_ends = np.empty((9, n))     # the septic's inputs, x side and W side
    w_ends = np.empty((9, n))
    slot = np.full((n, 2), -1)
    remainders = np.empty((n, 2))
    n_x = n_w = 0
    for i in range(n):
        region = int(deferred[i, 0])
        x, v, x_end, v_end, length = (deferred[i, 1], deferred[i, 2], deferred[i, 3],
                                      deferred[i, 4], deferred[i, 5])
        ri = region + 1
        kappa = 0.0 if region == 0 else 1.0
        a0, j0, q0 = _equation_derivatives(x, v, deferred[i, 6], deferred[i, 7], deferred[i, 8],
                                           deferred[i, 9], const[ri], fa, te_force, omega, nu,
                                           two_zeta, kappa)
        a1, j1, q1 = _equation_derivatives(x_end, v_end, deferred[i, 10], deferred[i, 11],
                                           deferred[i, 12], deferred[i, 13], const[ri], fa,
                                           te_force, omega, nu, two_zeta, kappa)
        hom2, hom3 = deferred[i, 17], deferred[i, 18]
        if region == 0:
            m8 = two_zeta ** 6 * hom2
            m9 = two_zeta * m8
        else:
            p, q = _pair_on(hom2, hom3, two_zeta, 6)
            m8 = math.sqrt(p * p + q * q)
            p, q = _pair_on(p, q, two_zeta, 1)
            m9 = math.sqrt(p * p + q * q)
        m8 += forced8[ri]
        m9 += forced9[ri]
        remainder = (0.5 * length) ** 8 / 40320.0
        remainders[i, 0] = m8 * remainder
        remainders[i, 1] = (two_zeta * m9 + m8) * remainder
        if deferred[i, 15] != 0.0:    # a minimum of x as the maximum of -x
            f = 1.0 if v > 0.0 else -1.0
            column = (f * x, f * v, f * a0, f * j0, f * x_end, f * v_end, f * a1, f * j1, length)
            for j in range(9):
                x_ends[j, n_x] = column[j]
            slot[i, 0] = n_x
            n_x += 1
        if deferred[i, 16] != 0.0:
            side = 1.0 if region == 1 else -1.0
            column = (side * (two_zeta * v + x), side * (two_zeta * a0 + v),
                      side * (two_zeta * j0 + a0), side * (two_zeta * q0 + j0),
                      side * (two_zeta * v_end + x_end), side * (two_zeta * a1 + v_end),
                      side * (two_zeta * j1 + a1), side * (two_zeta * q1 + j1), length)
            for j in range(9):
                w_ends[j, n_w] = column[j]
            slot[i, 1] = n_w
            n_w += 1
    x_peaks = np.empty(n_x)
    w_peaks = np.empty(n_w)
    _septic_peaks(x_ends, x_peaks, n_x)
    _septic_peaks(w_ends, w_peaks, n_w)
    for i in range(n):
        v = deferred[i, 2]
        need_x = slot[i, 0] >= 0
        need_w = slot[i, 1] >= 0
        if need_x:    # NaN: search
            if v > 0.0:
                top = x_peaks[slot[i, 0]] + remainders[i, 0] + 1e-13
                need_x = not (top <= max_x + EXTREME_TOLERANCE)
            else:
                low = -x_peaks[slot[i, 0]] - remainders[i, 0] - 1e-13
                need_x = not (low >= min_x - EXTREME_TOLERANCE)
        if need_w:
            reach = w_peaks[slot[i, 1]] - 1.0 + remainders[i, 1]
            need_w = not (reach + 1e-13 <= peak + EXTREME_TOLERANCE)
        if not (need_x or need_w):
            continue
        region = int(deferred[i, 0])
        ri = region + 1
        x, x_end, v_end, length = deferred[i, 1], deferred[i, 3], deferred[i, 4], deferred[i, 5]
        ca, sa, ce, se = deferred[i, 6], deferred[i, 7], deferred[i, 8], deferred[i, 9]
        hx0 = har[ri] * sa + hai[ri] * ca + her[ri] * se + hei[ri] * ce
        hv0 = omega * (har[ri] * ca - hai[ri] * sa) + nu * (her[ri] * ce - hei[ri] * se)
        searches += 1
        max_x, min_x, peak, n_evaluated = _segment_extremes(
            need_x, need_w, deferred[i, 19], deferred[i, 20], deferred[i, 14] != 0.0,
            (x, v, x_end, v_end, length), region, h,
            (region != 0, zeta, damped, const[ri], x - hx0, v - hv0, har[ri], hai[ri], her[ri],
             hei[ri], omega, nu, fa, te_force),
            (ca, sa, ce, se, deferred[i, 10], deferred[i, 11], deferred[i, 12], deferred[i, 13]),
            max_x, min_x, peak, nodes, nodes_per_length)
        evaluations += n_evaluated
    return max_x, min_x, peak, evaluations, searches, screened + n


@njit(cache=True, inline='always')
def _settled_steps(samples, strobes, rows, limit, floats, ints, region, with_tangent, const, fixed,
                   every, parabolic, turn):
    """Whole steps on from advance_exact's carried state in a settled contact (certified to
    hold for the rest of the call), at most limit of them, up to the first that could hold
    an extremum of x or W that counts (x' or W' changes sign, and _turn_cannot_count
    cannot rule it out) or a tooth-pair junction;
    their ends recorded as advance_exact records them. Returns the steps taken and the
    carried floats and ints (as passed); W' at the next step's start is in the floats."""
    x, v, tu, tv, log_growth, w_rate, peak, sum_sq, min_x, max_x, ca, sa, ce, se = floats
    k, to_sample, n_samples, to_strobe, n_strobes = ints
    decimation, steps_per_strobe, steps_per_mesh = every
    two_zeta, fa, te_force = fixed[0], fixed[1], fixed[2]
    rotation = (fixed[3], fixed[4], fixed[5], fixed[6])
    cycles_a, cycles_e, h, w_n = fixed[7], fixed[8], fixed[9], fixed[10]
    ri = region + 1
    ran = 0
    while ran < limit:
        k1 = k + 1
        if parabolic and (steps_per_mesh == 0 or k1 % steps_per_mesh == 0):
            break     # a junction may fall in this step: advance_exact takes it
        ca1, sa1, ce1, se1 = _phases_at(k1, ca, sa, ce, se, rotation, cycles_a, cycles_e)
        # the same helpers as advance_exact's fast step: the same numbers, bit for bit
        xe, ve = _whole_step(rows, ri, x, v, ca, sa, ce, se)
        turn_x = not ((v > 0.0 and ve > 0.0) or (v < 0.0 and ve < 0.0))
        w_rate_end = _contact_w_rate(const, xe, ve, sa1, se1, fa, te_force, two_zeta)
        turn_w = w_rate * region > 0.0 > w_rate_end * region
        if (turn_x or turn_w) and not _turn_cannot_count(
                turn_x, turn_w, x, v, xe, ve, w_rate, w_rate_end, region, const, h,
                (ca, sa, ce, se), turn, (max_x, min_x, peak)):
            break
        w_rate = w_rate_end
        if with_tangent:
            tu, tv = (rows[ri, 0, 0] * tu + rows[ri, 0, 1] * tv,
                      rows[ri, 1, 0] * tu + rows[ri, 1, 1] * tv)
        x, v = xe, ve
        k = k1
        ca, sa, ce, se = ca1, sa1, ce1, se1
        ran += 1
        # the step's end, as advance_exact records it
        w = two_zeta * v + (x - region)    # as advance_exact takes it in contact
        peak = max(peak, abs(w))
        sum_sq += w * w
        min_x = min(min_x, x)
        max_x = max(max_x, x)
        to_sample -= 1
        if to_sample == 0:
            to_sample = decimation
            record_sample(samples, n_samples, x, v, w)
            n_samples += 1
        to_strobe -= 1
        if to_strobe == 0:
            to_strobe = steps_per_strobe
            record_strobe(strobes, n_strobes, k * h / w_n, x, v)
            n_strobes += 1
            if with_tangent:
                tu, tv, log_growth = renormalised(tu, tv, log_growth)
    return (ran, (x, v, tu, tv, log_growth, w_rate, peak, sum_sq, min_x, max_x, ca, sa, ce, se),
            (k, to_sample, n_samples, to_strobe, n_strobes))


@njit(cache=True, nogil=True)
def _settled_run(samples, strobes, rows, limit, floats, ints, region, with_tangent, const, fixed,
                 every, parabolic, turn):
    """_settled_steps in a function of its own, so that its few values stay in registers: in
    advance_exact's loop, beside the slow step's many, they are spilled to memory, and a step
    there costs about twice as much. Each case is a loop of its own, with with_tangent and
    parabolic constant in it: without them the tangent and the junction test would hold
    registers a quiet step needs (1.1x to 1.25x at 0 N m, measured side by side)."""
    if with_tangent:
        return _settled_steps(samples, strobes, rows, limit, floats, ints, region, True, const,
                              fixed, every, parabolic, turn)
    if parabolic:
        return _settled_steps(samples, strobes, rows, limit, floats, ints, region, False, const,
                              fixed, every, True, turn)
    return _settled_steps(samples, strobes, rows, limit, floats, ints, region, False, const,
                          fixed, every, False, turn)


@njit(cache=True, nogil=True)
def advance_exact(state, clock, coefficients, te_kind, steps_per_strobe, steps_per_mesh,
                  n_steps, decimation, with_tangent, samples, strobes, float_stats, int_stats):
    """Integrate n_steps exactly from the carried state; outputs as kernel.advance.

    Strobes fall on steps (every steps_per_strobe); tooth-pair junctions of a
    parabolic TE fall on steps when steps_per_mesh > 0, else wherever the mesh
    phase (coefficients[C_MESH_CYCLES] per step) completes a cycle.
    int_stats also counts the kernel's work beyond whole steps: partial evaluations,
    crossings, steps off the fast path, extremum searches and septic screens
    (I_EVALUATIONS, I_CROSSINGS, I_SLOW_STEPS, I_SEARCHES, I_SEPTIC_SCREENS), and the
    steps taken in settled runs (I_SETTLED_STEPS).
    """
    for i in range(N_FLOAT_STATS):
        float_stats[i] = 0.0
    for i in range(int_stats.shape[0]):
        int_stats[i] = 0
    if (n_steps < 0 or decimation < 1 or steps_per_strobe < 1 or steps_per_mesh < 0
            or int_stats.shape[0] < N_EXACT_INT_STATS
            or samples.shape[0] < SAMPLE_ROWS or samples.shape[1] < n_steps // decimation + 1
            or strobes.shape[0] < STROBE_ROWS or strobes.shape[1] < n_steps // steps_per_strobe + 1):
        return STATUS_BAD_ARGUMENT

    h = coefficients[C_STEP]
    omega = coefficients[C_OMEGA]
    nu = coefficients[C_NU]
    fa = coefficients[C_FA]
    fm = coefficients[C_FM]
    zeta = coefficients[C_ZETA]
    two_zeta = 2.0 * zeta
    eps = coefficients[C_EPS]
    w_n = coefficients[C_WN]
    cycles_a = coefficients[C_ULTRASONIC_CYCLES]
    cycles_e = coefficients[C_MESH_CYCLES]
    damped = math.sqrt(max(0.0, 1.0 - zeta * zeta))
    contact_gain = math.sqrt(1.0 + two_zeta * two_zeta)   # |x''| <= it |(x, x')| homogeneous
    sine = te_kind == TE_SINE
    parabolic = te_kind == TE_PARABOLIC
    te_force = eps * nu * nu if sine else 0.0
    curvature = 16.0 * eps * (nu / TWO_PI) ** 2 if parabolic else 0.0
    junction_jump = -16.0 * eps * nu / TWO_PI

    # Per region (index region + 1): particular coefficients, constants, bounds, full step.
    har = np.zeros(3)
    hai = np.zeros(3)
    her = np.zeros(3)
    hei = np.zeros(3)
    const = np.zeros(3)
    forced = np.zeros(3)       # sum of w^2 |H|: bound on the particular part's |x''|
    forced3 = np.zeros(3)      # and of w^3 |H|, w^4 |H|, w^5 |H|: on its higher derivatives
    forced4 = np.zeros(3)
    forced5 = np.zeros(3)
    forced7 = np.zeros(3)      # and w^7 |H|: the Taylor polynomial's remainder at a root
    forced8 = np.zeros(3)      # and w^8 |H|, w^9 |H|: the septic screen's remainder
    forced9 = np.zeros(3)
    full = np.zeros((3, 6))
    settled = np.full(3, -1.0)   # a contact's margin off its boundary, for the homogeneous part
    for ri in range(3):
        kappa = 0.0 if ri == 1 else 1.0
        re, im = kappa - omega * omega, two_zeta * omega
        den = re * re + im * im
        if den > 0.0:
            har[ri], hai[ri] = fa * re / den, -fa * im / den
        if sine:
            re, im = kappa - nu * nu, two_zeta * nu
            den = re * re + im * im
            if den > 0.0:
                her[ri], hei[ri] = te_force * re / den, -te_force * im / den
        const[ri] = fm + curvature + (ri - 1.0)
        # the harmonics' amplitudes times w^n: bounds on the particular part's n-th derivative
        amp_a, amp_e = math.hypot(har[ri], hai[ri]), math.hypot(her[ri], hei[ri])
        forced[ri] = omega * omega * amp_a + nu * nu * amp_e
        forced3[ri] = omega ** 3 * amp_a + nu ** 3 * amp_e
        forced4[ri] = omega ** 4 * amp_a + nu ** 4 * amp_e
        forced5[ri] = omega ** 5 * amp_a + nu ** 5 * amp_e
        forced7[ri] = omega ** 7 * amp_a + nu ** 7 * amp_e
        forced8[ri] = omega ** 8 * amp_a + nu ** 8 * amp_e
        forced9[ri] = omega ** 9 * amp_a + nu ** 9 * amp_e
        if ri != 1:
            settled[ri] = (ri - 1.0) * const[ri] - 1.0 - amp_a - amp_e - SETTLED_SLACK
        t = _transition(ri != 1, h, zeta, damped)
        for j in range(6):
            full[ri, j] = t[j]
    rot_ca, rot_sa = math.cos(omega * h), math.sin(omega * h)
    rot_ce, rot_se = math.cos(nu * h), math.sin(nu * h)
    nodes = _node_table(h, zeta, damped, omega, nu)   # transitions and rotations over a step
    nodes_per_length = (nodes.shape[0] - 1) / h
    rows = _whole_step_rows(full, har, hai, her, hei, const, omega, nu, rot_ca, rot_sa, rot_ce,
                            rot_se)
    curve_per_bound = 0.125 * h * h       # the dip m h^2 / 8 a bound |x''| <= m allows
    inverse_curve = 1.0 / curve_per_bound
    gain_squared = contact_gain * contact_gain

    # subdivision stack: interval offsets and end states
    st_a = np.empty(STACK)
    st_b = np.empty(STACK)
    st_xa = np.empty(STACK)
    st_va = np.empty(STACK)
    st_xb = np.empty(STACK)
    st_vb = np.empty(STACK)
    st_d = np.empty(STACK, dtype=np.int64)
    deferred = np.empty((SEPTIC_ROWS, SEPTIC_COLUMNS))   # segments for _septic_batch
    n_deferred = 0
    forcing = (zeta, damped, omega, nu, fa, te_force, h)
    septic_tables = (har, hai, her, hei, const, forced8, forced9, nodes)

    x = state[S_U]
    v = state[S_V]
    tu = state[S_TANGENT_U]
    tv = state[S_TANGENT_V]
    log_growth = state[S_LOG_GROWTH]
    k = clock[K_STEP]
    region = clock[K_REGION]

    k_sync = k - k % RESYNC_EXACT_STEPS
    ca, sa = cos_sin_at(k_sync, cycles_a)
    ce, se = cos_sin_at(k_sync, cycles_e)
    rotation = (rot_ca, rot_sa, rot_ce, rot_se)
    for j in range(k_sync + 1, k + 1):
        ca, sa, ce, se = _phases_at(j, ca, sa, ce, se, rotation, cycles_a, cycles_e)
    to_sample = decimation - k % decimation
    to_strobe = steps_per_strobe - k % steps_per_strobe

    peak = 0.0
    sum_sq = 0.0
    min_x = math.inf
    max_x = -math.inf
    drive = 0
    back = 0
    n_samples = 0
    n_strobes = 0
    evaluations = 0
    located = 0
    slow_steps = 0
    searches = 0
    screened = 0
    settled_steps = 0
    status = STATUS_OK
    done = 0
    settled_in = NO_REGION     # the contact certified to hold for the rest of the call
    rate_known = False         # w_rate holds W' at the step start
    w_rate = w_rate_end = 0.0

    while done < n_steps:
        if not (abs(x) < 1e150 and abs(v) < 1e150):
            status = STATUS_NONFINITE
            break
        if n_deferred > SEPTIC_ROWS - SEPTIC_ROOM:
            max_x, min_x, peak, evaluations, searches, screened = _septic_batch(
                deferred, n_deferred, septic_tables, forcing, nodes_per_length,
                (max_x, min_x, peak, evaluations, searches, screened))
            n_deferred = 0
        k1 = k + 1
        ca1, sa1, ce1, se1 = _phases_at(k1, ca, sa, ce, se, rotation, cycles_a, cycles_e)
        # a parabolic TE's junction: at the step end, or inside the step (a split)
        split = h
        jump_at_end = False
        if parabolic:
            if steps_per_mesh > 0:
                jump_at_end = k1 % steps_per_mesh == 0
            else:
                n0, f0 = cycle_phase(k, cycles_e)
                n1, _ = cycle_phase(k1, cycles_e)
                if n1 > n0:
                    split = (1.0 - f0) / cycles_e * h
                    if split >= h:
                        split, jump_at_end = h, True
                    elif split <= 0.0:
                        split = 0.0

        # The common step first: whole, certified to stay in its region (a settled contact,
        # or both ends off the boundary by more than the dip a bound on |x''| allows;
        # squared, no sqrt), and with no extremum of x or W inside that could count (x' and
        # W' keep their signs). A slow step maps a whole step by the same arithmetic, so
        # where the choice falls (it may depend on the certificate carried) changes nothing.
        fast = False
        if split >= h:
            ri = region + 1
            xe, ve = _whole_step(rows, ri, x, v, ca, sa, ce, se)
            if (v > 0.0 and ve > 0.0) or (v < 0.0 and ve < 0.0):
                if region != 0:
                    stays = settled_in == region
                    if not stays:
                        hv0 = omega * (har[ri] * ca - hai[ri] * sa) + nu * (her[ri] * ce - hei[ri] * se)
                        hx0 = har[ri] * sa + hai[ri] * ca + her[ri] * se + hei[ri] * ce
                        dx = x - hx0 - const[ri]
                        dv = v - hv0
                        norm = dx * dx + dv * dv
                        # the homogeneous part's (x, x') norm only decays: within the margin,
                        # the contact holds for the rest of the call
                        if settled[ri] > 0.0 and settled[ri] * settled[ri] > norm:
                            settled_in = region
                            stays = True
                        else:
                            q = (min(region * x, region * xe) - 1.0) * inverse_curve - forced[ri]
                            stays = q > 0.0 and q * q > gain_squared * norm
                    if stays:
                        if not rate_known:
                            w_rate = _contact_w_rate(const[ri], x, v, sa, se, fa, te_force, two_zeta)
                        w_rate_end = _contact_w_rate(const[ri], xe, ve, sa1, se1, fa, te_force,
                                                     two_zeta)
                        fast = not (w_rate * region > 0.0 > w_rate_end * region)
                else:
                    hv0 = omega * (har[ri] * ca - hai[ri] * sa) + nu * (her[ri] * ce - hei[ri] * se)
                    m = abs(const[ri] - two_zeta * (v - hv0)) + forced[ri]
                    fast = 1.0 - max(abs(x), abs(xe)) > m * curve_per_bound
        rate_known = fast and region != 0   # W' at the step end is the next one's start
        if fast:
            w_rate = w_rate_end
            if with_tangent:
                tu, tv = (rows[ri, 0, 0] * tu + rows[ri, 0, 1] * tv,
                          rows[ri, 1, 0] * tu + rows[ri, 1, 1] * tv)
            x, v = xe, ve
        else:
            slow_steps += 1
            # pieces of the step: [0, split] and, after a junction inside, [split, h]
            piece_start = 0.0
            pca, psa, pce, pse = ca, sa, ce, se
            crossings = 0
            for piece in range(2):
                piece_end = split if piece == 0 else h
                if piece == 1:
                    if split >= h:
                        break
                    v += junction_jump
                    settled_in = NO_REGION
                    pca, psa, pce, pse = _phases_on(split, ca, sa, ce, se, omega, nu, nodes,
                                                    nodes_per_length)
                    piece_start = split
                whole = piece_start == 0.0 and piece_end == h
                while True:   # segments of the piece, one per region
                    ri = region + 1
                    contact = region != 0
                    length = piece_end - piece_start
                    hx0 = har[ri] * psa + hai[ri] * pca + her[ri] * pse + hei[ri] * pce
                    hv0 = (omega * (har[ri] * pca - hai[ri] * psa)
                           + nu * (her[ri] * pce - hei[ri] * pse))
                    sdx = x - hx0        # the state less the harmonics' particular solution
                    sdv = v - hv0
                    if whole:   # as the fast path maps it
                        p11, p12 = rows[ri, 0, 0], rows[ri, 0, 1]
                        p21, p22 = rows[ri, 1, 0], rows[ri, 1, 1]
                        xe, ve = _whole_step(rows, ri, x, v, ca, sa, ce, se)
                    elif length > 0.0:
                        p11, p12, p21, p22, kx, kv = _transition_at(contact, length, zeta, damped,
                                                                    nodes, nodes_per_length)
                        if piece_end == h:
                            eca, esa, ece, ese = ca1, sa1, ce1, se1
                        else:
                            eca, esa, ece, ese = _phases_on(length, pca, psa, pce, pse, omega, nu,
                                                            nodes, nodes_per_length)
                        dx = x - hx0
                        dv = v - hv0
                        xe = (p11 * dx + p12 * dv + har[ri] * esa + hai[ri] * eca + her[ri] * ese
                              + hei[ri] * ece + const[ri] * kx)
                        ve = (p21 * dx + p22 * dv + omega * (har[ri] * eca - hai[ri] * esa)
                              + nu * (her[ri] * ece - hei[ri] * ese) + const[ri] * kv)
                        evaluations += 1
                    else:
                        xe, ve, p11, p12, p21, p22 = x, v, 1.0, 0.0, 0.0, 1.0
                    kappa = 1.0 if contact else 0.0
                    # bound on |x''| over the segment
                    if contact:
                        dx = x - hx0 - const[ri]
                        dv = v - hv0
                        m = contact_gain * math.sqrt(dx * dx + dv * dv)
                    else:
                        m = abs(const[ri] - two_zeta * (v - hv0))
                    m += forced[ri]
                    # and on |x^(3)|: in contact (x'', x^(3)) of the homogeneous part is itself a
                    # solution, whose norm only decays; in the gap x'' decays as exp(-2 zeta t)
                    hom2 = hom3 = 0.0   # x'' and x^(3) of the homogeneous part at the start
                    if contact:
                        hom2 = -dx - two_zeta * dv
                        hom3 = -dv - two_zeta * hom2
                        m3 = math.sqrt(hom2 * hom2 + hom3 * hom3) + forced3[ri]
                    else:
                        m3 = two_zeta * (m - forced[ri]) + forced3[ri]
                    # certify [0, length] left to right; find the first crossing
                    root = -1.0
                    r_seen = 0.0     # where Halley last evaluated: x, x' and phases there
                    m7 = -1.0        # bound on |x^(7)| over the segment, once needed
                    polished = False   # the root from the Taylor polynomial: x', phases there
                    pv = pca_ = psa_ = pce_ = pse_ = 0.0
                    xr = vr = qca = qsa = qce = qse = 0.0
                    boundary = 0.0
                    # the common case first: the whole segment certified at once
                    quick, quick_side = _region_verdict(region, x, xe, v, ve, m, m3, length,
                                                        False)
                    if quick != 0 and crossings < MAX_CROSSINGS_PER_STEP and length > 0.0:
                        splits = 0
                        top = 0
                        st_a[0], st_b[0], st_xa[0], st_va[0] = 0.0, length, x, v
                        st_xb[0], st_vb[0], st_d[0] = xe, ve, 0
                        whole_segment = True
                        while top >= 0:
                            a, bb = st_a[top], st_b[top]
                            xa, va, xb, vb, depth = st_xa[top], st_va[top], st_xb[top], st_vb[top], st_d[top]
                            top -= 1
                            span = bb - a
                            if whole_segment:   # its verdict is the quick one
                                verdict, side = quick, quick_side
                                whole_segment = False
                            else:
                                deep = depth >= MAX_DEPTH or splits >= MAX_SPLITS
                                verdict, side = _region_verdict(region, xa, xb, va, vb, m, m3,
                                                                span, deep)
                            if verdict == 0:
                                continue
                            if verdict == 1:
                                # Halley on the closed form, safeguarded by bisection
                                boundary = side
                                sign = 1.0 if (region == 1 or (region == 0 and side < 0.0)) else -1.0
                                lo, hi = a, bb
                                ga = sign * (xa - boundary)
                                gb = sign * (xb - boundary)
                                # first guess: the root of the cubic Hermite through the ends
                                r = a + span * _hermite_root(ga, gb, sign * va * span, sign * vb * span)
                                for _it in range(60):
                                    r_seen = r
                                    xr, vr, qca, qsa, qce, qse = _state_at(
                                        r, contact, zeta, damped, sdx, sdv, const[ri], har[ri], hai[ri],
                                        her[ri], hei[ri], omega, nu, pca, psa, pce, pse, nodes,
                                        nodes_per_length)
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
                                        bend = sign * (const[ri] + fa * qsa + te_force * qse
                                                       - two_zeta * vr - kappa * xr)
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
                                        # near enough, the root to round-off from the Taylor
                                        # polynomial at r, without a further evaluation
                                        if m7 < 0.0:
                                            if contact:
                                                dx, dv = _pair_on(hom2, hom3, two_zeta, 5)
                                                m7 = math.sqrt(dx * dx + dv * dv) + forced7[ri]
                                            else:
                                                m7 = two_zeta ** 5 * (m - forced[ri]) + forced7[ri]
                                        polished, polished_root, pv, pca_, psa_, pce_, pse_ = (
                                            _taylor_root(r, rn - r, xr, vr, (qca, qsa, qce, qse),
                                                         boundary, lo, hi, m7,
                                                         (const[ri], fa, te_force, omega, nu,
                                                          two_zeta, kappa)))
                                        if polished:
                                            r = polished_root
                                            break
                                    # cubic convergence: a step below HALLEY_ACCEPT h leaves
                                    # an error of order its cube after it
                                    if abs(rn - r) <= HALLEY_ACCEPT * h or hi - lo <= 4e-16 * h:
                                        r = rn
                                        break
                                    r = rn
                                root = r
                                break
                            mid = 0.5 * (a + bb)
                            splits += 1
                            xm, vm, _, _, _, _ = _state_at(
                                mid, contact, zeta, damped, sdx, sdv, const[ri], har[ri], hai[ri],
                                her[ri], hei[ri], omega, nu, pca, psa, pce, pse, nodes,
                                nodes_per_length)
                            evaluations += 1
                            top += 1
                            st_a[top], st_b[top], st_xa[top], st_va[top] = mid, bb, xm, vm
                            st_xb[top], st_vb[top], st_d[top] = xb, vb, depth + 1
                            top += 1
                            st_a[top], st_b[top], st_xa[top], st_va[top] = a, mid, xa, va
                            st_xb[top], st_vb[top], st_d[top] = xm, vm, depth + 1
                    rca = rsa = rce = rse = 0.0
                    if root < 0.0:
                        t_end, x_end, v_end = length, xe, ve
                    else:
                        shift = root - r_seen
                        if polished:
                            vr, rca, rsa, rce, rse = pv, pca_, psa_, pce_, pse_
                        elif abs(shift) <= HALLEY_ACCEPT * h:
                            # Halley's last step is below HALLEY_ACCEPT h: x' and the phases at
                            # the root follow from the last evaluation to O(shift^3), round-off
                            acc = (const[ri] + fa * qsa + te_force * qse - two_zeta * vr
                                   - kappa * xr)
                            jerk = (fa * omega * qca + te_force * nu * qce - two_zeta * acc
                                    - kappa * vr)
                            vr += shift * (acc + 0.5 * jerk * shift)
                            ta, tb = omega * shift, nu * shift
                            rca, rsa = (qca * (1.0 - 0.5 * ta * ta) - qsa * ta,
                                        qsa * (1.0 - 0.5 * ta * ta) + qca * ta)
                            rce, rse = (qce * (1.0 - 0.5 * tb * tb) - qse * tb,
                                        qse * (1.0 - 0.5 * tb * tb) + qce * tb)
                        else:
                            _, vr, rca, rsa, rce, rse = _state_at(
                                root, contact, zeta, damped, sdx, sdv, const[ri], har[ri],
                                hai[ri], her[ri], hei[ri], omega, nu, pca, psa, pce, pse, nodes,
                                nodes_per_length)
                        t_end, x_end, v_end = root, boundary, vr
                    # Exact extremes of x and |W| inside the segment, at the roots of x' and of
                    # W' = 2 zeta x'' + x' (in contact), where the screens below say they could
                    # beat the running ones. The signs first: most segments turn neither.
                    at_step_end = root < 0.0 and piece_end == h
                    ends_known = at_step_end or root >= 0.0     # the end's phases
                    if at_step_end:
                        eca, esa, ece, ese = ca1, sa1, ce1, se1
                    else:
                        eca, esa, ece, ese = rca, rsa, rce, rse
                    turn_x = (v > 0.0 > v_end) or (v < 0.0 < v_end)
                    turn_w = False
                    w0 = w1 = 0.0
                    if contact:
                        w0 = _contact_w_rate(const[ri], x, v, psa, pse, fa, te_force, two_zeta)
                        if ends_known:
                            w1 = _contact_w_rate(const[ri], x_end, v_end, esa, ese, fa, te_force,
                                                 two_zeta)
                            # a maximum of W on the drive flank, a minimum on the back flank
                            turn_w = w0 * region > 0.0 > w1 * region
                        else:
                            turn_w = w0 * region > 0.0
                    if t_end > 0.0 and (turn_x or turn_w):
                        # the bound |x''| <= m first
                        slack = 0.125 * m * t_end * t_end
                        top_x = max(x, x_end) + slack
                        low_x = min(x, x_end) - slack
                        speed = max(abs(v), abs(v_end)) + 0.5 * m * t_end
                        top_w = 0.0
                        if region == 1:
                            top_w = top_x - 1.0 + two_zeta * speed
                        elif region == -1:
                            top_w = -1.0 - low_x + two_zeta * speed
                        need_x = ((top_x > max_x + EXTREME_TOLERANCE and v > 0.0 > v_end)
                                  or (low_x < min_x - EXTREME_TOLERANCE and v < 0.0 < v_end))
                        need_w = turn_w and top_w > peak + EXTREME_TOLERANCE
                        # tighter: the cubic Hermite through the ends, within its remainder
                        # (bounds on the 4th and 5th derivatives: in contact each derivative
                        # pair of the homogeneous part is itself a solution, whose norm only
                        # decays)
                        m4 = m5 = 0.0
                        if need_x or need_w:
                            if contact:
                                m4, m5 = _contact_bounds45(hom2, hom3, two_zeta)
                            else:
                                m4 = two_zeta * two_zeta * (m - forced[ri])
                                m5 = two_zeta * m4
                            m4 += forced4[ri]
                            m5 += forced5[ri]
                        remainder = t_end ** 4 / 384.0
                        if need_x:
                            xh = _hermite_extreme(x, v, x_end, v_end, t_end)
                            rest = m4 * remainder + 1e-13
                            if v > 0.0:
                                need_x = not (xh + rest <= max_x + EXTREME_TOLERANCE)    # NaN: search
                            else:
                                need_x = not (xh - rest >= min_x - EXTREME_TOLERANCE)
                        if need_w and ends_known:
                            # y = W + region = 2 zeta x' + x, its 4th derivative bounded by
                            # 2 zeta m5 + m4
                            yh = _hermite_extreme(two_zeta * v + x, w0, two_zeta * v_end + x_end,
                                                  w1, t_end)
                            reach = abs(yh - region) + (two_zeta * m5 + m4) * remainder
                            need_w = not (reach + 1e-13 <= peak + EXTREME_TOLERANCE)
                        if (need_x or need_w) and ends_known:
                            # the septic screen, and the search it may leave, in a batch
                            n_deferred = _defer_septic(
                                deferred, n_deferred, region, (x, v, x_end, v_end, t_end),
                                (pca, psa, pce, pse, eca, esa, ece, ese), at_step_end,
                                (need_x, need_w),
                                (hom2, hom3) if contact else (m - forced[ri], 0.0), (w0, w1))
                            need_x = need_w = False
                        if need_x or need_w:
                            searches += 1
                            max_x, min_x, peak, n_evaluated = _segment_extremes(
                                need_x, need_w, w0, w1, at_step_end, (x, v, x_end, v_end, t_end),
                                region, h, (contact, zeta, damped, const[ri], x - hx0, v - hv0,
                                            har[ri], hai[ri], her[ri], hei[ri], omega, nu, fa,
                                            te_force),
                                (pca, psa, pce, pse, ca1, sa1, ce1, se1), max_x, min_x, peak,
                                nodes, nodes_per_length)
                            evaluations += n_evaluated
                    if root < 0.0:
                        if with_tangent:
                            tu, tv = p11 * tu + p12 * tv, p21 * tu + p22 * tv
                        x, v = xe, ve
                        break
                    # the crossing: state on the boundary, phases moved on, new region
                    located += 1
                    crossings += 1
                    if with_tangent:
                        p11, p12, p21, p22, _, _ = _transition_at(contact, root, zeta, damped,
                                                                  nodes, nodes_per_length)
                        tu, tv = p11 * tu + p12 * tv, p21 * tu + p22 * tv
                    x, v = boundary, vr
                    pca, psa, pce, pse = rca, rsa, rce, rse
                    piece_start += root
                    whole = False
                    region, drive, back = crossed(region, boundary, drive, back)
            if crossings > 0:
                settled_in = NO_REGION
            # round-off at a tangency may leave x just outside: the region follows x
            if region == 0 and x > 1.0:
                region = 1
                drive += 1
            elif region == 0 and x < -1.0:
                region = -1
                back += 1
            elif region == 1 and x < 1.0 or region == -1 and x > -1.0:
                region = 0
        if not (abs(x) < 1e150 and abs(v) < 1e150):
            status = STATUS_NONFINITE
            break
        k = k1
        done += 1
        ca, sa, ce, se = ca1, sa1, ce1, se1

        w = two_zeta * v + (0.0 if region == 0 else x - region)
        peak = max(peak, abs(w))
        sum_sq += w * w
        min_x = min(min_x, x)
        max_x = max(max_x, x)

        to_sample -= 1
        if to_sample == 0:
            to_sample = decimation
            record_sample(samples, n_samples, x, v, w)
            n_samples += 1
        to_strobe -= 1
        if to_strobe == 0:
            to_strobe = steps_per_strobe
            record_strobe(strobes, n_strobes, k * h / w_n, x, v)
            n_strobes += 1
            if with_tangent:
                tu, tv, log_growth = renormalised(tu, tv, log_growth)
        if jump_at_end:
            v += junction_jump
            settled_in = NO_REGION
            rate_known = False
        if fast and settled_in == region and done < n_steps:
            if n_deferred > 0:   # the run's screens need the extremes the batch may raise
                max_x, min_x, peak, evaluations, searches, screened = _septic_batch(
                    deferred, n_deferred, septic_tables, forcing, nodes_per_length,
                    (max_x, min_x, peak, evaluations, searches, screened))
                n_deferred = 0
            # a settled contact: the rest of the run in a function of its own (_settled_run)
            ran, floats, ints = _settled_run(
                samples, strobes, rows, n_steps - done,
                (x, v, tu, tv, log_growth, w_rate, peak, sum_sq, min_x, max_x, ca, sa, ce, se),
                (k, to_sample, n_samples, to_strobe, n_strobes), region, with_tangent,
                const[ri], (two_zeta, fa, te_force, rot_ca, rot_sa, rot_ce, rot_se, cycles_a,
                            cycles_e, h, w_n), (decimation, steps_per_strobe, steps_per_mesh),
                parabolic, (har[ri], hai[ri], her[ri], hei[ri], omega, nu, two_zeta, forced4[ri],
                            forced5[ri]))
            x, v, tu, tv, log_growth, w_rate, peak, sum_sq, min_x, max_x, ca, sa, ce, se = floats
            k, to_sample, n_samples, to_strobe, n_strobes = ints
            done += ran
            settled_steps += ran

    if n_deferred > 0:
        max_x, min_x, peak, evaluations, searches, screened = _septic_batch(
            deferred, n_deferred, septic_tables, forcing, nodes_per_length,
            (max_x, min_x, peak, evaluations, searches, screened))
    write_back(state, clock, float_stats, int_stats, x, v, tu, tv, log_growth, k, region,
               (peak, sum_sq, min_x, max_x), (drive, back, n_samples, n_strobes, done))
    int_stats[I_EVALUATIONS] = evaluations
    int_stats[I_CROSSINGS] = located
    int_stats[I_SLOW_STEPS] = slow_steps
    int_stats[I_SEARCHES] = searches
    int_stats[I_SETTLED_STEPS] = settled_steps
    int_stats[I_SEPTIC_SCREENS] = screened
    return status
