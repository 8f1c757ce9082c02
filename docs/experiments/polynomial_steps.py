"""Crossings certified and located on a per-step polynomial: a lead for the exact kernel, timed.

    python docs/experiments/polynomial_steps.py [--amplitude 10 16.5] [--rounds 5]

The record's last lead for 10x at 10 N m: in each region the motion over a step is a
linear function of (x, x', the phases' cos and sin, 1) at its start, so its polynomial
approximation over the step is too. Tabled once per region (degree DEGREE, to round-off),
one product per slow step gives x's Bernstein coefficients over the step, whose signs
certify that no crossing lies in it or that exactly one does (Descartes' rule for the
Bernstein basis; halvings by de Casteljau where neither holds), and its power coefficients,
on which Halley locates a crossing to round-off at the cost of a polynomial, not a closed
form. The step resumes in the new region from the state there, through the new region's
motion carried back to the step's start (its fictitious start), so that the step's end is
the whole-step map and the new region's coefficients are again one product.

This prototype is the sine TE without the tangent, and takes the statistics at step ends
only: what it is timed against is `docs/experiments/free-extremes.patch` (the kernel of
f1501a2 with its interior-extremum work taken away), whose fast path it shares; the tree's
kernel runs beside both. All three integrate the same rig state (paper-regimes, settled
0.02 s) for 1 s at 100 kHz, alternated round by round; the prototype's deflection samples
are compared with the tree's kernel's, and the impact counts with both.

What it showed (2026-12-21, docs/exact-kernel-performance.md): the same motion as the
tree's kernel to round-off at 10 N m, at 0.88x to 0.95x of the free-extremes kernel: a
crossing costs on the polynomial about what it costs on the closed form.
"""

import argparse
import math
import statistics
import tempfile
import time
from fractions import Fraction
from math import comb
from pathlib import Path

import numpy as np
from numba import njit

from lapping_sim.core import exact, kernel
from lapping_sim.core.bench import machine_load
from lapping_sim.core.kernel_ab import exact_at
from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig

DEGREE = 15            # 16 coefficients: the step's fastest turn (1.9 rad) to 1e-17
TAYLOR_ORDER = 48      # the exact series the tables are economised from (its tail ~1e-45)
MAX_DEPTH = 12         # halvings of an undecided piece
ROUND_OFF = 1e-14      # beside the tables' own error: the products' rounding
ACCEPT = 2e-6          # Halley's last step (in w on [-1, 1]) after which its next is taken


def _series(kappa, two_zeta, h, force_derivatives, x0, v0):
    """Exact Taylor coefficients in u = t/h over [0, 1] of x'' + 2 zeta x' + kappa x = F
    (all Fractions: the floats' own values, no rounding)."""
    d = [x0, v0]
    for k in range(TAYLOR_ORDER - 1):
        d.append(force_derivatives[k] - two_zeta * d[k + 1] - kappa * d[k])
    return [d[k] * h ** k / math.factorial(k) for k in range(TAYLOR_ORDER + 1)]


def _economised(u_coefficients):
    """Power coefficients in w = 2u - 1 of the degree-DEGREE Chebyshev truncation, the
    Bernstein coefficients in u of that truncation, and the truncation's bound."""
    n = len(u_coefficients)
    in_w = [Fraction(0)] * n               # u = (w + 1) / 2
    for k, a in enumerate(u_coefficients):
        for j in range(k + 1):
            in_w[j] += a * comb(k, j) / Fraction(2) ** k
    cheb = [Fraction(0)] * n               # w^k = 2^(1-k) sum_j C(k, j) T_(k-2j), halved at k/2
    for k, a in enumerate(in_w):
        for j in range(k // 2 + 1):
            share = Fraction(comb(k, j), 2 ** (k - 1)) if k else Fraction(1)
            if k and 2 * j == k:
                share /= 2
            cheb[k - 2 * j] += a * share
    bound = sum(abs(c) for c in cheb[DEGREE + 1:])
    power = [Fraction(0)] * (DEGREE + 1)
    for m in range(DEGREE + 1):
        for j, c in enumerate(_chebyshev_power(m)):
            power[j] += cheb[m] * c
    in_u = [Fraction(0)] * (DEGREE + 1)    # w = 2u - 1
    for k, a in enumerate(power):
        for j in range(k + 1):
            in_u[j] += a * comb(k, j) * Fraction(2) ** j * (-1) ** (k - j)
    bernstein = [sum(Fraction(comb(i, k), comb(DEGREE, k)) * in_u[k] for k in range(i + 1))
                 for i in range(DEGREE + 1)]
    return [float(c) for c in power], [float(c) for c in bernstein], float(bound)


def _chebyshev_power(m):
    """Power coefficients of T_m (integers)."""
    t = [[1], [0, 1]]
    while len(t) <= m:
        a, b = t[-2], t[-1]
        nxt = [0] + [2 * c for c in b]
        for j, c in enumerate(a):
            nxt[j] -= c
        t.append(nxt)
    return t[m]


def region_tables(coefficients):
    """Per region (index region + 1): the kernel's particular coefficients, constants and
    bound, and the polynomial tables: power coefficients in w (3, 7, DEGREE + 1), Bernstein
    coefficients in u (the same shape), on the inputs (x, x', ca, sa, ce, se, 1) at a
    step's start, and each input's truncation bound (3, 7)."""
    c = coefficients
    h, omega, nu = c[kernel.C_STEP], c[kernel.C_OMEGA], c[kernel.C_NU]
    fa, fm, zeta, eps = c[kernel.C_FA], c[kernel.C_FM], c[kernel.C_ZETA], c[kernel.C_EPS]
    two_zeta, te_force = 2.0 * zeta, eps * nu * nu
    har, hai, her, hei = (np.zeros(3) for _ in range(4))
    const, forced = np.zeros(3), np.zeros(3)
    power = np.zeros((3, 7, DEGREE + 1))
    bernstein = np.zeros((3, 7, DEGREE + 1))
    bounds = np.zeros((3, 7))
    q = {name: Fraction(value) for name, value in
         (('h', h), ('omega', omega), ('nu', nu), ('fa', fa), ('te', te_force),
          ('two_zeta', two_zeta))}
    turns = ((0, 1, 0, -1), (1, 0, -1, 0))   # sin and cos derivatives at 0, by k mod 4
    for ri in range(3):
        kappa = 0.0 if ri == 1 else 1.0
        for amp, w, slot in ((fa, omega, 0), (te_force, nu, 1)):
            re, im = kappa - w * w, two_zeta * w
            den = re * re + im * im
            if den > 0.0:
                (har, her)[slot][ri] = amp * re / den
                (hai, hei)[slot][ri] = -amp * im / den
        const[ri] = fm + (ri - 1.0)
        forced[ri] = (omega ** 2 * math.hypot(har[ri], hai[ri])
                      + nu ** 2 * math.hypot(her[ri], hei[ri]))
        zero = [Fraction(0)] * TAYLOR_ORDER
        inputs = [(zero, 1, 0), (zero, 0, 1)]
        for amp, w in ((q['fa'], q['omega']), (q['te'], q['nu'])):
            for turn in turns:   # (ca: sin w t, sa: cos w t), (ce, se)
                inputs.append(([amp * w ** k * turn[k % 4] for k in range(TAYLOR_ORDER)], 0, 0))
        inputs.append(([Fraction(const[ri])] + zero[1:], 0, 0))
        for j, (force, x0, v0) in enumerate(inputs):
            series = _series(Fraction(kappa), q['two_zeta'], q['h'], force, Fraction(x0),
                             Fraction(v0))
            power[ri, j], bernstein[ri, j], bounds[ri, j] = _economised(series)
    if bounds.max() > 1e-17:
        raise ValueError(f'degree {DEGREE} truncates by {bounds.max():.1e}: too coarse a '
                         'table for this step')
    particular = (har, hai, her, hei, const, forced)
    return particular, power, bernstein, bounds


@njit(inline='always')
def _estrin(c, w):
    """c[0] + c[1] w + ... + c[15] w^15 by Estrin's scheme (four short chains)."""
    w2 = w * w
    w4 = w2 * w2
    w8 = w4 * w4
    q0 = (c[0] + c[1] * w) + (c[2] + c[3] * w) * w2
    q1 = (c[4] + c[5] * w) + (c[6] + c[7] * w) * w2
    q2 = (c[8] + c[9] * w) + (c[10] + c[11] * w) * w2
    q3 = (c[12] + c[13] * w) + (c[14] + c[15] * w) * w2
    return (q0 + q1 * w4) + (q2 + q3 * w4) * w8


@njit(inline='always')
def _product(table, ri, x, v, ca, sa, ce, se, out):
    """out = table[ri] applied to the inputs (x, x', ca, sa, ce, se, 1): one sum per
    coefficient, across coefficients in vector registers."""
    for i in range(DEGREE + 1):
        out[i] = (table[ri, 6, i] + (table[ri, 0, i] * x + table[ri, 1, i] * v)
                  + (table[ri, 2, i] * ca + table[ri, 3, i] * sa)
                  + (table[ri, 4, i] * ce + table[ri, 5, i] * se))


@njit(inline='always')
def _signs(g, tol, from_start):
    """(all inside by more than tol, any within tol of zero, sign changes) of g; from_start:
    g[0] is taken as inside (a piece starting at a known state), whatever its rounding."""
    inside = True
    unsure = False
    changes = 0
    for i in range(1 if from_start else 0, DEGREE + 1):
        if g[i] <= tol:
            inside = False
        if abs(g[i]) <= tol:
            unsure = True
        if i > 0 and (g[i] > 0.0) != ((g[i - 1] > 0.0) or (from_start and i == 1)):
            changes += 1
    return inside, unsure, changes


@njit(inline='always')
def _split(g, at, left, right, work):
    """de Casteljau at u = at: Bernstein coefficients g on [0, 1] as those of the pieces
    [0, at] (left) and [at, 1] (right)."""
    for i in range(DEGREE + 1):
        work[i] = g[i]
    left[0] = work[0]
    right[DEGREE] = work[DEGREE]
    for r in range(1, DEGREE + 1):
        for i in range(DEGREE + 1 - r):
            work[i] = work[i] + at * (work[i + 1] - work[i])
        left[r] = work[0]
        right[DEGREE - r] = work[DEGREE - r]


@njit   # out of line: taken only where a whole segment's signs decide nothing
def _first_root(g, u0, u1, tol, stack, ends, work, counts):
    """The first bracket [a, b] within [u0, u1] holding exactly one root of the polynomial
    whose Bernstein coefficients on [u0, u1] are g (positive inside the region; g[0] known
    to lie inside), with a first guess of the root in it: (a, b, guess), or (-1, -1, -1)
    if none. Halved by de Casteljau where the signs decide
    nothing; after MAX_DEPTH halvings a piece is taken by its ends' signs (counted as
    undecided)."""
    top = 0
    for i in range(DEGREE + 1):
        stack[0, i] = g[i]
    ends[0, 0], ends[0, 1], ends[0, 2] = u0, u1, 0.0
    while top >= 0:
        a, b, depth = ends[top, 0], ends[top, 1], ends[top, 2]
        # a piece at the start: the start is inside, its coefficient decides nothing
        inside, unsure, changes = _signs(stack[top], tol, a == u0)
        if inside:
            top -= 1
            continue
        if (not unsure and changes == 1 and stack[top, DEGREE] < 0.0) or (
                depth >= MAX_DEPTH and stack[top, DEGREE] < 0.0):
            if unsure or changes != 1:
                counts[0] += 1
            return a, b, _polygon_root(stack[top], a, b)
        if depth >= MAX_DEPTH:
            counts[0] += 1
            top -= 1
            continue
        _split(stack[top], 0.5, stack[top + 1], stack[top], work)   # left on top
        mid = 0.5 * (a + b)
        ends[top, 0], ends[top, 2] = mid, depth + 1
        ends[top + 1, 0], ends[top + 1, 1], ends[top + 1, 2] = a, mid, depth + 1
        top += 1
    return -1.0, -1.0, -1.0


@njit(inline='always')
def _polygon_root(g, a, b):
    """Where the control polygon of g (on [a, b]) first falls below zero: a first guess."""
    for i in range(1, DEGREE + 1):
        if g[i] <= 0.0 < g[i - 1]:
            return a + (b - a) * (i - 1 + g[i - 1] / (g[i - 1] - g[i])) / DEGREE
    return 0.5 * (a + b)


@njit
def advance_poly(x, v, k, region, n_steps, coefficients, rows, nodes, particular, power,
                 bernstein, samples, counts):
    """n_steps exact steps of the sine-TE rig from (x, x') at step k in region; samples
    (x, x', W at each step's end) and counts (undecided pieces, slow steps, crossings, drive
    and back impacts); returns the state, step and region after them."""
    c = coefficients
    h, omega, nu = c[kernel.C_STEP], c[kernel.C_OMEGA], c[kernel.C_NU]
    zeta = c[kernel.C_ZETA]
    cycles_a, cycles_e = c[kernel.C_ULTRASONIC_CYCLES], c[kernel.C_MESH_CYCLES]
    two_zeta = 2.0 * zeta
    damped = math.sqrt(1.0 - zeta * zeta)
    nodes_per_length = (nodes.shape[0] - 1) / h
    har, hai, her, hei, const, forced = particular
    gain_squared = 1.0 + two_zeta * two_zeta
    curve_per_bound = 0.125 * h * h
    inverse_curve = 1.0 / curve_per_bound
    rotation = (math.cos(omega * h), math.sin(omega * h), math.cos(nu * h), math.sin(nu * h))
    k_sync = k - k % exact.RESYNC_EXACT_STEPS
    ca, sa = kernel.cos_sin_at(k_sync, cycles_a)
    ce, se = kernel.cos_sin_at(k_sync, cycles_e)
    for j in range(k_sync + 1, k + 1):
        ca, sa, ce, se = exact._phases_at(j, ca, sa, ce, se, rotation, cycles_a, cycles_e)
    bern = np.empty(DEGREE + 1)
    pw = np.empty(DEGREE + 1)
    d1 = np.zeros(DEGREE + 1)    # the derivatives' coefficients, zero above their degree
    d2 = np.zeros(DEGREE + 1)
    d3 = np.zeros(DEGREE + 1)
    g = np.empty(DEGREE + 1)
    left = np.empty(DEGREE + 1)
    right = np.empty(DEGREE + 1)
    work = np.empty(DEGREE + 1)
    stack = np.empty((MAX_DEPTH + 2, DEGREE + 1))
    ends = np.empty((MAX_DEPTH + 2, 3))
    for step in range(n_steps):
        ca1, sa1, ce1, se1 = exact._phases_at(k + 1, ca, sa, ce, se, rotation, cycles_a, cycles_e)
        ri = region + 1
        xe, ve = exact._whole_step(rows, ri, x, v, ca, sa, ce, se)
        hv0 = omega * (har[ri] * ca - hai[ri] * sa) + nu * (her[ri] * ce - hei[ri] * se)
        if region != 0:   # the kernel's certificate (free extremes: turns stay fast)
            hx0 = har[ri] * sa + hai[ri] * ca + her[ri] * se + hei[ri] * ce
            dx = x - hx0 - const[ri]
            dv = v - hv0
            q = (min(region * x, region * xe) - 1.0) * inverse_curve - forced[ri]
            fast = q > 0.0 and q * q > gain_squared * (dx * dx + dv * dv)
        else:
            m = abs(const[ri] - two_zeta * (v - hv0)) + forced[ri]
            fast = 1.0 - max(abs(x), abs(xe)) > m * curve_per_bound
        if not fast:
            counts[1] += 1
            x0, v0 = x, v          # the segment's start, carried back to the step's
            u_start = 0.0
            for _segment in range(exact.MAX_CROSSINGS_PER_STEP):
                ri = region + 1
                _product(bernstein, ri, x0, v0, ca, sa, ce, se, bern)
                tol = ROUND_OFF   # the tables' truncation is below 1e-17 (region_tables)
                found_a = found_b = guess = -1.0
                found_boundary = found_sign = 0.0
                for side in range(2 if region == 0 else 1):
                    if region == 0:
                        boundary = 1.0 - 2.0 * side
                        sign = -boundary      # 1 - x, then x + 1
                    else:
                        boundary = sign = float(region)   # x - 1, or -1 - x
                    for i in range(DEGREE + 1):
                        g[i] = sign * (bern[i] - boundary)
                    if u_start == 0.0:
                        inside, unsure, changes = _signs(g, tol, True)
                        if inside:
                            continue
                        if not unsure and changes == 1 and g[DEGREE] < 0.0:
                            a, b, r = 0.0, 1.0, _polygon_root(g, 0.0, 1.0)
                        else:
                            a, b, r = _first_root(g, 0.0, 1.0, tol, stack, ends, work, counts)
                    else:
                        inside, unsure, changes = _signs(g, tol, False)
                        if inside or (not unsure and changes == 1 and g[0] < 0.0 < g[DEGREE]):
                            continue   # none, or only the root the segment starts at
                        _split(g, u_start, left, right, work)
                        a, b, r = _first_root(right, u_start, 1.0, tol, stack, ends, work,
                                              counts)
                    if a >= 0.0 and (found_a < 0.0 or a < found_a):
                        found_a, found_b, guess = a, b, r
                        found_boundary, found_sign = boundary, sign
                if found_a < 0.0:
                    break
                # Halley on the power coefficients in w = 2u - 1
                _product(power, ri, x0, v0, ca, sa, ce, se, pw)
                for i in range(DEGREE - 2):   # each from pw: no chain between them
                    d1[i] = (i + 1.0) * pw[i + 1]
                    d2[i] = ((i + 1.0) * (i + 2.0)) * pw[i + 2]
                    d3[i] = ((i + 1.0) * (i + 2.0) * (i + 3.0)) * pw[i + 3]
                d1[DEGREE - 2] = (DEGREE - 1.0) * pw[DEGREE - 1]
                d1[DEGREE - 1] = DEGREE * pw[DEGREE]
                d2[DEGREE - 2] = ((DEGREE - 1.0) * DEGREE) * pw[DEGREE]
                lo, hi = 2.0 * found_a - 1.0, 2.0 * found_b - 1.0
                w = 2.0 * guess - 1.0
                rising = found_sign < 0.0   # outside (sign (x - boundary) < 0) at hi
                slope = 0.0
                for _it in range(40):
                    f = _estrin(pw, w) - found_boundary
                    f1 = _estrin(d1, w)
                    f2 = _estrin(d2, w)
                    f3 = _estrin(d3, w)
                    if (f > 0.0) == rising:
                        hi = w
                    else:
                        lo = w
                    # Halley, one division: -f f1 / (f1^2 - f f2 / 2), Newton's where the
                    # correction would more than double its step
                    den = f1 * f1 - 0.5 * f * f2
                    if not den > 0.5 * f1 * f1:
                        den = f1 * f1
                    step_w = -f * f1 / den if den > 0.0 else 0.0
                    if abs(step_w) <= ACCEPT and lo <= w + step_w <= hi:
                        w += step_w
                        slope = f1 + step_w * (f2 + 0.5 * f3 * step_w)
                        break
                    wn = w + step_w
                    if not (lo < wn < hi) or f1 == 0.0:
                        wn = 0.5 * (lo + hi)
                    w = wn
                    slope = f1
                u_root = 0.5 * (w + 1.0)
                if u_root <= u_start + 1e-12:   # Halley went back to the segment's own start
                    counts[0] += 1
                    break
                counts[2] += 1
                t_root = u_root * h
                v_root = slope * 2.0 / h
                qca, qsa, qce, qse = exact._phases_on(t_root, ca, sa, ce, se, omega, nu, nodes,
                                                      nodes_per_length)
                region, drive, back = kernel.crossed(region, found_boundary, 0, 0)
                counts[3] += drive
                counts[4] += back
                ri = region + 1
                p11, p12, p21, p22, kx, kv = exact._transition_at(region != 0, t_root, zeta,
                                                                  damped, nodes,
                                                                  nodes_per_length)
                hx = har[ri] * qsa + hai[ri] * qca + her[ri] * qse + hei[ri] * qce
                hv = omega * (har[ri] * qca - hai[ri] * qsa) + nu * (her[ri] * qce - hei[ri] * qse)
                rx = found_boundary - hx - const[ri] * kx
                rv = v_root - hv - const[ri] * kv
                det = p11 * p22 - p12 * p21
                dx = (p22 * rx - p12 * rv) / det
                dv = (p11 * rv - p21 * rx) / det
                x0 = dx + har[ri] * sa + hai[ri] * ca + her[ri] * se + hei[ri] * ce
                v0 = dv + omega * (har[ri] * ca - hai[ri] * sa) + nu * (her[ri] * ce - hei[ri] * se)
                u_start = u_root
            if u_start > 0.0:
                xe, ve = exact._whole_step(rows, region + 1, x0, v0, ca, sa, ce, se)
        x, v = xe, ve
        ca, sa, ce, se = ca1, sa1, ce1, se1
        k += 1
        force = two_zeta * v + (x - region if region != 0 else 0.0)
        samples[0, step] = x
        samples[1, step] = v
        samples[2, step] = force
    return x, v, k, region


def _rig(amplitude):
    rig = LappingRig(load_preset())
    rig.amplitude = amplitude
    rig.advance(rig.steps_for(0.02))
    return rig


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--amplitude', type=float, nargs='+', default=[10.0, 16.5])
    parser.add_argument('--seconds', type=float, default=1.0, help='simulated per run')
    parser.add_argument('--rounds', type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix='polynomial_steps_') as root:
        free, _ = exact_at('f1501a2', Path(root),
                           patch=Path(__file__).parent / 'free-extremes.patch')
        for amplitude in args.amplitude:
            load = machine_load()
            rig = _rig(amplitude)
            c = rig._coefficients
            started = time.perf_counter()
            particular, power, bernstein, bounds = region_tables(c)
            built = time.perf_counter() - started
            h, zeta = c[kernel.C_STEP], c[kernel.C_ZETA]
            damped = math.sqrt(1.0 - zeta * zeta)
            nodes = exact._node_table(h, zeta, damped, c[kernel.C_OMEGA], c[kernel.C_NU])
            full = np.array([exact._transition(ri != 1, h, zeta, damped) for ri in range(3)])
            har, hai, her, hei, const, _ = particular
            omega, nu = c[kernel.C_OMEGA], c[kernel.C_NU]
            rows = exact._whole_step_rows(full, har, hai, her, hei, const, omega, nu,
                                          math.cos(omega * h), math.sin(omega * h),
                                          math.cos(nu * h), math.sin(nu * h))
            n, g = rig.steps_for(args.seconds), rig.grid
            samples, strobes, floats, _ = kernel.new_buffers(n, 1, g.strobe_steps,
                                                             1.0 / g.steps_per_strobe)
            mine = np.empty((3, n))
            ints = np.zeros(exact.N_EXACT_INT_STATS, dtype=np.int64)
            counts = np.zeros(5, dtype=np.int64)
            times = {'tree': [], 'free': [], 'poly': []}
            for _ in range(args.rounds):
                for name, module in (('tree', exact), ('free', free)):
                    state, clock = rig._state.copy(), rig._clock.copy()
                    start = time.perf_counter()
                    module.advance_exact(state, clock, c.copy(), rig._te_code, g.strobe_steps,
                                         g.mesh_steps, n, 1, False, samples, strobes, floats, ints)
                    times[name].append(time.perf_counter() - start)
                    if name == 'tree':
                        reference = samples[0, :n].copy()
                        impacts = (ints[kernel.I_DRIVE_IMPACTS], ints[kernel.I_BACK_IMPACTS])
                counts[:] = 0
                start = time.perf_counter()
                advance_poly(rig._state[kernel.S_U], rig._state[kernel.S_V],
                             int(rig._clock[kernel.K_STEP]), int(rig._clock[kernel.K_REGION]),
                             n, c, rows, nodes, particular, power, bernstein, mine, counts)
                times['poly'].append(time.perf_counter() - start)
            rate = {name: args.seconds / statistics.median(t) for name, t in times.items()}
            early = min(n, 300)
            apart = np.abs(mine[0] - reference)
            beyond = np.flatnonzero(apart > 1e-10)
            agree = (beyond[0] if beyond.size else n) * 1e-2   # ms, at 100 kHz
            print(f'T_a={amplitude:g} N m: simulated s per wall s: tree {rate["tree"]:.1f}, '
                  f'free extremes {rate["free"]:.1f}, polynomial {rate["poly"]:.1f}; '
                  f'polynomial/tree {rate["poly"] / rate["tree"]:.2f}, polynomial/free '
                  f'{rate["poly"] / rate["free"]:.2f}; load {load:.2f} to {machine_load():.2f}',
                  flush=True)
            print(f'  x against the tree kernel: {apart[:early].max():.2e} b over the first '
                  f'{early / 100:g} ms, within 1e-10 b for {agree:g} ms; impacts (drive, back): '
                  f'tree {impacts[0]}, {impacts[1]}, polynomial {counts[3]}, {counts[4]}',
                  flush=True)
            print(f'  polynomial per step: {counts[1] / n:.3f} slow, {counts[2] / n:.3f} '
                  f'crossings; {counts[0]} undecided pieces; tables made in '
                  f'{built:.1f} s, truncated by at most {bounds.max():.1e}', flush=True)

if __name__ == '__main__':
    main()
