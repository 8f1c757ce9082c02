"""The rig model: parameters, step grid and carried state around the compiled kernel."""

from __future__ import annotations

import copy
from dataclasses import dataclass
import math
import sys
from typing import NamedTuple

import numpy as np

from lapping_sim.core import exact, rk4
from lapping_sim.core.errors import IntegrationError, ParameterError
from lapping_sim.core.kernel_interface import (
    C_EPS,
    C_FA,
    C_FM,
    C_MESH_CYCLES,
    C_NU,
    C_OMEGA,
    C_STEP,
    C_STROBE_CYCLES,
    C_ULTRASONIC_CYCLES,
    C_WN,
    C_ZETA,
    F_MAX_X,
    F_MIN_X,
    F_PEAK,
    F_SUM_SQUARES,
    I_BACK_IMPACTS,
    I_DRIVE_IMPACTS,
    I_SAMPLES,
    I_STEPS,
    I_STROBES,
    K_REGION,
    K_STEP,
    N_CLOCK,
    N_COEFFICIENTS,
    N_INT_STATS,
    N_STATE,
    S_LOG_GROWTH,
    S_TANGENT_U,
    S_TANGENT_V,
    S_U,
    S_V,
    SAMPLE_ROWS,
    STATUS_BAD_ARGUMENT,
    TE_NONE,
    TE_PARABOLIC,
    TE_SINE,
    new_buffers,
    region_of,
)
from lapping_sim.core.params import DEFAULT_PUBLISH_SAMPLE_RATE, Derived, RigParameters, derive

# Sample buffers up to this size are reused once no chunk holds a view of them: a fresh
# buffer costs the kernel a page fault per 4 kB written (about 40 % of an exact step at 0 N m).
POOLED_SAMPLE_BYTES = 64 * 2**20
POOL_SIZE = 2

TE_CODES = {'none': TE_NONE, 'sine': TE_SINE, 'parabolic': TE_PARABOLIC}


@dataclass(frozen=True)
class StepGrid:
    """The fixed step of the chosen integrator, and where strobes and junctions fall on it."""

    step: float               # h, non-dimensional (tau = w_n t)
    step_seconds: float       # h / w_n, s
    steps_per_mesh: float     # steps per mesh cycle (whole when junctions fall on steps)
    steps_per_strobe: float   # steps per strobe period (whole when strobes fall on steps)
    mesh_steps: int           # steps_per_mesh if whole, else 0
    strobe_steps: int         # steps_per_strobe if whole, else 0


def _whole(value: float) -> int:
    n = round(value)
    return n if n >= 1 and abs(value - n) <= 1e-9 * value else 0


def step_grid(p: RigParameters, d: Derived,
              sample_rate: float = DEFAULT_PUBLISH_SAMPLE_RATE) -> StepGrid:
    """RK4: at least steps_per_period steps per shortest excitation or natural period,
    whole steps per mesh cycle (the TE's junctions fall on steps).

    Exact: the step needs only to serve the finest sample rate and to hold at most
    half of any excitation or natural period (so that a step holds at most one
    strobe or junction, and the crossing bounds stay tight); a whole number of
    steps per strobe period, so strobes fall on steps (and, for the mesh and
    common sections, the junctions too). At 100 kHz that is decimation 1.
    """
    w_n = d.natural_angular_frequency
    mesh_period = 1.0 / p.mesh_frequency
    steps_per_mesh: float
    per_strobe: float
    if p.integrator == 'rk4':
        shortest = min(2 * math.pi / d.frequency_ratio, 2 * math.pi / d.mesh_frequency_ratio,
                       2 * math.pi)
        steps_per_mesh = math.ceil(2 * math.pi / d.mesh_frequency_ratio / shortest
                                   * p.steps_per_period - 1e-9)
        step_seconds = mesh_period / steps_per_mesh
        per_strobe = d.strobe_period / step_seconds
    else:
        longest = min(1.0 / sample_rate, 0.5 * mesh_period, 0.5 / p.ultrasonic_frequency,
                      math.pi / w_n)
        if p.poincare_section == 'ultrasonic':
            per_strobe = math.ceil(d.strobe_period / longest - 1e-9)
        else:
            per_strobe = round(d.mesh_per_strobe) * math.ceil(mesh_period / longest - 1e-9)
        step_seconds = d.strobe_period / per_strobe
        steps_per_mesh = mesh_period / step_seconds
    return StepGrid(step_seconds * w_n, step_seconds, steps_per_mesh, per_strobe,
                    _whole(steps_per_mesh), _whole(per_strobe))


class Chunk(NamedTuple):
    """What one call of LappingRig.advance produced. Forces in N, deflections in m.
    Immutable; a named tuple rather than a frozen dataclass, which took 17 us to build
    against 6 us side by side (1.2 us for the tuple when the machine is quick), next to
    the 0.1 s chunk's 140 us of kernel at 0 N m."""

    first_step: int
    steps: int
    amplitude: float              # T_a during the chunk, N m
    first_sample_step: int        # the step at whose end the first sample is taken
    decimation: int               # steps between samples
    step_seconds: float           # s
    x: np.ndarray                 # delta / b
    x_dot: np.ndarray             # dx/dtau
    force_nondim: np.ndarray      # W = 2 zeta x' + f(x)
    backlash: float               # b, m: deflection = x b
    rate_scale: float             # b w_n, m/s: deflection rate = x' b w_n
    force_scale: float            # b k_m, N: force = W b k_m
    strobe_time: np.ndarray       # s
    strobe_x: np.ndarray
    strobe_x_dot: np.ndarray
    peak_force: float             # max |W_d| over every step, N
    rms_force: float              # over every step, N
    min_deflection: float         # over every step, m
    max_deflection: float         # m
    drive_side_impacts: int
    back_side_impacts: int
    lyapunov_exponent: float      # finite-time, from the tangent dynamics, 1/s; NaN unless asked
    status: int                   # kernel status code
    evaluations: int = 0          # exact kernel: closed-form evaluations beyond whole steps

    @property
    def time(self) -> np.ndarray:
        """s, at the end of each sampled step: from the step index, as LappingRig.time (the
        kernels keep no time row; a consumer that wants only the first has first_time)."""
        steps = self.first_sample_step + self.decimation * np.arange(self.x.size)
        return steps * self.step_seconds

    @property
    def deflection(self) -> np.ndarray:
        """delta, m, at the samples (made on each access, as the other two below: a kernel
        that wrote them took longer, and most chunks are dropped or read once)."""
        return self.x * self.backlash

    @property
    def deflection_rate(self) -> np.ndarray:
        """d delta / dt, m/s."""
        return self.x_dot * self.rate_scale

    @property
    def force(self) -> np.ndarray:
        """W_d, N."""
        return self.force_nondim * self.force_scale

    @property
    def first_time(self) -> float:
        """s, of the first sample; NaN if the chunk has none."""
        return self.first_sample_step * self.step_seconds if self.x.size else math.nan


class LappingRig:
    """One rig: advance() integrates a chunk and carries the state to the next one."""

    def __init__(self, params: RigParameters,
                 sample_rate: float = DEFAULT_PUBLISH_SAMPLE_RATE) -> None:
        """sample_rate, Hz: the finest sample rate the exact step grid must serve."""
        if not (math.isfinite(sample_rate) and sample_rate > 0):
            raise ParameterError('sample_rate', sample_rate, 'must be finite and > 0 Hz')
        self._params = params
        self.derived = derive(params)
        self.grid = step_grid(params, self.derived, sample_rate)
        self._te_code = TE_CODES[params.te_kind]
        self._exact = params.integrator == 'exact'
        d = self.derived
        resonant = d.frequency_ratio == 1.0 or (params.te_kind == 'sine'
                                                 and d.mesh_frequency_ratio == 1.0)
        if self._exact and params.damping_ratio == 0.0 and resonant:
            raise ParameterError('damping_ratio', 0.0, 'an undamped rig forced at its natural '
                                 'frequency has no steady state; the exact integrator needs '
                                 'zeta > 0')
        self._coefficients = np.zeros(N_COEFFICIENTS)
        self._coefficients[C_STEP] = self.grid.step
        self._coefficients[C_OMEGA] = d.frequency_ratio
        self._coefficients[C_NU] = d.mesh_frequency_ratio
        self._coefficients[C_FM] = d.mean_force
        self._coefficients[C_ZETA] = params.damping_ratio
        self._coefficients[C_EPS] = d.te_ratio
        self._coefficients[C_WN] = d.natural_angular_frequency
        step_seconds = self.grid.step_seconds
        self._coefficients[C_ULTRASONIC_CYCLES] = params.ultrasonic_frequency * step_seconds
        self._coefficients[C_MESH_CYCLES] = params.mesh_frequency * step_seconds
        self._coefficients[C_STROBE_CYCLES] = 1.0 / self.grid.steps_per_strobe
        self.sample_rate = sample_rate
        self._state = np.zeros(N_STATE)
        self._sample_pool: list[np.ndarray] = []
        self._clock = np.zeros(N_CLOCK, dtype=np.int64)
        self.amplitude = params.ultrasonic_amplitude
        self.reset()

    @property
    def params(self) -> RigParameters:
        """The rig's parameters; their ultrasonic_amplitude is the T_a in force (amplitude)."""
        return self._params

    @property
    def amplitude(self) -> float:
        """T_a, N m; a change takes effect at the next chunk and shows in params."""
        return self._params.ultrasonic_amplitude

    @amplitude.setter
    def amplitude(self, torque: float) -> None:
        if not (math.isfinite(torque) and torque >= 0.0):
            raise ParameterError('ultrasonic_amplitude', torque, 'must be finite and >= 0 N m')
        if float(torque) != self._params.ultrasonic_amplitude:
            self._params = self._params.replace(ultrasonic_amplitude=float(torque))

    @property
    def steps(self) -> int:
        return int(self._clock[K_STEP])

    @property
    def time(self) -> float:
        """Simulated time, s."""
        return self.steps * self.grid.step_seconds

    def steps_for(self, seconds: float) -> int:
        return max(0, round(seconds / self.grid.step_seconds))

    def decimation_for(self, sample_rate: float) -> int:
        """Steps between kept samples for a sample rate in Hz (at least every step)."""
        return max(1, round(1.0 / (sample_rate * self.grid.step_seconds)))

    def equilibrium(self) -> tuple[float, float]:
        """Static equilibrium x = 1 + Fm, x' = 0 (drive flank in contact)."""
        return 1.0 + self.derived.mean_force, 0.0

    def reset(self, x: float | None = None, x_dot: float | None = None) -> None:
        """Back to t = 0 at (x, x'), by default the static equilibrium."""
        x0, xd0 = self.equilibrium()
        self.set_state(x0 if x is None else x, xd0 if x_dot is None else x_dot, step=0)

    def state(self) -> tuple[float, float]:
        """Current (x, x')."""
        if self._exact:     # the exact kernel carries x, x' themselves
            return float(self._state[S_U]), float(self._state[S_V])
        e, de = self._te_at(self.steps)
        return self._state[S_U] - e, self._state[S_V] - de

    def set_state(self, x: float, x_dot: float, step: int | None = None) -> None:
        """Put the rig at (x, x'), at the given step index (default: keep the clock)."""
        if not (math.isfinite(x) and math.isfinite(x_dot)):
            raise ParameterError('initial state', (x, x_dot), 'must be finite')
        if step is not None:
            self._clock[K_STEP] = step
        e, de = (0.0, 0.0) if self._exact else self._te_at(self.steps)
        self._state[:] = (x + e, x_dot + de, 1 / math.sqrt(2), 1 / math.sqrt(2), 0.0)
        self._clock[K_REGION] = region_of(x)

    def rebuilt(self, params: RigParameters, sample_rate: float | None = None) -> LappingRig:
        """A rig of new parameters at this one's physical state (delta, d delta/dt), its time
        rounded up to the new step grid (so time and, if the grid is unchanged, phases go on)."""
        x, x_dot = self.state()
        new = LappingRig(params, self.sample_rate if sample_rate is None else sample_rate)
        scale = self.params.backlash / params.backlash
        rate = self.derived.natural_angular_frequency / new.derived.natural_angular_frequency
        new.set_state(x * scale, x_dot * scale * rate,
                      step=math.ceil(self.time / new.grid.step_seconds - 1e-9))
        new.amplitude = self.amplitude
        return new

    def _te_at(self, step: int) -> tuple[float, float]:
        """eps = e/b and eps' = d eps / dtau at a step index of the RK4 grid."""
        phase = np.array([(step % self.grid.mesh_steps) / self.grid.mesh_steps])
        shape, slope = np.empty(1), np.empty(1)
        rk4.transmission_error(self._te_code, phase, shape, slope)
        eps, nu = self.derived.te_ratio, self.derived.mesh_frequency_ratio
        return eps * shape[0], eps * slope[0] * nu / (2 * math.pi)

    def advance(self, n_steps: int, decimation: int = 1, lyapunov: bool = False) -> Chunk:
        """Integrate n_steps at the current amplitude, keeping every decimation-th step."""
        if n_steps < 0 or decimation < 1:
            raise ParameterError('n_steps/decimation', (n_steps, decimation),
                                 'must be >= 0 and >= 1')
        self._coefficients[C_FA] = self.amplitude * self.derived.ultrasonic_force_per_torque
        g = self.grid
        samples, strobes, float_stats, int_stats = new_buffers(
            n_steps, decimation, g.strobe_steps, 1.0 / g.steps_per_strobe,
            samples=self._free_sample_buffer(n_steps // decimation + 1),
            int_slots=exact.N_EXACT_INT_STATS if self._exact else N_INT_STATS)
        first_step = self.steps
        growth_before = self._log_growth() if lyapunov else 0.0
        advance = exact.advance_exact if self._exact else rk4.advance
        status = advance(self._state, self._clock, self._coefficients,
                         (self._te_code, g.strobe_steps, g.mesh_steps), n_steps, decimation,
                         lyapunov, (samples, strobes, float_stats, int_stats))
        if status == STATUS_BAD_ARGUMENT:
            raise IntegrationError(f'kernel refused its arguments (n_steps={n_steps}, '
                                   f'decimation={decimation})')
        counts, floats = int_stats.tolist(), float_stats.tolist()   # Python numbers, at once
        done = counts[I_STEPS]
        n_samples, n_strobes = counts[I_SAMPLES], counts[I_STROBES]
        elapsed = done * self.grid.step_seconds
        lyap = ((self._log_growth() - growth_before) / elapsed
                if lyapunov and elapsed > 0 else math.nan)
        b, scale = self.params.backlash, self.derived.force_scale
        return Chunk(
            first_step=first_step, steps=done, amplitude=self.amplitude,
            first_sample_step=first_step + decimation - first_step % decimation,
            decimation=decimation, step_seconds=self.grid.step_seconds,
            x=samples[0, :n_samples], x_dot=samples[1, :n_samples],
            force_nondim=samples[2, :n_samples], backlash=b,
            rate_scale=b * self.derived.natural_angular_frequency, force_scale=scale,
            strobe_time=strobes[0, :n_strobes], strobe_x=strobes[1, :n_strobes],
            strobe_x_dot=strobes[2, :n_strobes],
            peak_force=floats[F_PEAK] * scale,
            rms_force=math.sqrt(floats[F_SUM_SQUARES] / done) * scale if done else 0.0,
            min_deflection=floats[F_MIN_X] * b if done else math.nan,
            max_deflection=floats[F_MAX_X] * b if done else math.nan,
            drive_side_impacts=counts[I_DRIVE_IMPACTS],
            back_side_impacts=counts[I_BACK_IMPACTS],
            lyapunov_exponent=lyap, status=int(status),
            evaluations=counts[exact.I_EVALUATIONS] if self._exact else 0)

    def _free_sample_buffer(self, columns: int) -> np.ndarray | None:
        """A pooled sample buffer of at least columns no chunk still holds, if the size
        is poolable; the pool keeps the POOL_SIZE most recently made."""
        if columns * SAMPLE_ROWS * 8 > POOLED_SAMPLE_BYTES:
            return None
        for buffer in self._sample_pool:
            # referenced by the pool, this loop and getrefcount's argument only: no view lives
            if buffer.shape[1] >= columns and sys.getrefcount(buffer) <= 3:
                return buffer
        buffer = np.empty((SAMPLE_ROWS, columns))
        if len(self._sample_pool) >= POOL_SIZE:
            self._sample_pool.pop(0)
        self._sample_pool.append(buffer)
        return buffer

    def _log_growth(self) -> float:
        tangent = math.hypot(self._state[S_TANGENT_U], self._state[S_TANGENT_V])
        return self._state[S_LOG_GROWTH] + math.log(tangent)

    def copy(self) -> LappingRig:
        """An independent rig at this one's state: advancing either leaves the other as it is
        (every array it carries is copied, so a copy may advance in another thread). The
        sample pool is shared: a buffer is handed out only while nothing else refers to it,
        and the checking frame's own reference closes the gap between threads."""
        new = copy.copy(self)
        for name, value in vars(self).items():
            if isinstance(value, np.ndarray):
                setattr(new, name, value.copy())
        return new

    def take_state(self, other: LappingRig) -> None:
        """Carry on from where other, a copy of this rig, got to."""
        for name, value in vars(other).items():
            if isinstance(value, np.ndarray):
                getattr(self, name)[...] = value

    def fingerprint(self) -> bytes:
        """Every array advance() reads and carries (T_a aside): two rigs of one parameter
        set with equal fingerprints and amplitudes produce equal chunks, bit for bit."""
        return b''.join(v.tobytes() for v in vars(self).values() if isinstance(v, np.ndarray))
