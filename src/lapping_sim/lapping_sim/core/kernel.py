"""Compiled RK4 kernel for the non-dimensional lapping-force equation.

The kernel integrates the displacement form of the paper's equation. With
u = x + e/b (the kinematic relative displacement r1 th1 - r2 th2 over b),

    u'' + 2 zeta (u' - eps') + f(u - eps) = Fm + Fa sin(Omega tau),   eps = e/b,

so only e and e' enter; a parabolic TE, whose e'' holds Dirac impulses at the
tooth-pair junctions, integrates exactly. Where e is smooth this equals the
paper's x'' + 2 zeta x' + f(x) = Fm + Fa sin(Omega tau) - e''/(b w_n^2).

Fixed-step RK4, except that a step crossing a backlash boundary |x| = 1 is
split at the crossing, located to round-off, and each piece uses the smooth
branch of f on its side: the method stays fourth order through impacts.
The vector field is continuous across the boundary, so the tangent dynamics
need no saltation jump there.

Conventions of a compiled kernel: flat arrays in and out, a status code back,
no exceptions. The step grid is aligned so that tooth-pair junctions fall on
step boundaries; strobes fall on them too (steps_per_strobe > 0) or, for a
section not on the grid (the ultrasonic period), are interpolated inside their
step by cubic Hermite in u and u'. The forcing phases depend on the step index
alone (RESYNC_STEPS). This is the cross-check of the exact kernel (exact.py).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Status codes returned by advance().
STATUS_OK = 0
STATUS_NONFINITE = 1      # the state became NaN or infinite; integration stopped
STATUS_BAD_ARGUMENT = 2   # an output buffer is too small or a count is invalid

TE_NONE = 0
TE_SINE = 1
TE_PARABOLIC = 2

# Slots of the float coefficient array.
C_STEP = 0            # h, non-dimensional step
C_OMEGA = 1           # Omega = w_a / w_n
C_NU = 2              # nu = w_e / w_n
C_FA = 3              # Fa, non-dimensional ultrasonic force amplitude
C_FM = 4              # Fm, non-dimensional mean force
C_ZETA = 5            # damping ratio
C_EPS = 6             # TE amplitude / b
C_WN = 7              # w_n, rad/s
C_ULTRASONIC_CYCLES = 8   # ultrasonic cycles per step, Omega h / (2 pi)
C_MESH_CYCLES = 9         # mesh cycles per step, nu h / (2 pi)
C_STROBE_CYCLES = 10      # strobe periods per step (used where strobes are not on steps)
N_COEFFICIENTS = 11

# Slots of the float state array.
S_U = 0               # u = x + e/b
S_V = 1               # u'
S_TANGENT_U = 2       # tangent vector (unnormalised between strobes)
S_TANGENT_V = 3
S_LOG_GROWTH = 4      # sum of log tangent norms taken out at renormalisation
N_STATE = 5

# Slots of the integer clock array.
K_STEP = 0            # global step index
K_REGION = 1          # -1 back flank in contact, 0 in the gap, +1 drive flank in contact
N_CLOCK = 2

# Rows of the sample buffer.
SAMPLE_ROWS = 3       # x, x', W: the dimensional forms are these scaled, made when asked
                      # (Chunk.deflection ...); no time: it follows from the step index
                      # (Chunk.time). Half the rows halved an exact 0 N m chunk's 480 kB.
STROBE_ROWS = 3       # t (s), x, x'

# Slots of the statistics arrays.
F_PEAK = 0            # max |W| over the chunk's steps (non-dimensional)
F_SUM_SQUARES = 1     # sum of W^2 over the chunk's steps
F_MIN_X = 2
F_MAX_X = 3
N_FLOAT_STATS = 4
I_DRIVE_IMPACTS = 0   # entries into contact on the drive flank (x rises through +1)
I_BACK_IMPACTS = 1    # entries into contact on the back flank (x falls through -1)
I_SAMPLES = 2
I_STROBES = 3
I_STEPS = 4
N_INT_STATS = 5

MAX_CROSSINGS_PER_STEP = 8
TWO_PI = 2.0 * math.pi
# Forcing phases come from the step index alone: sin and cos are computed exactly
# every RESYNC_STEPS steps and advanced by rotations in between, so round-off stays
# near 1e-15 and a chunk starting anywhere replays fewer than RESYNC_STEPS rotations.
RESYNC_STEPS = 32
_SPLIT = 134217729.0      # 2^27 + 1, Dekker's splitting constant


@njit(cache=True, inline='always')
def cycle_phase(k, cycles_per_step):
    """Whole cycles and fraction (0 <= f < 1) of k * cycles_per_step, from an exact product.

    Dekker's two-product gives k c as p + err with no rounding, so the fraction is
    right to round-off however large k grows (k below 2^53).
    """
    a = float(k)
    p = a * cycles_per_step
    t = _SPLIT * a
    a_hi = t - (t - a)
    a_lo = a - a_hi
    t = _SPLIT * cycles_per_step
    c_hi = t - (t - cycles_per_step)
    c_lo = cycles_per_step - c_hi
    err = ((a_hi * c_hi - p) + a_hi * c_lo + a_lo * c_hi) + a_lo * c_lo
    n = math.floor(p)
    f = (p - n) + err
    if f < 0.0:
        n -= 1.0
        f += 1.0
    elif f >= 1.0:
        n += 1.0
        f -= 1.0
    return n, f


@njit(cache=True, inline='always')
def cos_sin_at(k, cycles_per_step):
    _, f = cycle_phase(k, cycles_per_step)
    return math.cos(TWO_PI * f), math.sin(TWO_PI * f)


@njit(cache=True, inline='always')
def te_shape(kind: int, phase: float) -> tuple[float, float]:
    """TE per unit amplitude and its derivative in the mesh phase (0..1 per mesh cycle).

    Parabolic: what tooth contact analysis gives for each tooth pair, a parabola
    1 - 8 (p - 1/2)^2 spanning -1..1, continuous at the junctions with a kink there.
    """
    if kind == TE_SINE:
        return math.sin(TWO_PI * phase), TWO_PI * math.cos(TWO_PI * phase)
    if kind == TE_PARABOLIC:
        q = phase - 0.5
        return 1.0 - 8.0 * q * q, -16.0 * q
    return 0.0, 0.0


@njit(cache=True, inline='always')
def region_of(x: float) -> int:
    if x > 1.0:
        return 1
    if x < -1.0:
        return -1
    return 0


@njit(cache=True, inline='always')
def record_sample(samples, n, x, x_dot, w):
    """Column n of the sample buffer (SAMPLE_ROWS): x, x' and W."""
    samples[0, n] = x
    samples[1, n] = x_dot
    samples[2, n] = w


@njit(cache=True, inline='always')
def record_strobe(strobes, n, t, x, x_dot):
    """Column n of the strobe buffer (STROBE_ROWS): t (s), x and x'."""
    strobes[0, n] = t
    strobes[1, n] = x
    strobes[2, n] = x_dot


@njit(cache=True, inline='always')
def crossed(region, boundary, drive, back):
    """The region after crossing boundary (+1 or -1), and the impact counts: entering a
    contact from the gap is an impact on that flank; leaving one is not."""
    if region != 0:
        return 0, drive, back
    if boundary > 0.0:
        return 1, drive + 1, back
    return -1, drive, back + 1


@njit(cache=True, inline='always')
def write_back(state, clock, float_stats, int_stats, u, v, tu, tv, log_growth, k, region,
               floats, counts):
    """The carried state and clock, and the chunk's statistics, out of a kernel: floats
    (peak, sum of W^2, min x, max x) and counts (drive, back impacts, samples, strobes,
    steps)."""
    state[S_U] = u
    state[S_V] = v
    state[S_TANGENT_U] = tu
    state[S_TANGENT_V] = tv
    state[S_LOG_GROWTH] = log_growth
    clock[K_STEP] = k
    clock[K_REGION] = region
    float_stats[F_PEAK], float_stats[F_SUM_SQUARES] = floats[0], floats[1]
    float_stats[F_MIN_X], float_stats[F_MAX_X] = floats[2], floats[3]
    int_stats[I_DRIVE_IMPACTS], int_stats[I_BACK_IMPACTS] = counts[0], counts[1]
    int_stats[I_SAMPLES], int_stats[I_STROBES], int_stats[I_STEPS] = counts[2], counts[3], counts[4]


@njit(cache=True, inline='always')
def renormalised(tu, tv, log_growth):
    """The tangent vector scaled to unit length, its log norm added to the growth."""
    norm = math.sqrt(tu * tu + tv * tv)
    return tu / norm, tv / norm, log_growth + math.log(norm)


@njit(cache=True, inline='always')
def _accel(u, v, region, fs, e, de, fa, fm, two_zeta):
    x = u - e
    if region == 0:
        return fm + fa * fs - two_zeta * (v - de)
    return fm + fa * fs - two_zeta * (v - de) - (x - region)


@njit(cache=True, inline='always')
def _rk4(u, v, region, h, f0, f1, f2, e0, e1, e2, d0, d1, d2, fa, fm, two_zeta):
    """One RK4 step of the state with stage forcing (start, middle, end) given."""
    half = 0.5 * h
    a1 = _accel(u, v, region, f0, e0, d0, fa, fm, two_zeta)
    u2 = u + half * v
    v2 = v + half * a1
    a2 = _accel(u2, v2, region, f1, e1, d1, fa, fm, two_zeta)
    u3 = u + half * v2
    v3 = v + half * a2
    a3 = _accel(u3, v3, region, f1, e1, d1, fa, fm, two_zeta)
    u4 = u + h * v3
    v4 = v + h * a3
    a4 = _accel(u4, v4, region, f2, e2, d2, fa, fm, two_zeta)
    return (u + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4),
            v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4))


@njit(cache=True, inline='always')
def _rk4_tangent(tu, tv, region, h, two_zeta):
    """RK4 on the variational equation tu'' + 2 zeta tu' + f'(x) tu = 0."""
    stiff = 0.0 if region == 0 else 1.0
    half = 0.5 * h
    a1 = -two_zeta * tv - stiff * tu
    u2 = tu + half * tv
    v2 = tv + half * a1
    a2 = -two_zeta * v2 - stiff * u2
    u3 = tu + half * v2
    v3 = tv + half * a2
    a3 = -two_zeta * v3 - stiff * u3
    u4 = tu + h * v3
    v4 = tv + h * a3
    a4 = -two_zeta * v4 - stiff * u4
    return (tu + h / 6.0 * (tv + 2.0 * v2 + 2.0 * v3 + v4),
            tv + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4))


@njit(cache=True, inline='always')
def _rotate(c, s, ch, sh):
    """(cos, sin) of an angle advanced by the angle whose (cos, sin) is (ch, sh)."""
    return c * ch - s * sh, s * ch + c * sh


@njit(cache=True, inline='always')
def _rotate_twice(c, s, ch, sh):
    cm, sm = _rotate(c, s, ch, sh)
    return _rotate(cm, sm, ch, sh)


@njit(cache=True, inline='always')
def _forcing_at(offset, c0, s0, ce0, se0, mesh_phase0, omega, nu, eps, te_kind):
    """Forcing sin(Omega tau), eps, eps' at an offset from a step start (direct, for split steps)."""
    fs = s0 * math.cos(omega * offset) + c0 * math.sin(omega * offset)
    if te_kind == TE_SINE:
        cn = math.cos(nu * offset)
        sn = math.sin(nu * offset)
        return fs, eps * (se0 * cn + ce0 * sn), eps * nu * (ce0 * cn - se0 * sn)
    shape, slope = te_shape(te_kind, mesh_phase0 + offset * nu / TWO_PI)
    return fs, eps * shape, eps * slope * nu / TWO_PI


@njit(cache=True, inline='always')
def _substep(u, v, region, offset, length, c0, s0, ce0, se0, p0, omega, nu, eps, te_kind,
             fa, fm, two_zeta):
    f0, e0, d0 = _forcing_at(offset, c0, s0, ce0, se0, p0, omega, nu, eps, te_kind)
    f1, e1, d1 = _forcing_at(offset + 0.5 * length, c0, s0, ce0, se0, p0, omega, nu, eps, te_kind)
    f2, e2, d2 = _forcing_at(offset + length, c0, s0, ce0, se0, p0, omega, nu, eps, te_kind)
    un, vn = _rk4(u, v, region, length, f0, f1, f2, e0, e1, e2, d0, d1, d2, fa, fm, two_zeta)
    return un, vn, e2, d2


@njit(cache=True)
def _crossing_length(u, v, region, offset, remaining, boundary, g_start, g_end, h,
                     c0, s0, ce0, se0, p0, omega, nu, eps, te_kind, fa, fm, two_zeta):
    """Sub-step length from offset at which the RK4 solution meets x = boundary.

    Newton on the RK4 map (its derivative in the step length is x' to O(h^4),
    so each iteration gains several digits), safeguarded by bisection.
    """
    lo, hi = 0.0, remaining
    g_lo = g_start
    s = remaining * g_start / (g_start - g_end)
    for _ in range(60):
        un, vn, e, de = _substep(u, v, region, offset, s, c0, s0, ce0, se0, p0, omega, nu,
                                 eps, te_kind, fa, fm, two_zeta)
        g = un - e - boundary
        if g == 0.0:
            return s
        if (g > 0.0) == (g_lo > 0.0):
            lo, g_lo = s, g
        else:
            hi = s
        slope = vn - de
        s_new = s - g / slope if slope != 0.0 else 0.5 * (lo + hi)
        if not (lo < s_new < hi):
            s_new = 0.5 * (lo + hi)
        if abs(s_new - s) <= 4e-16 * h or hi - lo <= 4e-16 * h:
            return s_new
        s = s_new
    return s


@njit(cache=True, nogil=True)
def advance(state, clock, coefficients, te_kind, steps_per_strobe, steps_per_mesh,
            n_steps, decimation, with_tangent, samples, strobes, float_stats, int_stats):
    """Integrate n_steps from the carried state; write samples, strobes and statistics.

    float_stats and int_stats are reset here; samples are taken at the end of
    every global step index divisible by decimation, strobes at every multiple
    of steps_per_strobe, so chunking never changes what is recorded.
    Returns a status code; int_stats[I_STEPS] says how many steps were done.
    """
    for i in range(N_FLOAT_STATS):
        float_stats[i] = 0.0
    for i in range(N_INT_STATS):
        int_stats[i] = 0
    if (n_steps < 0 or decimation < 1 or steps_per_strobe < 0 or steps_per_mesh < 1
            or (steps_per_strobe == 0 and not coefficients[C_STROBE_CYCLES] > 0.0)
            or samples.shape[0] < SAMPLE_ROWS or samples.shape[1] < n_steps // decimation + 1
            or strobes.shape[0] < STROBE_ROWS
            or strobes.shape[1] < strobe_capacity(n_steps, steps_per_strobe,
                                                  coefficients[C_STROBE_CYCLES])):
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

    u = state[S_U]
    v = state[S_V]
    tu = state[S_TANGENT_U]
    tv = state[S_TANGENT_V]
    log_growth = state[S_LOG_GROWTH]
    k = clock[K_STEP]
    region = clock[K_REGION]

    # sin/cos of Omega tau and nu tau at the step start from the step index alone
    # (see RESYNC_STEPS): a chunk replays at most RESYNC_STEPS - 1 rotations.
    ca = coefficients[C_ULTRASONIC_CYCLES]
    strobe_cycles = coefficients[C_STROBE_CYCLES]
    ch, sh = math.cos(0.5 * omega * h), math.sin(0.5 * omega * h)
    ceh, seh = math.cos(0.5 * nu * h), math.sin(0.5 * nu * h)
    k_sync = k - k % RESYNC_STEPS
    c, s = cos_sin_at(k_sync, ca)
    ce = math.cos(TWO_PI * ((k_sync % steps_per_mesh) / steps_per_mesh))
    se = math.sin(TWO_PI * ((k_sync % steps_per_mesh) / steps_per_mesh))
    for _ in range(k - k_sync):
        c, s = _rotate_twice(c, s, ch, sh)
        ce, se = _rotate_twice(ce, se, ceh, seh)
    mesh_step = k % steps_per_mesh
    to_sample = decimation - k % decimation
    to_strobe = steps_per_strobe - k % steps_per_strobe if steps_per_strobe > 0 else 0
    strobe_count, _ = cycle_phase(k, strobe_cycles)

    peak = 0.0
    sum_sq = 0.0
    min_x = math.inf
    max_x = -math.inf
    drive = 0
    back = 0
    n_samples = 0
    n_strobes = 0
    status = STATUS_OK
    done = 0
    eps_rate = eps * nu

    for _ in range(n_steps):
        cm, sm = _rotate(c, s, ch, sh)
        c1, s1 = _rotate(cm, sm, ch, sh)
        cem, sem = _rotate(ce, se, ceh, seh)
        ce1, se1 = _rotate(cem, sem, ceh, seh)
        p0 = mesh_step / steps_per_mesh
        if te_kind == TE_SINE:
            e0, e1, e2 = eps * se, eps * sem, eps * se1
            d0, d1, d2 = eps_rate * ce, eps_rate * cem, eps_rate * ce1
        elif te_kind == TE_PARABOLIC:
            shape, slope = te_shape(te_kind, p0)
            e0, d0 = eps * shape, eps * slope * nu / TWO_PI
            shape, slope = te_shape(te_kind, (mesh_step + 0.5) / steps_per_mesh)
            e1, d1 = eps * shape, eps * slope * nu / TWO_PI
            shape, slope = te_shape(te_kind, (mesh_step + 1.0) / steps_per_mesh)
            e2, d2 = eps * shape, eps * slope * nu / TWO_PI
        else:
            e0 = e1 = e2 = d0 = d1 = d2 = 0.0

        u_start, v_start, region_start = u, v, region
        un, vn = _rk4(u, v, region, h, s, sm, s1, e0, e1, e2, d0, d1, d2, fa, fm, two_zeta)
        if region_of(un - e2) == region:
            if with_tangent:
                tu, tv = _rk4_tangent(tu, tv, region, h, two_zeta)
        else:
            offset = 0.0
            for _crossing in range(MAX_CROSSINGS_PER_STEP):
                x_end = un - e2
                boundary = float(region) if region != 0 else (1.0 if x_end > 1.0 else -1.0)
                _, e_off, _ = _forcing_at(offset, c, s, ce, se, p0, omega, nu, eps, te_kind)
                length = _crossing_length(u, v, region, offset, h - offset, boundary,
                                          u - e_off - boundary, x_end - boundary, h, c, s, ce,
                                          se, p0, omega, nu, eps, te_kind, fa, fm, two_zeta)
                u, v, _, _ = _substep(u, v, region, offset, length, c, s, ce, se, p0, omega,
                                      nu, eps, te_kind, fa, fm, two_zeta)
                if with_tangent:
                    tu, tv = _rk4_tangent(tu, tv, region, length, two_zeta)
                offset += length
                region, drive, back = crossed(region, boundary, drive, back)
                rest = h - offset
                un, vn, _, _ = _substep(u, v, region, offset, rest, c, s, ce, se, p0, omega,
                                        nu, eps, te_kind, fa, fm, two_zeta)
                if region_of(un - e2) == region or rest <= 0.0:
                    break
            if with_tangent:
                tu, tv = _rk4_tangent(tu, tv, region, h - offset, two_zeta)
        if not (abs(un) < 1e150 and abs(vn) < 1e150):
            status = STATUS_NONFINITE
            break
        if steps_per_strobe == 0:
            next_count, _ = cycle_phase(k + 1, strobe_cycles)
            if next_count > strobe_count:
                # a strobe inside the step: cubic Hermite interpolation of u and u'
                # (u is smooth within a step), as accurate as the step itself
                _, frac = cycle_phase(k, strobe_cycles)
                t = min(1.0, max(0.0, (1.0 - frac) / strobe_cycles))
                a0 = _accel(u_start, v_start, region_start, s, e0, d0, fa, fm, two_zeta)
                a1 = _accel(un, vn, region, s1, e2, d2, fa, fm, two_zeta)
                w00 = (1.0 + 2.0 * t) * (1.0 - t) * (1.0 - t)
                w10 = t * (1.0 - t) * (1.0 - t) * h
                w01 = t * t * (3.0 - 2.0 * t)
                w11 = t * t * (t - 1.0) * h
                ui = w00 * u_start + w10 * v_start + w01 * un + w11 * vn
                vi = w00 * v_start + w10 * a0 + w01 * vn + w11 * a1
                _, ei, di = _forcing_at(t * h, c, s, ce, se, p0, omega, nu, eps, te_kind)
                record_strobe(strobes, n_strobes, next_count / strobe_cycles * h / w_n, ui - ei,
                              vi - di)
                n_strobes += 1
                if with_tangent:
                    tu, tv, log_growth = renormalised(tu, tv, log_growth)
            strobe_count = next_count
        u, v = un, vn
        k += 1
        done += 1
        if k % RESYNC_STEPS == 0:
            c, s = cos_sin_at(k, ca)
        else:
            c, s = c1, s1
        mesh_step += 1
        if mesh_step == steps_per_mesh:
            mesh_step = 0
        if k % RESYNC_STEPS == 0:
            ce = math.cos(TWO_PI * (mesh_step / steps_per_mesh))
            se = math.sin(TWO_PI * (mesh_step / steps_per_mesh))
        else:
            ce, se = ce1, se1

        x = u - e2
        x_dot = v - d2
        w = two_zeta * x_dot + (0.0 if region == 0 else x - region)
        peak = max(peak, abs(w))
        sum_sq += w * w
        min_x = min(min_x, x)
        max_x = max(max_x, x)

        to_sample -= 1
        if to_sample == 0:
            to_sample = decimation
            record_sample(samples, n_samples, x, x_dot, w)
            n_samples += 1
        if steps_per_strobe > 0:
            to_strobe -= 1
            if to_strobe == 0:
                to_strobe = steps_per_strobe
                record_strobe(strobes, n_strobes, k * h / w_n, x, x_dot)
                n_strobes += 1
                if with_tangent:
                    tu, tv, log_growth = renormalised(tu, tv, log_growth)

    write_back(state, clock, float_stats, int_stats, u, v, tu, tv, log_growth, k, region,
               (peak, sum_sq, min_x, max_x), (drive, back, n_samples, n_strobes, done))
    return status


@njit(cache=True)
def transmission_error(te_kind, mesh_phase, out_shape, out_slope):
    """Vectorised te_shape for Python callers (plots, tests, the rig model)."""
    for i in range(mesh_phase.shape[0]):
        out_shape[i], out_slope[i] = te_shape(te_kind, mesh_phase[i] - math.floor(mesh_phase[i]))


@njit(cache=True)
def strobe_capacity(n_steps, steps_per_strobe, strobe_cycles):
    """Strobes n_steps can hold: on steps every steps_per_strobe, else strobe_cycles per step."""
    if steps_per_strobe > 0:
        return n_steps // steps_per_strobe + 1
    return int(n_steps * strobe_cycles) + 2


def new_buffers(n_steps: int, decimation: int, steps_per_strobe: int,
                strobe_cycles: float = 0.0, samples: np.ndarray | None = None,
                int_slots: int = N_INT_STATS) -> tuple[np.ndarray, ...]:
    """Output buffers sized for one call of advance() (or of the exact kernel, whose counters
    take more int_slots); samples, if given, is a buffer of at least that size to reuse."""
    return (np.empty((SAMPLE_ROWS, n_steps // decimation + 1)) if samples is None else samples,
            np.empty((STROBE_ROWS, strobe_capacity(n_steps, steps_per_strobe, strobe_cycles))),
            np.zeros(N_FLOAT_STATS), np.zeros(int_slots, dtype=np.int64))
