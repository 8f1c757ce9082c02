"""The motion in closed form within one region: per-region constants, transitions, the
forcing phases, and x, x' (and derivatives) at any offset into a segment.

In a region the equation in x is linear with constant coefficients,

    x'' + 2 zeta x' + kappa x = C + Fa sin(Omega tau) + te_force sin(nu tau),

so x = (particular solution of the harmonics) + C K(t) + P(t) (the start state less the
particular solution there), P the homogeneous transition, K the response to a unit
constant force from rest (Coddington and Levinson, Theory of Ordinary Differential
Equations, ch. 3). A whole step is one precomputed row per output; a partial length
needs no exp, sin or cos: transitions and rotations are tabled at nodes spaced over a
step (node_table), and the rest, within half a spacing, comes from short series.
"""

from __future__ import annotations

from collections import namedtuple
import math

from numba import njit
import numpy as np

from lapping_sim.core.kernel_interface import Tangent, cos_sin_at

NODE_RHO = 0.05               # the most any motion turns (rad) over half a node spacing
SETTLED_SLACK = 1e-9          # round-off allowance of the settled-contact certificate
# Phases are computed exactly (Dekker's product and two sincos) every RESYNC_EXACT_STEPS
# steps and rotated in between; the rotations drift by about 5e-15 over 128, far inside
# the kernel's 1e-12, and a sincos every 32 steps took 7 % of a quiet step.
RESYNC_EXACT_STEPS = 128

# Columns of the region table, one row per region (index region + 1: back contact, gap,
# drive contact).
R_A_SIN = 0       # the particular solution x_p = a_sin sin(Omega tau) + a_cos cos(Omega tau)
R_A_COS = 1       #   + e_sin sin(nu tau) + e_cos cos(nu tau): its four coefficients
R_E_SIN = 2
R_E_COS = 3
R_CONSTANT = 4    # C: Fm, the parabolic TE's constant -eps'', and -1 / 0 / +1 in contact
R_FORCED2 = 5     # sum over the harmonics of w^n |H|: bounds on x_p's n-th derivative
R_FORCED3 = 6
R_FORCED4 = 7
R_FORCED5 = 8
R_FORCED7 = 9
R_FORCED8 = 10
R_FORCED9 = 11
R_SETTLED = 12    # a contact's margin off its boundary that x_p and C leave (< 0: none)
N_REGION_COLUMNS = 13

# The gap's transition for 2 zeta L < 0.25 from series in q = 2 zeta L, to q^17: their
# terms 1/(n+1)! and 2/(n+2)!, tabled (a global tuple is a constant to numba)
GAP_SERIES_TERMS = 18
_GAP_SERIES1 = tuple(1.0 / math.factorial(n + 1) for n in range(GAP_SERIES_TERMS))
_GAP_SERIES2 = tuple(2.0 / math.factorial(n + 2) for n in range(GAP_SERIES_TERMS))

# The closed form's constants over a call: zeta, sqrt(1 - zeta^2), 2 zeta, Omega, nu, Fa,
# the sine TE's force eps nu^2 (0 for other shapes), and the node table's nodes per unit
# time (see node_table).
Forcing = namedtuple('Forcing', ('zeta', 'damped', 'two_zeta', 'omega', 'nu', 'fa', 'te_force',
                                 'nodes_per_length'))
# The closed form anchored at a segment's start: whether in contact, the state less the
# particular solution there (dx, dv), the region's constant and particular coefficients,
# and the phases (cos, sin of Omega tau, of nu tau) there.
Segment = namedtuple('Segment', ('contact', 'dx', 'dv', 'constant', 'a_sin', 'a_cos', 'e_sin',
                                 'e_cos', 'phases'))


@njit(cache=True, inline='always')
def transition(contact, length, zeta, damped):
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
        # (-q)^n/(n+2)! by their series, Horner in -q: no cancellation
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
def small_turn(y):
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
def transition_at(contact, t, forcing, nodes):
    """transition over t (at most a step) without exp, sin or cos: the nearest node's
    tabled transition composed with the rest's, from short series (P(t) = P(r) P_j,
    K(t) = P(r) K_j + K(r))."""
    zeta = forcing.zeta
    j = min(nodes.shape[0] - 1, int(t * forcing.nodes_per_length + 0.5))
    r = t - nodes[j, 0]
    if contact:
        s1, _ = _decay_series(zeta * r)
        e = 1.0 - zeta * r * s1
        cs, sinc = small_turn(forcing.damped * r)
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
def rotated(ca, sa, rc, rs):
    """(cos, sin) of an angle whose (cos, sin) is (ca, sa) turned by one whose are (rc, rs)."""
    return ca * rc - sa * rs, sa * rc + ca * rs


@njit(cache=True, inline='always')
def phases_on(t, phases, forcing, nodes):
    """Both phases moved on by t (at most a step): the nearest node's tabled rotation,
    then a small turn for the rest; no sin or cos called."""
    ca, sa, ce, se = phases
    omega, nu = forcing.omega, forcing.nu
    j = min(nodes.shape[0] - 1, int(t * forcing.nodes_per_length + 0.5))
    r = t - nodes[j, 0]
    ca, sa = rotated(ca, sa, nodes[j, 13], nodes[j, 14])
    rc, rs = small_turn(omega * r)
    rs *= omega * r
    ca, sa = rotated(ca, sa, rc, rs)
    ce, se = rotated(ce, se, nodes[j, 15], nodes[j, 16])
    rc, rs = small_turn(nu * r)
    rs *= nu * r
    ce, se = rotated(ce, se, rc, rs)
    return ca, sa, ce, se


@njit(cache=True, inline='always')
def phases_at(k, phases, rotation, cycles):
    """The phases' cos and sin at step k from those at k - 1: exact every
    RESYNC_EXACT_STEPS, else rotated by one step (rotation: (cos, sin) of the ultrasonic
    phase and of the mesh phase over a step; cycles: of each per step). One place for
    this arithmetic, so that every caller rounds alike."""
    if k % RESYNC_EXACT_STEPS == 0:
        ca, sa = cos_sin_at(k, cycles[0])
        ce, se = cos_sin_at(k, cycles[1])
        return ca, sa, ce, se
    ca, sa, ce, se = phases
    rot_ca, rot_sa, rot_ce, rot_se = rotation
    return (ca * rot_ca - sa * rot_sa, sa * rot_ca + ca * rot_sa,
            ce * rot_ce - se * rot_se, se * rot_ce + ce * rot_se)


@njit(cache=True, inline='always')
def phases_from_index(k, rotation, cycles):
    """The phases at step k from the index alone: exact at the last multiple of
    RESYNC_EXACT_STEPS, then rotated step by step as phases_at does."""
    k_sync = k - k % RESYNC_EXACT_STEPS
    ca, sa = cos_sin_at(k_sync, cycles[0])
    ce, se = cos_sin_at(k_sync, cycles[1])
    phases = (ca, sa, ce, se)
    for j in range(k_sync + 1, k + 1):
        phases = phases_at(j, phases, rotation, cycles)
    return phases


@njit(cache=True)
def node_table(h, zeta, damped, omega, nu):
    """Per node j h / n_nodes of a step: its offset, the gap's and the contact's
    transitions (columns 1-6, 7-12) and both rotations (13-16); n_nodes + 1 nodes, so that
    an offset lies within half a spacing of one, over which the fastest motion turns by
    NODE_RHO at most."""
    n_nodes = max(1, int(math.ceil((max(1.0, omega, nu) + 2.0 * zeta) * h / (2.0 * NODE_RHO))))
    nodes = np.empty((n_nodes + 1, 17))
    for j in range(n_nodes + 1):
        t = h * j / n_nodes
        nodes[j, 0] = t
        gap = transition(False, t, zeta, damped)
        contact = transition(True, t, zeta, damped)
        for i in range(6):
            nodes[j, 1 + i] = gap[i]
            nodes[j, 7 + i] = contact[i]
        nodes[j, 13], nodes[j, 14] = math.cos(omega * t), math.sin(omega * t)
        nodes[j, 15], nodes[j, 16] = math.cos(nu * t), math.sin(nu * t)
    return nodes


@njit(cache=True)
def region_table(forcing, mean_force, curvature, sine):
    """The per-region constants (R_* columns): particular coefficients of each harmonic
    (its complex amplitude F / (kappa - w^2 + 2 i zeta w)), the constant force, the
    bounds w^n |H| on the particular part's derivatives, and a contact's settled margin."""
    table = np.zeros((3, N_REGION_COLUMNS))
    omega, nu, two_zeta = forcing.omega, forcing.nu, forcing.two_zeta
    for ri in range(3):
        kappa = 0.0 if ri == 1 else 1.0
        re, im = kappa - omega * omega, two_zeta * omega
        den = re * re + im * im
        if den > 0.0:
            table[ri, R_A_SIN], table[ri, R_A_COS] = forcing.fa * re / den, -forcing.fa * im / den
        if sine:
            re, im = kappa - nu * nu, two_zeta * nu
            den = re * re + im * im
            if den > 0.0:
                table[ri, R_E_SIN] = forcing.te_force * re / den
                table[ri, R_E_COS] = -forcing.te_force * im / den
        table[ri, R_CONSTANT] = mean_force + curvature + (ri - 1.0)
        amp_a = math.hypot(table[ri, R_A_SIN], table[ri, R_A_COS])
        amp_e = math.hypot(table[ri, R_E_SIN], table[ri, R_E_COS])
        table[ri, R_FORCED2] = omega * omega * amp_a + nu * nu * amp_e
        table[ri, R_FORCED3] = omega ** 3 * amp_a + nu ** 3 * amp_e
        table[ri, R_FORCED4] = omega ** 4 * amp_a + nu ** 4 * amp_e
        table[ri, R_FORCED5] = omega ** 5 * amp_a + nu ** 5 * amp_e
        table[ri, R_FORCED7] = omega ** 7 * amp_a + nu ** 7 * amp_e
        table[ri, R_FORCED8] = omega ** 8 * amp_a + nu ** 8 * amp_e
        table[ri, R_FORCED9] = omega ** 9 * amp_a + nu ** 9 * amp_e
        table[ri, R_SETTLED] = -1.0
        if ri != 1:
            table[ri, R_SETTLED] = ((ri - 1.0) * table[ri, R_CONSTANT] - 1.0 - amp_a - amp_e
                                    - SETTLED_SLACK)
    return table


@njit(cache=True, inline='always')
def particular(table, ri, phases, forcing):
    """x_p and x_p' of region ri + 1's harmonics at the given phases."""
    ca, sa, ce, se = phases
    a_sin, a_cos = table[ri, R_A_SIN], table[ri, R_A_COS]
    e_sin, e_cos = table[ri, R_E_SIN], table[ri, R_E_COS]
    return (a_sin * sa + a_cos * ca + e_sin * se + e_cos * ce,
            forcing.omega * (a_sin * ca - a_cos * sa) + forcing.nu * (e_sin * ce - e_cos * se))


@njit(cache=True, inline='always')
def segment_from(region, x, v, phases, table, forcing):
    """The closed form in region anchored at (x, x') with the phases there."""
    ri = region + 1
    xp, vp = particular(table, ri, phases, forcing)
    return Segment(region != 0, x - xp, v - vp, table[ri, R_CONSTANT], table[ri, R_A_SIN],
                   table[ri, R_A_COS], table[ri, R_E_SIN], table[ri, R_E_COS], phases)


@njit(cache=True, inline='always')
def mapped(p, segment, phases, forcing):
    """x and x' after a transition p (see transition) from the segment's start, where the
    phases are those given."""
    p11, p12, p21, p22, kx, kv = p
    ca, sa, ce, se = phases
    s = segment
    x = (p11 * s.dx + p12 * s.dv + s.a_sin * sa + s.a_cos * ca + s.e_sin * se + s.e_cos * ce
         + s.constant * kx)
    v = (p21 * s.dx + p22 * s.dv + forcing.omega * (s.a_sin * ca - s.a_cos * sa)
         + forcing.nu * (s.e_sin * ce - s.e_cos * se) + s.constant * kv)
    return x, v


@njit(cache=True, inline='always')
def state_at(t, segment, forcing, nodes):
    """x and x' at offset t into a segment, with the phases there."""
    p = transition_at(segment.contact, t, forcing, nodes)
    phases = phases_on(t, segment.phases, forcing, nodes)
    x, v = mapped(p, segment, phases, forcing)
    return x, v, phases


@njit(cache=True, inline='always')
def derivatives(x, v, phases, constant, forcing, kappa):
    """x'', x^(3) and x^(4) from the equation at (x, x') and the phases there."""
    ca, sa, ce, se = phases
    fa, te_force, omega, nu, two_zeta = (forcing.fa, forcing.te_force, forcing.omega,
                                         forcing.nu, forcing.two_zeta)
    a = constant + fa * sa + te_force * se - two_zeta * v - kappa * x
    j = fa * omega * ca + te_force * nu * ce - two_zeta * a - kappa * v
    q = -(fa * omega * omega * sa + te_force * nu * nu * se) - two_zeta * j - kappa * a
    return a, j, q


@njit(cache=True, inline='always')
def derivative_pair_on(y, y_rate, two_zeta, n):
    """A contact's homogeneous derivative pair (y, y') taken n derivatives on, from the
    equation y'' = -y - 2 zeta y'. Each such pair is itself a solution, whose norm only
    decays: its norm now bounds |y| from now on."""
    for _ in range(n):
        y, y_rate = y_rate, -y - two_zeta * y_rate
    return y, y_rate


@njit(cache=True, inline='always')
def homogeneous_curvature(segment, two_zeta):
    """x'' and x^(3) of a contact segment's homogeneous part at its start."""
    dx = segment.dx - segment.constant
    hom2 = -dx - two_zeta * segment.dv
    return hom2, -segment.dv - two_zeta * hom2


@njit(cache=True, inline='always')
def closed_form(t, segment, forcing, nodes):
    """x and its first four derivatives at offset t into a segment."""
    x, v, phases = state_at(t, segment, forcing, nodes)
    a, j, q = derivatives(x, v, phases, segment.constant, forcing,
                          1.0 if segment.contact else 0.0)
    return x, v, a, j, q


@njit(cache=True, inline='always')
def contact_w_rate(constant, x, v, sa, se, forcing):
    """W' = 2 zeta x'' + x' in contact (x'' from the equation, constant force C), at phases
    whose ultrasonic and mesh sines are sa, se."""
    two_zeta = forcing.two_zeta
    return two_zeta * (constant + forcing.fa * sa + forcing.te_force * se - two_zeta * v - x) + v


@njit(cache=True)
def whole_step_rows(table, forcing, h, rotation):
    """Per region, (x, x') at a step's end as rows on (x, x', cos, sin of the ultrasonic
    phase, cos, sin of the mesh phase, 1) at its start: the transition applied to the state
    less the harmonics' particular solution, plus that solution one step on. One dot
    product per output instead of rebuilding the particular solution at both ends."""
    rot_ca, rot_sa, rot_ce, rot_se = rotation
    omega, nu = forcing.omega, forcing.nu
    rows = np.zeros((3, 2, 7))
    for ri in range(3):
        full = transition(ri != 1, h, forcing.zeta, forcing.damped)
        # particular (x, x') per (ca, sa, ce, se), at the start and one step on
        ar, ai = table[ri, R_A_SIN], table[ri, R_A_COS]
        er, ei = table[ri, R_E_SIN], table[ri, R_E_COS]
        start_x = (ai, ar, ei, er)
        start_v = (omega * ar, -omega * ai, nu * er, -nu * ei)
        end_x = (ar * rot_sa + ai * rot_ca, ar * rot_ca - ai * rot_sa,
                 er * rot_se + ei * rot_ce, er * rot_ce - ei * rot_se)
        end_v = (omega * (ar * rot_ca - ai * rot_sa), -omega * (ar * rot_sa + ai * rot_ca),
                 nu * (er * rot_ce - ei * rot_se), -nu * (er * rot_se + ei * rot_ce))
        for out in range(2):
            a, b = full[2 * out], full[2 * out + 1]
            end = end_x if out == 0 else end_v
            rows[ri, out, 0] = a
            rows[ri, out, 1] = b
            for j in range(4):
                rows[ri, out, 2 + j] = end[j] - a * start_x[j] - b * start_v[j]
            rows[ri, out, 6] = table[ri, R_CONSTANT] * full[4 + out]
    return rows


@njit(cache=True, inline='always')
def whole_step(rows, ri, x, v, phases):
    """(x, x') one whole step on in region ri + 1 (see whole_step_rows). The state's terms
    come last, so that the chain from one step's x to the next stays short."""
    ca, sa, ce, se = phases
    xe = ((rows[ri, 0, 2] * ca + rows[ri, 0, 3] * sa + rows[ri, 0, 4] * ce
           + rows[ri, 0, 5] * se + rows[ri, 0, 6]) + (rows[ri, 0, 0] * x + rows[ri, 0, 1] * v))
    ve = ((rows[ri, 1, 2] * ca + rows[ri, 1, 3] * sa + rows[ri, 1, 4] * ce
           + rows[ri, 1, 5] * se + rows[ri, 1, 6]) + (rows[ri, 1, 0] * x + rows[ri, 1, 1] * v))
    return xe, ve


@njit(cache=True, inline='always')
def whole_step_tangent(rows, ri, tangent):
    """The tangent vector one whole step on in region ri + 1: the same transition (the
    vector field is continuous at |x| = 1, so a crossing adds no saltation)."""
    return Tangent(rows[ri, 0, 0] * tangent.u + rows[ri, 0, 1] * tangent.v,
                   rows[ri, 1, 0] * tangent.u + rows[ri, 1, 1] * tangent.v, tangent.log_growth)


@njit(cache=True, inline='always')
def transition_tangent(p, tangent):
    """The tangent vector carried by a transition p (see transition)."""
    p11, p12, p21, p22 = p[0], p[1], p[2], p[3]
    return Tangent(p11 * tangent.u + p12 * tangent.v, p21 * tangent.u + p22 * tangent.v,
                   tangent.log_growth)
