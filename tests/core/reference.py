"""Independent reference solutions with scipy, written from the paper's equations.

They share no code with the kernel: the TE, the backlash function and the
two-body model are written out again here, and every backlash crossing and
TE junction restarts DOP853 so that each segment is smooth.
"""

import numpy as np
from scipy.integrate import solve_ivp

RTOL = 1e-12


def te(kind, amplitude, frequency, t):
    """e(t) and de/dt in SI, for a mesh frequency in Hz."""
    if kind == 'none':
        return 0.0 * t, 0.0 * t
    if kind == 'sine':
        w = 2 * np.pi * frequency
        return amplitude * np.sin(w * t), amplitude * w * np.cos(w * t)
    phase = (t * frequency) % 1.0
    return amplitude * (1 - 8 * (phase - 0.5) ** 2), -16 * amplitude * (phase - 0.5) * frequency


def backlash(delta, b, side):
    """f(delta) on a fixed side of the dead zone (side = +1, 0, -1)."""
    return 0.0 if side == 0 else delta - side * b


def side_of(value, b):
    return 1 if value > b else (-1 if value < -b else 0)


def _segmented(rhs, y0, t_end, deflection, b, junctions, atol):
    """Integrate with restarts at backlash crossings and at TE junctions."""
    t, y, side = 0.0, np.asarray(y0, float), side_of(deflection(0.0, y0), b)
    pieces, impacts = [], {1: 0, -1: 0}

    def boundary_event(boundary, direction):
        """A terminal event where the deflection reaches boundary * b, in direction."""
        def event(tt, yy, *_):   # solve_ivp passes the rhs's args to events too
            return deflection(tt, yy) - boundary * b
        event.terminal, event.direction = True, direction
        return event

    for stop in [j for j in junctions if 0 < j < t_end] + [t_end]:
        while t < stop:
            # Only the exits of the current side, with their direction, so that a
            # restart sitting on a boundary does not fire again at once.
            exits = [(1, 1), (-1, -1)] if side == 0 else [(side, -side)]
            events = [boundary_event(boundary, direction) for boundary, direction in exits]
            sol = solve_ivp(rhs, (t, stop), y, args=(side,), method='DOP853',
                            rtol=RTOL, atol=atol, events=events, dense_output=True)
            if sol.status == 1:
                # the state at an event comes from the dense interpolant (less accurate
                # than a step's end): integrate to the event time again, without events
                fired = next(i for i, times in enumerate(sol.t_events) if len(times))
                sol = solve_ivp(rhs, (t, sol.t[-1]), y, args=(side,), method='DOP853',
                                rtol=RTOL, atol=atol, dense_output=True)
                side = exits[fired][0] if side == 0 else 0
                if side:
                    impacts[side] += 1
            pieces.append(sol)
            t, y = sol.t[-1], sol.y[:, -1]
    return pieces, impacts


def reduced(params, derived, amplitude, t_end, x0, xdot0):
    """The paper's reduced equation in SI, delta(t), as a dense callable."""
    b, k, c = params.backlash, params.mesh_stiffness, derived.mesh_damping
    m, fm = derived.equivalent_mass, derived.equivalent_force
    fa = amplitude * derived.ultrasonic_force_per_torque * b * k
    wa = 2 * np.pi * params.ultrasonic_frequency

    def rhs(t, y, side):
        q, qd = y  # q = delta + e, the kinematic relative displacement
        e, ed = te(params.te_kind, params.te_amplitude, params.mesh_frequency, t)
        delta, ddelta = q - e, qd - ed
        return [qd, (fm + fa * np.sin(wa * t) - c * ddelta - k * backlash(delta, b, side)) / m]

    def deflection(t, y):
        return y[0] - te(params.te_kind, params.te_amplitude, params.mesh_frequency, t)[0]

    e0, ed0 = te(params.te_kind, params.te_amplitude, params.mesh_frequency, 0.0)
    y0 = [x0 * b + e0, xdot0 * b * derived.natural_angular_frequency + ed0]
    w_n = derived.natural_angular_frequency
    return _dense(rhs, y0, t_end, deflection, b, params, [1e-13 * b, 1e-13 * b * w_n])


def two_body(params, derived, amplitude, t_end, x0, xdot0):
    """theta1, theta2 of the paper's two equations of motion; returns delta(t) callable."""
    b, k, c = params.backlash, params.mesh_stiffness, derived.mesh_damping
    r1, r2, j1, j2 = params.r1, params.r2, params.j1, params.j2
    tm, tl = params.mean_torque, params.mean_torque * r2 / r1
    wa = 2 * np.pi * params.ultrasonic_frequency

    def delta_of(t, y):
        e, ed = te(params.te_kind, params.te_amplitude, params.mesh_frequency, t)
        return r1 * y[0] - r2 * y[1] - e, r1 * y[2] - r2 * y[3] - ed

    def rhs(t, y, side):
        delta, ddelta = delta_of(t, y)
        w = c * ddelta + k * backlash(delta, b, side)
        return [y[2], y[3], (tm + amplitude * np.sin(wa * t) - r1 * w) / j1, (-tl + r2 * w) / j2]

    e0, ed0 = te(params.te_kind, params.te_amplitude, params.mesh_frequency, 0.0)
    w_n = derived.natural_angular_frequency
    y0 = [(x0 * b + e0) / r1, 0.0, (xdot0 * b * w_n + ed0) / r1, 0.0]
    return _dense(rhs, y0, t_end, lambda t, y: delta_of(t, y)[0], b, params,
                  np.array([1, 1, w_n, w_n]) * 1e-13 * b / r1, component=delta_of)


def _dense(rhs, y0, t_end, deflection, b, params, atol, component=None):
    junctions = (list(np.arange(1, int(t_end * params.mesh_frequency) + 1) / params.mesh_frequency)
                 if params.te_kind == 'parabolic' else [])
    pieces, impacts = _segmented(rhs, y0, t_end, deflection, b, junctions, atol)

    def delta(t):
        t = np.atleast_1d(t)
        out = np.empty_like(t)
        for i, ti in enumerate(t):
            piece = next(p for p in pieces if p.t[0] <= ti <= p.t[-1])
            y = piece.sol(ti)
            out[i] = component(ti, y)[0] if component else deflection(ti, y)
        return out
    delta.drive_impacts, delta.back_impacts = impacts[1], impacts[-1]   # entries into contact
    return delta
