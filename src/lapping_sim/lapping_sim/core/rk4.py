"""Compiled RK4 kernel for the non-dimensional lapping-force equation: the independent
cross-check of the exact kernel (core.exact).

The kernel integrates the displacement form of the paper's equation. With
u = x + e/b (the kinematic relative displacement r1 th1 - r2 th2 over b),

    u'' + 2 zeta (u' - eps') + f(u - eps) = Fm + Fa sin(Omega tau),   eps = e/b,

so only e and e' enter; a parabolic TE, whose e'' holds Dirac impulses at the tooth-pair
junctions, integrates exactly. Where e is smooth this equals the paper's
x'' + 2 zeta x' + f(x) = Fm + Fa sin(Omega tau) - e''/(b w_n^2).

Fixed-step RK4 (Hairer, Norsett and Wanner, Solving Ordinary Differential Equations I,
II.1), except that a step crossing a backlash boundary |x| = 1 is split at the crossing,
located to round-off by Newton on the RK4 map, and each piece uses the smooth branch of f
on its side: the method stays fourth order through impacts. The vector field is
continuous across the boundary, so the tangent dynamics need no saltation there.

The step grid puts the tooth-pair junctions on step boundaries; strobes fall on them too
(steps_per_strobe > 0) or, for a section off the grid (the ultrasonic period), are
interpolated inside their step by cubic Hermite in u and u'. The forcing phases come from
the step index alone: sin and cos exactly every RESYNC_STEPS steps, rotated in between.
Slots, status codes and the step's bookkeeping are kernel_interface's.
"""

from __future__ import annotations

import math

from numba import njit

from lapping_sim.core.kernel_interface import (
    C_EPS,
    C_FA,
    C_FM,
    C_NU,
    C_OMEGA,
    C_STEP,
    C_STROBE_CYCLES,
    C_ULTRASONIC_CYCLES,
    C_WN,
    C_ZETA,
    I_BACK_IMPACTS,
    I_DRIVE_IMPACTS,
    N_INT_STATS,
    STATUS_BAD_ARGUMENT,
    STATUS_NONFINITE,
    STATUS_OK,
    TE_PARABOLIC,
    TE_SINE,
    TWO_PI,
    Cadence,
    Recording,
    Tangent,
    buffers_fit,
    clear_statistics,
    close_step,
    cos_sin_at,
    crossed,
    cycle_phase,
    end_of_call,
    finite,
    record_strobe,
    region_of,
    renormalised,
    start_of_call,
    strobe_capacity,
)

MAX_CROSSINGS_PER_STEP = 8
# Phases are exact every RESYNC_STEPS steps and rotated in between: round-off stays near
# 1e-15, and a chunk starting anywhere replays fewer than RESYNC_STEPS rotations.
RESYNC_STEPS = 32


@njit(cache=True, inline='always')
def te_shape(kind, phase):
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
def _acceleration(u, v, region, fs, e, de, forces):
    """u'' at (u, u') in region, with sin(Omega tau) = fs and eps, eps' = e, de there;
    forces: (Fa, Fm, 2 zeta)."""
    fa, fm, two_zeta = forces
    x = u - e
    if region == 0:
        return fm + fa * fs - two_zeta * (v - de)
    return fm + fa * fs - two_zeta * (v - de) - (x - region)


@njit(cache=True, inline='always')
def _rk4(u, v, region, h, stages, forces):
    """One classical RK4 step; stages: the forcing (sin(Omega tau), eps, eps') at the
    step's start, middle and end as (f0, f1, f2, e0, e1, e2, d0, d1, d2)."""
    f0, f1, f2, e0, e1, e2, d0, d1, d2 = stages
    half = 0.5 * h
    a1 = _acceleration(u, v, region, f0, e0, d0, forces)
    u2 = u + half * v
    v2 = v + half * a1
    a2 = _acceleration(u2, v2, region, f1, e1, d1, forces)
    u3 = u + half * v2
    v3 = v + half * a2
    a3 = _acceleration(u3, v3, region, f1, e1, d1, forces)
    u4 = u + h * v3
    v4 = v + h * a3
    a4 = _acceleration(u4, v4, region, f2, e2, d2, forces)
    return (u + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4),
            v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4))


@njit(cache=True, inline='always')
def _rk4_tangent(tangent, region, h, two_zeta):
    """RK4 on the variational equation tu'' + 2 zeta tu' + f'(x) tu = 0."""
    tu, tv = tangent.u, tangent.v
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
    return Tangent(tu + h / 6.0 * (tv + 2.0 * v2 + 2.0 * v3 + v4),
                   tv + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4), tangent.log_growth)


@njit(cache=True, inline='always')
def _rotate(c, s, ch, sh):
    """(cos, sin) of an angle advanced by the angle whose (cos, sin) is (ch, sh)."""
    return c * ch - s * sh, s * ch + c * sh


@njit(cache=True, inline='always')
def _rotate_twice(c, s, ch, sh):
    cm, sm = _rotate(c, s, ch, sh)
    return _rotate(cm, sm, ch, sh)


@njit(cache=True, inline='always')
def _forcing_at(offset, start, shape):
    """sin(Omega tau), eps and eps' at offset from a step start, directly (split steps).
    start: the phases there (cos, sin of Omega tau and of nu tau, and the mesh phase in
    cycles); shape: (Omega, nu, eps, te_kind)."""
    c0, s0, ce0, se0, mesh_phase0 = start
    omega, nu, eps, te_kind = shape
    fs = s0 * math.cos(omega * offset) + c0 * math.sin(omega * offset)
    if te_kind == TE_SINE:
        cn = math.cos(nu * offset)
        sn = math.sin(nu * offset)
        return fs, eps * (se0 * cn + ce0 * sn), eps * nu * (ce0 * cn - se0 * sn)
    te, slope = te_shape(te_kind, mesh_phase0 + offset * nu / TWO_PI)
    return fs, eps * te, eps * slope * nu / TWO_PI


@njit(cache=True, inline='always')
def _substep(u, v, region, offset, length, start, shape, forces):
    """RK4 over [offset, offset + length] of a step, the forcing taken directly; also eps
    and eps' at its end."""
    f0, e0, d0 = _forcing_at(offset, start, shape)
    f1, e1, d1 = _forcing_at(offset + 0.5 * length, start, shape)
    f2, e2, d2 = _forcing_at(offset + length, start, shape)
    un, vn = _rk4(u, v, region, length, (f0, f1, f2, e0, e1, e2, d0, d1, d2), forces)
    return un, vn, e2, d2


@njit(cache=True)
def _crossing_length(u, v, region, offset, boundary, ends, h, start, shape, forces):
    """Sub-step length from offset at which the RK4 solution meets x = boundary; ends: the
    distance to it at offset and at the step's end (of opposite signs).

    Newton on the RK4 map (its derivative in the step length is x' to O(h^4), so each
    iteration gains several digits), safeguarded by bisection.
    """
    g_start, g_end = ends
    lo, hi = 0.0, h - offset
    g_lo = g_start
    s = (h - offset) * g_start / (g_start - g_end)
    for _ in range(60):
        un, vn, e, de = _substep(u, v, region, offset, s, start, shape, forces)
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


@njit(cache=True, inline='always')
def _stage_forcing(te_kind, mesh_step, steps_per_mesh, phases, rotated, shape):
    """(f0, f1, f2, e0, e1, e2, d0, d1, d2): sin(Omega tau), eps and eps' at the start,
    middle and end of a step. phases: (c, s, ce, se) at its start; rotated: the same at
    its middle and end, (cm, sm, c1, s1, cem, sem, ce1, se1); a parabolic TE from the
    step's place in its mesh cycle."""
    _, s, ce, se = phases
    _, sm, _, s1, cem, sem, ce1, se1 = rotated
    _, nu, eps, _ = shape
    if te_kind == TE_SINE:
        eps_rate = eps * nu
        return (s, sm, s1, eps * se, eps * sem, eps * se1,
                eps_rate * ce, eps_rate * cem, eps_rate * ce1)
    if te_kind == TE_PARABOLIC:
        te, slope = te_shape(te_kind, mesh_step / steps_per_mesh)
        e0, d0 = eps * te, eps * slope * nu / TWO_PI
        te, slope = te_shape(te_kind, (mesh_step + 0.5) / steps_per_mesh)
        e1, d1 = eps * te, eps * slope * nu / TWO_PI
        te, slope = te_shape(te_kind, (mesh_step + 1.0) / steps_per_mesh)
        return s, sm, s1, e0, e1, eps * te, d0, d1, eps * slope * nu / TWO_PI
    return s, sm, s1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0


@njit(cache=True, inline='always')
def _step(u, v, region, tangent, stages, start, constants, with_tangent):
    """One step from (u, u') in region: RK4 over the whole step, split at each crossing of
    a boundary into pieces each on its own side. constants: (h, shape, forces). Returns
    (u, u') at its end, the region, the tangent, and the impacts (drive, back) it made."""
    h, shape, forces = constants
    two_zeta = forces[2]
    e2 = stages[5]
    un, vn = _rk4(u, v, region, h, stages, forces)
    drive = back = 0
    if region_of(un - e2) == region:
        if with_tangent:
            tangent = _rk4_tangent(tangent, region, h, two_zeta)
        return un, vn, region, tangent, drive, back
    offset = 0.0
    for _ in range(MAX_CROSSINGS_PER_STEP):
        x_end = un - e2
        boundary = float(region) if region != 0 else (1.0 if x_end > 1.0 else -1.0)
        _, e_offset, _ = _forcing_at(offset, start, shape)
        length = _crossing_length(u, v, region, offset, boundary,
                                  (u - e_offset - boundary, x_end - boundary), h, start, shape,
                                  forces)
        u, v, _, _ = _substep(u, v, region, offset, length, start, shape, forces)
        if with_tangent:
            tangent = _rk4_tangent(tangent, region, length, two_zeta)
        offset += length
        region, drive, back = crossed(region, boundary, drive, back)
        rest = h - offset
        un, vn, _, _ = _substep(u, v, region, offset, rest, start, shape, forces)
        if region_of(un - e2) == region or rest <= 0.0:
            break
    if with_tangent:
        tangent = _rk4_tangent(tangent, region, h - offset, two_zeta)
    return un, vn, region, tangent, drive, back


@njit(cache=True, inline='always')
def _strobe_inside(k, strobe_cycles, ends, stages, start, constants, w_n):
    """A strobe inside step k (strobes off the step grid): where it falls, and (u, u')
    there by cubic Hermite interpolation (u is smooth within a step, so this is as
    accurate as the step) less eps and eps' there: (t, x, x'), t in s."""
    h, shape, forces = constants
    u_start, v_start, region_start, un, vn, region = ends
    f0, _, f2, e0, _, e2, d0, _, d2 = stages
    next_count, _ = cycle_phase(k + 1, strobe_cycles)
    _, frac = cycle_phase(k, strobe_cycles)
    t = min(1.0, max(0.0, (1.0 - frac) / strobe_cycles))
    a0 = _acceleration(u_start, v_start, region_start, f0, e0, d0, forces)
    a1 = _acceleration(un, vn, region, f2, e2, d2, forces)
    w00 = (1.0 + 2.0 * t) * (1.0 - t) * (1.0 - t)
    w10 = t * (1.0 - t) * (1.0 - t) * h
    w01 = t * t * (3.0 - 2.0 * t)
    w11 = t * t * (t - 1.0) * h
    ui = w00 * u_start + w10 * v_start + w01 * un + w11 * vn
    vi = w00 * v_start + w10 * a0 + w01 * vn + w11 * a1
    _, ei, di = _forcing_at(t * h, start, shape)
    return next_count / strobe_cycles * h / w_n, ui - ei, vi - di


@njit(cache=True, inline='always')
def _phases_after(k, mesh_step, steps_per_mesh, rotated, cycles_a):
    """The phases (c, s, ce, se) at the start of step k, which follows the step whose
    rotated phases these are; exact every RESYNC_STEPS steps."""
    _, _, c1, s1, _, _, ce1, se1 = rotated
    if k % RESYNC_STEPS == 0:
        c, s = cos_sin_at(k, cycles_a)
        return (c, s, math.cos(TWO_PI * (mesh_step / steps_per_mesh)),
                math.sin(TWO_PI * (mesh_step / steps_per_mesh)))
    return c1, s1, ce1, se1


@njit(cache=True, inline='always')
def _phases_from_index(k, steps_per_mesh, cycles_a, half_turns):
    """The phases (c, s, ce, se) at step k from the index alone: exact at the last multiple
    of RESYNC_STEPS, then rotated by half steps (half_turns: (ch, sh, ceh, seh))."""
    ch, sh, ceh, seh = half_turns
    k_sync = k - k % RESYNC_STEPS
    c, s = cos_sin_at(k_sync, cycles_a)
    ce = math.cos(TWO_PI * ((k_sync % steps_per_mesh) / steps_per_mesh))
    se = math.sin(TWO_PI * ((k_sync % steps_per_mesh) / steps_per_mesh))
    for _ in range(k - k_sync):
        c, s = _rotate_twice(c, s, ch, sh)
        ce, se = _rotate_twice(ce, se, ceh, seh)
    return c, s, ce, se


@njit(cache=True, nogil=True)
def advance(state, clock, coefficients, layout, n_steps, decimation, with_tangent, buffers):
    """Integrate n_steps from the carried state; calling convention and outputs as
    kernel_interface says. Returns a status code; int_stats[I_STEPS] says how many steps
    were done."""
    te_kind, steps_per_strobe, steps_per_mesh = layout
    samples, strobes, _, int_stats = buffers
    strobe_cycles = coefficients[C_STROBE_CYCLES]
    clear_statistics(buffers)
    if (steps_per_strobe < 0 or steps_per_mesh < 1
            or (steps_per_strobe == 0 and not strobe_cycles > 0.0)
            or not buffers_fit(buffers, n_steps, decimation,
                               strobe_capacity(n_steps, steps_per_strobe, strobe_cycles),
                               N_INT_STATS)):
        return STATUS_BAD_ARGUMENT
    u, v, tangent, k, region, recording, statistics = start_of_call(state, clock, decimation,
                                                                    steps_per_strobe)
    h, omega, nu = coefficients[C_STEP], coefficients[C_OMEGA], coefficients[C_NU]
    shape = (omega, nu, coefficients[C_EPS], te_kind)
    forces = (coefficients[C_FA], coefficients[C_FM], 2.0 * coefficients[C_ZETA])
    constants = (h, shape, forces)
    cadence = Cadence(decimation, steps_per_strobe, h, coefficients[C_WN])
    cycles_a = coefficients[C_ULTRASONIC_CYCLES]
    ch, sh = math.cos(0.5 * omega * h), math.sin(0.5 * omega * h)
    ceh, seh = math.cos(0.5 * nu * h), math.sin(0.5 * nu * h)
    phases = _phases_from_index(k, steps_per_mesh, cycles_a, (ch, sh, ceh, seh))
    mesh_step = k % steps_per_mesh
    strobe_count, _ = cycle_phase(k, strobe_cycles)
    status = STATUS_OK
    done = drive = back = 0
    for _ in range(n_steps):
        c, s, ce, se = phases
        cm, sm = _rotate(c, s, ch, sh)
        c1, s1 = _rotate(cm, sm, ch, sh)
        cem, sem = _rotate(ce, se, ceh, seh)
        ce1, se1 = _rotate(cem, sem, ceh, seh)
        rotated = (cm, sm, c1, s1, cem, sem, ce1, se1)
        stages = _stage_forcing(te_kind, mesh_step, steps_per_mesh, phases, rotated, shape)
        start = (c, s, ce, se, mesh_step / steps_per_mesh)
        un, vn, region_end, tangent, new_drive, new_back = _step(
            u, v, region, tangent, stages, start, constants, with_tangent)
        drive, back = drive + new_drive, back + new_back
        if not finite(un, vn):
            region = region_end
            status = STATUS_NONFINITE
            break
        if steps_per_strobe == 0:
            next_count, _ = cycle_phase(k + 1, strobe_cycles)
            if next_count > strobe_count:
                t, xi, vi = _strobe_inside(k, strobe_cycles, (u, v, region, un, vn, region_end),
                                           stages, start, constants, cadence.w_n)
                record_strobe(strobes, recording.strobes, t, xi, vi)
                recording = Recording(recording.samples, recording.strobes + 1,
                                      recording.to_sample, recording.to_strobe)
                if with_tangent:
                    tangent = renormalised(tangent)
            strobe_count = next_count
        u, v, region = un, vn, region_end
        k += 1
        done += 1
        mesh_step = 0 if mesh_step + 1 == steps_per_mesh else mesh_step + 1
        phases = _phases_after(k, mesh_step, steps_per_mesh, rotated, cycles_a)
        x, x_dot = u - stages[5], v - stages[8]
        w = forces[2] * x_dot + (0.0 if region == 0 else x - region)
        statistics, recording, tangent = close_step(k, x, x_dot, w, statistics, recording,
                                                    tangent, with_tangent, cadence, samples,
                                                    strobes)
    int_stats[I_DRIVE_IMPACTS], int_stats[I_BACK_IMPACTS] = drive, back
    end_of_call(state, clock, buffers, (u, v, tangent, k, region), statistics, recording, done)
    return status


@njit(cache=True)
def transmission_error(te_kind, mesh_phase, out_shape, out_slope):
    """te_shape over an array of mesh phases, for Python callers (plots, tests, the rig model)."""
    for i in range(mesh_phase.shape[0]):
        out_shape[i], out_slope[i] = te_shape(te_kind, mesh_phase[i] - math.floor(mesh_phase[i]))
