"""What the exact kernel's phases share over one call: its constants and tables, set up
once from the coefficient array, and the slots of its own work counters."""

from __future__ import annotations

from collections import namedtuple
import math

from numba import njit

from lapping_sim.core.exact.closed_form import Forcing, node_table, region_table, whole_step_rows
from lapping_sim.core.kernel_interface import (
    C_EPS,
    C_FA,
    C_FM,
    C_MESH_CYCLES,
    C_NU,
    C_OMEGA,
    C_STEP,
    C_ULTRASONIC_CYCLES,
    C_WN,
    C_ZETA,
    N_INT_STATS,
    TE_PARABOLIC,
    TE_SINE,
    TWO_PI,
    Cadence,
)

# Counters of the kernel's work (int_stats slots after kernel_interface's).
I_EVALUATIONS = N_INT_STATS       # evaluations at a partial length (halvings, Halley, extremes)
I_CROSSINGS = N_INT_STATS + 1     # crossings located
I_SLOW_STEPS = N_INT_STATS + 2    # steps off the fast path
I_SEARCHES = N_INT_STATS + 3      # segments whose interior extremum (of x, of W) was searched
I_SETTLED_STEPS = N_INT_STATS + 4  # steps taken in settled runs
N_EXACT_INT_STATS = N_INT_STATS + 5

NO_REGION = 2   # settled in no contact

# The bounds of the fast path's certificates: sqrt(1 + (2 zeta)^2), which bounds a contact's
# homogeneous |x''| by its (x, x') norm, its square, the dip h^2 / 8 per unit bound on
# |x''| over a step, and its inverse.
Bounds = namedtuple('Bounds', ('contact_gain', 'gain_squared', 'dip_per_bound', 'inverse_dip'))
# A call's constants: the equation's (Forcing), the step h, the phases' rotation over a step
# and cycles per step (ultrasonic, mesh), when samples and strobes are due (Cadence), the
# mesh cycle in steps (0: junctions off the grid), whether the TE is parabolic and its x'
# jump at a junction, whether the tangent is carried, and the fast path's Bounds.
Call = namedtuple('Call', ('forcing', 'h', 'rotation', 'cycles', 'cadence', 'steps_per_mesh',
                           'parabolic', 'junction_jump', 'with_tangent', 'bounds'))


@njit(cache=True, inline='always')
def set_up(coefficients, layout, decimation, with_tangent):
    """The Call of a call (layout: te_kind, steps_per_strobe, steps_per_mesh) and its
    tables: the per-region constants (closed_form.R_*), the whole-step rows and the node
    table."""
    te_kind, steps_per_strobe, steps_per_mesh = layout
    h, omega, nu, zeta = (coefficients[C_STEP], coefficients[C_OMEGA], coefficients[C_NU],
                          coefficients[C_ZETA])
    eps = coefficients[C_EPS]
    two_zeta = 2.0 * zeta
    sine = te_kind == TE_SINE
    parabolic = te_kind == TE_PARABOLIC
    damped = math.sqrt(max(0.0, 1.0 - zeta * zeta))
    nodes = node_table(h, zeta, damped, omega, nu)
    forcing = Forcing(zeta, damped, two_zeta, omega, nu, coefficients[C_FA],
                      eps * nu * nu if sine else 0.0, (nodes.shape[0] - 1) / h)
    curvature = 16.0 * eps * (nu / TWO_PI) ** 2 if parabolic else 0.0
    contact_gain = math.sqrt(1.0 + two_zeta * two_zeta)
    dip = 0.125 * h * h
    rotation = (math.cos(omega * h), math.sin(omega * h), math.cos(nu * h), math.sin(nu * h))
    call = Call(forcing, h, rotation,
                (coefficients[C_ULTRASONIC_CYCLES], coefficients[C_MESH_CYCLES]),
                Cadence(decimation, steps_per_strobe, h, coefficients[C_WN]), steps_per_mesh,
                parabolic, -16.0 * eps * nu / TWO_PI, with_tangent,
                Bounds(contact_gain, contact_gain * contact_gain, dip, 1.0 / dip))
    regions = region_table(forcing, coefficients[C_FM], curvature, sine)
    return call, regions, whole_step_rows(regions, forcing, h, rotation), nodes
