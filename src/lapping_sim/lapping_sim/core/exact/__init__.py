"""The exact kernel: the rig's motion in closed form between impacts, to round-off.

The method
----------
In each region (drive contact x > 1, gap -1 <= x <= 1, back contact x < -1) the equation
in the deflection x = delta / b is linear with constant coefficients,

    x'' + 2 zeta x' + kappa x = C + Fa sin(Omega tau) + te_force sin(nu tau),

kappa = 1 in contact (C = Fm + region), 0 in the gap (C = Fm); the harmonic of nu is the
sine TE's -eps''. A parabolic TE has a constant -eps'' = 16 eps (nu / 2 pi)^2 within each
mesh cycle (added to C), and at each tooth-pair junction x' jumps by -16 eps nu / (2 pi)
(u' = x' + eps' is continuous): a forced split of the step.

1. A step maps the state by the region's homogeneous transition plus the particular
   solutions of the harmonics and of the constant (closed_form). A whole step is one
   precomputed row per output; partial lengths need no exp, sin or cos (node tables and
   short series). The forcing phases come from the step index alone, so cutting a run
   into chunks changes nothing, bit for bit.
2. Most steps take the fast path (advance.fast_step): whole, certified to stay in their
   region by a bound on |x''| (the homogeneous part only decays), with no extremum inside
   that could count. A settled contact runs on in settled.settled_run.
3. Any other step (slow_step) goes segment by segment, one per region: a crossing, even
   one whose ends lie on one side (grazing), is certified by bounds on |x''| and |x^(3)|
   over intervals halved until decided, and located to round-off by Halley's iteration,
   its last step replaced by the root of the degree-6 Taylor polynomial there once a bound
   on |x^(7)| allows (crossings); the step resumes in the new region.
4. Per-chunk peak |W| and extremes of x are exact to EXTREME_TOLERANCE: interior extrema
   are screened by a bound on |x''|, the cubic Hermite through the segment's ends and the
   septic Hermite through their first three derivatives, each within its remainder, and
   searched only where they could count (extremes). The sum of W^2 (RMS) is taken at step
   ends.
5. The tangent vector (a finite-time Lyapunov exponent) is mapped by the same transitions:
   the vector field is continuous at |x| = 1, so no saltation.

Which function does which part
-------------------------------
advance.advance_exact   checks the call, sets it up and owns its tables
advance._steps          the loop: phases of the step, junctions, fast or slow, its end
call.set_up             the call's constants (Call) and tables, once per call
closed_form             region_table, transition(_at), node_table, phases_on/at,
                        segment_from, state_at, derivatives, whole_step_rows, whole_step
advance.fast_step       the certificate of the common step
settled.settled_run     runs of whole steps in a settled contact
slow_step.slow_step     pieces and segments of a step: _segment_end, _segment_bounds,
                        _segment_turns, the crossing
crossings               region_verdict (certify), first_crossing (halve), locate
                        (Halley), taylor_root, at_root
extremes                cubic_screen, septic_screen, search_extremes (Halley on the slope)
kernel_interface        what both kernels share: slots, phases from the index, close_step

Glossary
--------
x, v (x')     deflection / b and its rate in tau = w_n t
h             the step in tau
W             the force / (k_m b): 2 zeta x' + (x - region) in contact, 2 zeta x' in the gap
region        -1 back contact, 0 gap, +1 drive contact; ri = region + 1 indexes tables
ca, sa        cos and sin of the ultrasonic phase Omega tau; ce, se: of the mesh phase nu tau
phases        (ca, sa, ce, se); step_phases: at a step's start and end
a_sin, a_cos  the particular solution's coefficients of sin and cos of Omega tau;
e_sin, e_cos  of nu tau (closed_form.R_A_SIN ...)
C, constant   the region's constant force (R_CONSTANT)
forced_n      sum over the harmonics of w^n |H|: bounds the particular part's n-th
              derivative (R_FORCED2 ...)
dx, dv        a segment's start state less the particular solution there
x2_bound      bound on |x''| over a segment (and x3_bound on |x^(3)|, m4, m5 on the 4th
              and 5th: the cubic Hermite's remainder; x7_bound, the Taylor root's; m8, m9
              the septic's)
curvature     a contact's homogeneous x'' and x^(3) at a segment's start (hom2, hom3); in
              the gap the bound on its x'' and 0
septic        the Hermite polynomial of degree 7 through a function and its first three
              derivatives at both ends of an interval
settled_in    the contact certified to hold for the rest of the call (NO_REGION: none)
w_rate        W' at a step's start (known after a fast contact step)

References: Coddington and Levinson, Theory of Ordinary Differential Equations (linear
systems with constant coefficients); Traub, Iterative Methods for the Solution of
Equations (Halley's method); Burden and Faires, Numerical Analysis (Hermite
interpolation and its remainder); Dekker, A floating-point technique for extending the
available precision, Numer. Math. 18 (1971) (the exact product behind the phases).

Conventions as kernel_interface; no FMA contraction: one expression at two places in the
code (a fast and a slow step, a run and the loop) must round alike, or chunking would
change the trajectory in the last bit.
"""

from lapping_sim.core.exact.advance import advance_exact
from lapping_sim.core.exact.call import (
                                         I_CROSSINGS,
                                         I_EVALUATIONS,
                                         I_SEARCHES,
                                         I_SETTLED_STEPS,
                                         I_SLOW_STEPS,
                                         N_EXACT_INT_STATS,
)
from lapping_sim.core.exact.closed_form import NODE_RHO, node_table
from lapping_sim.core.exact.extremes import EXTREME_TOLERANCE

__all__ = ['EXTREME_TOLERANCE', 'I_CROSSINGS', 'I_EVALUATIONS', 'I_SEARCHES', 'I_SETTLED_STEPS',
           'I_SLOW_STEPS', 'NODE_RHO', 'N_EXACT_INT_STATS', 'advance_exact', 'node_table']
