"""What the compiled kernels (exact.advance_exact, rk4.advance) share with each other and
with the rig model: the slots of their flat arrays, status codes, the forcing phases from
the step index, and the bookkeeping at a step's end, written once.

Conventions of a compiled kernel: flat arrays in and out, a status code back, no
exceptions. A kernel is called as

    advance(state, clock, coefficients, layout, n_steps, decimation, with_tangent, buffers)

state (S_*) and clock (K_*) carry the motion from call to call; coefficients (C_*) are the
rig's non-dimensional constants; layout is (te_kind, steps_per_strobe, steps_per_mesh);
buffers is (samples, strobes, float_stats, int_stats) from new_buffers(). Samples are taken
at the end of every global step index divisible by decimation and strobes at every
multiple of steps_per_strobe, so cutting a run into chunks never changes what is recorded.
"""

from __future__ import annotations

from collections import namedtuple
import math

from numba import njit
from numba.core import cgutils
from numba.extending import intrinsic
import numpy as np

# Status codes a kernel returns.
STATUS_OK = 0
STATUS_NONFINITE = 1      # the state became NaN or infinite; integration stopped
STATUS_BAD_ARGUMENT = 2   # an output buffer is too small or a count is invalid

# Shapes of the static transmission error e(t) (layout[0]).
TE_NONE = 0
TE_SINE = 1
TE_PARABOLIC = 2

# Slots of the coefficient array.
C_STEP = 0                # h, non-dimensional step (tau = w_n t)
C_OMEGA = 1               # Omega = w_a / w_n
C_NU = 2                  # nu = w_e / w_n
C_FA = 3                  # Fa, non-dimensional ultrasonic force amplitude
C_FM = 4                  # Fm, non-dimensional mean force
C_ZETA = 5                # damping ratio
C_EPS = 6                 # TE amplitude / b
C_WN = 7                  # w_n, rad/s
C_ULTRASONIC_CYCLES = 8   # ultrasonic cycles per step, Omega h / (2 pi)
C_MESH_CYCLES = 9         # mesh cycles per step, nu h / (2 pi)
C_STROBE_CYCLES = 10      # strobe periods per step (used where strobes are not on steps)
N_COEFFICIENTS = 11

# Slots of the state array. The RK4 kernel carries u = x + e/b there, the exact kernel x.
S_U = 0
S_V = 1                   # u' (RK4), x' (exact)
S_TANGENT_U = 2           # tangent vector (unnormalised between strobes)
S_TANGENT_V = 3
S_LOG_GROWTH = 4          # sum of log tangent norms taken out at renormalisation
N_STATE = 5

# Slots of the clock array.
K_STEP = 0                # global step index
K_REGION = 1              # -1 back flank in contact, 0 in the gap, +1 drive flank in contact
N_CLOCK = 2

# Rows of the sample buffer: x, x' and W (the dimensional forms are these scaled, made when
# asked; no time row: it follows from the step index). Rows of the strobe buffer: t (s), x, x'.
SAMPLE_ROWS = 3
STROBE_ROWS = 3

# Slots of the statistics arrays.
F_PEAK = 0                # max |W| over the chunk's steps (non-dimensional)
F_SUM_SQUARES = 1         # sum of W^2 over the chunk's steps
F_MIN_X = 2
F_MAX_X = 3
N_FLOAT_STATS = 4
I_DRIVE_IMPACTS = 0       # entries into contact on the drive flank (x rises through +1)
I_BACK_IMPACTS = 1        # entries into contact on the back flank (x falls through -1)
I_SAMPLES = 2
I_STROBES = 3
I_STEPS = 4
N_INT_STATS = 5           # a kernel may count more of its own work after these

TWO_PI = 2.0 * math.pi
_SPLIT = 134217729.0      # 2^27 + 1, Dekker's splitting constant

# Tuples carry scalars only, and a kernel works on borrowed() views of its arrays: numba
# counts a reference (an atomic add and subtract) wherever an array is bound to a name in
# a branching inlined phase or taken out of a tuple, which its pruning cannot remove
# across branches, and in a loop that cost a quiet step a third of its speed.

# A step's end in a kernel: the chunk statistics so far, where the next sample and strobe
# go (written so far, steps until the next), the tangent vector and its growth.
Statistics = namedtuple('Statistics', ('peak', 'sum_squares', 'min_x', 'max_x'))
Recording = namedtuple('Recording', ('samples', 'strobes', 'to_sample', 'to_strobe'))
Tangent = namedtuple('Tangent', ('u', 'v', 'log_growth'))
# What close_step needs of the call: steps between samples and between strobes (0: strobes
# are not on steps), the step h and w_n (a strobe's time is k h / w_n).
Cadence = namedtuple('Cadence', ('decimation', 'steps_per_strobe', 'h', 'w_n'))


@intrinsic
def borrowed(typingctx, array):
    """The array as a view that carries no reference count (its meminfo is null): counting
    its references is then a no-op. The view does not keep the array alive: use it only
    where the array itself is held for longer (an argument, or owned by a caller); rebinding
    the array's last name to its view frees the array at once."""
    def codegen(context, builder, signature, args):
        view = context.make_array(array)(context, builder, value=args[0])
        view.meminfo = cgutils.get_null_value(view.meminfo.type)
        return view._getvalue()
    return array(array), codegen


@njit(cache=True, inline='always')
def cycle_phase(k, cycles_per_step):
    """Whole cycles and fraction (0 <= f < 1) of k * cycles_per_step, from an exact product.

    Dekker's two-product gives k c as p + err with no rounding, so the fraction is right
    to round-off however large k grows (k below 2^53): the phases depend on the step index
    alone, never on where a chunk began.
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
    """cos and sin of the phase 2 pi k cycles_per_step, exactly (see cycle_phase)."""
    _, f = cycle_phase(k, cycles_per_step)
    return math.cos(TWO_PI * f), math.sin(TWO_PI * f)


@njit(cache=True, inline='always')
def region_of(x):
    """+1 (drive flank in contact) above x = 1, -1 (back flank) below -1, else 0 (gap)."""
    if x > 1.0:
        return 1
    if x < -1.0:
        return -1
    return 0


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
def renormalised(tangent):
    """The tangent vector scaled to unit length, its log norm added to the growth."""
    norm = math.sqrt(tangent.u * tangent.u + tangent.v * tangent.v)
    return Tangent(tangent.u / norm, tangent.v / norm, tangent.log_growth + math.log(norm))


@njit(cache=True, inline='always')
def finite(x, v):
    """Whether the state is still a number the kernels can go on from."""
    return abs(x) < 1e150 and abs(v) < 1e150


@njit(cache=True, inline='always')
def clear_statistics(buffers):
    """The call's statistics arrays zeroed: what a call returns, even a refused one."""
    _, _, float_stats, int_stats = buffers
    for i in range(N_FLOAT_STATS):
        float_stats[i] = 0.0
    for i in range(int_stats.shape[0]):
        int_stats[i] = 0


@njit(cache=True, inline='always')
def start_of_call(state, clock, decimation, steps_per_strobe):
    """The carried state (x or u, its rate, the Tangent, step index, region), the first
    Recording of a call and empty Statistics (decimation >= 1, steps_per_strobe >= 0)."""
    k = clock[K_STEP]
    to_strobe = steps_per_strobe - k % steps_per_strobe if steps_per_strobe > 0 else 0
    return (state[S_U], state[S_V], Tangent(state[S_TANGENT_U], state[S_TANGENT_V],
                                            state[S_LOG_GROWTH]), k, clock[K_REGION],
            Recording(0, 0, decimation - k % decimation, to_strobe),
            Statistics(0.0, 0.0, math.inf, -math.inf))


@njit(cache=True, inline='always')
def buffers_fit(buffers, n_steps, decimation, strobe_room, int_slots):
    """Whether the counts are valid and the buffers hold n_steps: samples for every
    decimation-th step, strobe_room strobes, int_slots counters."""
    samples, strobes, _, int_stats = buffers
    return not (n_steps < 0 or decimation < 1 or int_stats.shape[0] < int_slots
                or samples.shape[0] < SAMPLE_ROWS or samples.shape[1] < n_steps // decimation + 1
                or strobes.shape[0] < STROBE_ROWS or strobes.shape[1] < strobe_room)


@njit(cache=True, inline='always')
def record_strobe(strobes, n, t, x, x_dot):
    """Column n of the strobe buffer (STROBE_ROWS): t (s), x and x'."""
    strobes[0, n] = t
    strobes[1, n] = x
    strobes[2, n] = x_dot


@njit(cache=True, inline='always')
def close_step(k, x, v, w, statistics, recording, tangent, with_tangent, cadence, samples,
               strobes):
    """The end of step k (the state x, x', the force W there): the chunk statistics, the
    sample if one is due, and the strobe if one is due, where the tangent is renormalised.
    One place for this arithmetic, so that every caller rounds alike."""
    statistics = Statistics(max(statistics.peak, abs(w)), statistics.sum_squares + w * w,
                            min(statistics.min_x, x), max(statistics.max_x, x))
    n_samples, n_strobes = recording.samples, recording.strobes
    to_sample, to_strobe = recording.to_sample - 1, recording.to_strobe
    if to_sample == 0:
        to_sample = cadence.decimation
        samples[0, n_samples] = x
        samples[1, n_samples] = v
        samples[2, n_samples] = w
        n_samples += 1
    if cadence.steps_per_strobe > 0:
        to_strobe -= 1
        if to_strobe == 0:
            to_strobe = cadence.steps_per_strobe
            record_strobe(strobes, n_strobes, k * cadence.h / cadence.w_n, x, v)
            n_strobes += 1
            if with_tangent:
                tangent = renormalised(tangent)
    return statistics, Recording(n_samples, n_strobes, to_sample, to_strobe), tangent


@njit(cache=True, inline='always')
def end_of_call(state, clock, buffers, carried, statistics, recording, done):
    """The carried state and clock, and the chunk's statistics, out of a kernel (a kernel
    counts the impacts in int_stats itself). carried: (x or u, its rate, the Tangent, step
    index, region)."""
    _, _, float_stats, int_stats = buffers
    u, v, tangent, k, region = carried
    state[S_U] = u
    state[S_V] = v
    state[S_TANGENT_U] = tangent.u
    state[S_TANGENT_V] = tangent.v
    state[S_LOG_GROWTH] = tangent.log_growth
    clock[K_STEP] = k
    clock[K_REGION] = region
    float_stats[F_PEAK] = statistics.peak
    float_stats[F_SUM_SQUARES] = statistics.sum_squares
    float_stats[F_MIN_X] = statistics.min_x
    float_stats[F_MAX_X] = statistics.max_x
    int_stats[I_SAMPLES] = recording.samples
    int_stats[I_STROBES] = recording.strobes
    int_stats[I_STEPS] = done


@njit(cache=True)
def strobe_capacity(n_steps, steps_per_strobe, strobe_cycles):
    """Strobes n_steps can hold: on steps every steps_per_strobe, else strobe_cycles per step."""
    if steps_per_strobe > 0:
        return n_steps // steps_per_strobe + 1
    return int(n_steps * strobe_cycles) + 2


def new_buffers(n_steps: int, decimation: int, steps_per_strobe: int,
                strobe_cycles: float = 0.0, samples: np.ndarray | None = None,
                int_slots: int = N_INT_STATS) -> tuple[np.ndarray, ...]:
    """The buffers of one kernel call (samples, strobes, float_stats, int_stats); samples,
    if given, is a buffer of at least that size to reuse; int_slots counters (a kernel may
    count more of its own work than N_INT_STATS)."""
    return (np.empty((SAMPLE_ROWS, n_steps // decimation + 1)) if samples is None else samples,
            np.empty((STROBE_ROWS, strobe_capacity(n_steps, steps_per_strobe, strobe_cycles))),
            np.zeros(N_FLOAT_STATS), np.zeros(int_slots, dtype=np.int64))
