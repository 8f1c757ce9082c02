"""Shared data for the analysis tests: reference maps and flows, and cached rig runs."""

from __future__ import annotations

from dataclasses import dataclass
import functools
import math

import numpy as np

SAMPLE_RATE = 300e3      # Hz, published samples (3.3 us, 14 per ultrasonic cycle)
DECIMATION = 1           # the rig's exact step is built to serve SAMPLE_RATE
TRANSIENT_S = 0.2        # s simulated and discarded after each amplitude setting
WINDOW_S = 1.55          # s analysed: 1017 strobes at 656.25 Hz (the 0-1 test needs 1000)
NODE_SAMPLE_RATE = 20e3  # Hz, the simulator node's default publish_sample_rate (~1 sample per
                         # ultrasonic cycle: impacts are not resolved, only counted per step)


def logistic(r: float, n: int, x0: float = 0.3, skip: int = 1000) -> np.ndarray:
    """n iterates of x -> r x (1 - x) after skip transient iterates."""
    x = x0
    for _ in range(skip):
        x = r * x * (1.0 - x)
    out = np.empty(n)
    for i in range(n):
        x = r * x * (1.0 - x)
        out[i] = x
    return out


def henon(n: int, a: float = 1.4, b: float = 0.3, skip: int = 1000) -> np.ndarray:
    """x of the Henon map (largest Lyapunov exponent 0.419 per iteration)."""
    x, y = 0.1, 0.1
    for _ in range(skip):
        x, y = 1.0 - a * x * x + y, b * x
    out = np.empty(n)
    for i in range(n):
        x, y = 1.0 - a * x * x + y, b * x
        out[i] = x
    return out


def lorenz_x(n: int, dt: float = 0.01, skip: int = 2000) -> np.ndarray:
    """x of the Lorenz system (10, 28, 8/3), fixed-step RK4; largest exponent 0.906."""
    def f(u: np.ndarray) -> np.ndarray:
        return np.array([10.0 * (u[1] - u[0]), u[0] * (28.0 - u[2]) - u[1],
                         u[0] * u[1] - 8.0 / 3.0 * u[2]])
    u = np.array([1.0, 1.0, 1.0])
    out = np.empty(n)
    for i in range(skip + n):
        k1 = f(u)
        k2 = f(u + 0.5 * dt * k1)
        k3 = f(u + 0.5 * dt * k2)
        k4 = f(u + dt * k3)
        u = u + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        if i >= skip:
            out[i - skip] = u[0]
    return out


@dataclass(frozen=True)
class RigRun:
    """What the rig published over one analysed window, plus the model's own exponent."""

    amplitude: float
    chunk: object                # lapping_sim.core.rig.Chunk (lyapunov=True)
    sample_period: float         # s
    step_seconds: float          # s, integration step (the chunk statistics cover chunk.steps)
    strobe_period: float         # s
    mesh_period: float           # s
    backlash: float              # m
    settle_elapsed: float        # s from the amplitude setting to the window's end
    damping_rate: float          # zeta w_n, 1/s (only for the test's exclusion band)


@functools.cache
def rig_run(amplitude: float, window_s: float = WINDOW_S,
            sample_rate: float | None = None) -> RigRun:
    """paper-regimes from its static equilibrium at T_a = amplitude: transient dropped.

    Samples every DECIMATION steps, or at sample_rate (Hz) rounded to whole steps.
    """
    from lapping_sim.core.presets import load_preset
    from lapping_sim.core.rig import LappingRig
    rig = LappingRig(load_preset('paper-regimes'), sample_rate=SAMPLE_RATE)
    decimation = (DECIMATION if sample_rate is None
                  else max(1, round(1.0 / (sample_rate * rig.grid.step_seconds))))
    rig.amplitude = amplitude
    rig.advance(rig.steps_for(TRANSIENT_S), decimation=decimation)
    chunk = rig.advance(rig.steps_for(window_s), decimation=decimation, lyapunov=True)
    return RigRun(amplitude, chunk, decimation * rig.grid.step_seconds, rig.grid.step_seconds,
                  rig.derived.strobe_period,
                  1.0 / rig.params.mesh_frequency, rig.params.backlash, TRANSIENT_S + window_s,
                  rig.params.damping_ratio * rig.derived.natural_angular_frequency)


def quasi_periodic(n: int) -> np.ndarray:
    """cos(t) + cos(sqrt(2) t) at t = 0, 1, 2, ...: two incommensurate frequencies."""
    t = np.arange(n, dtype=float)
    return np.cos(t) + np.cos(math.sqrt(2.0) * t)
