"""Kernel speed, measured side by side in one run: the exact and RK4 integrators, and
scipy's RK45 on the same equation."""

from __future__ import annotations

import math
import os
import statistics
import time
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from .params import DEFAULT_PUBLISH_SAMPLE_RATE, RigParameters
from .rig import LappingRig


def _timed_rig(params: RigParameters, amplitude: float) -> LappingRig:
    rig = LappingRig(params)
    rig.amplitude = amplitude
    rig.advance(rig.steps_for(0.01))   # compiled and past the first impacts
    return rig


def machine_load() -> float:
    """The 1-minute load average, the first figure `uptime` prints: on a shared machine a
    speed means little without the load it was measured under."""
    return os.getloadavg()[0]


# The simulator node at 10x real time advances 0.1 s per 10 ms chunk period.
CHUNK_SECONDS = 0.1


def sim_seconds_per_wall_second(params: RigParameters, amplitude: float, seconds: float,
                                sample_rate: float = DEFAULT_PUBLISH_SAMPLE_RATE,
                                chunk_seconds: float = CHUNK_SECONDS) -> float:
    """Simulated seconds per wall second, keeping samples at sample_rate and advancing in
    chunks of chunk_seconds, dropped as they come (as a node publishes them)."""
    rig = _timed_rig(params, amplitude)
    decimation = rig.decimation_for(sample_rate)
    chunk = rig.steps_for(min(seconds, chunk_seconds))
    chunks = max(1, round(seconds / chunk_seconds))
    start = time.perf_counter()
    for _ in range(chunks):
        rig.advance(chunk, decimation=decimation)
    return chunks * chunk * rig.grid.step_seconds / (time.perf_counter() - start)


def kernel_ns_per_step(params: RigParameters, amplitude: float, steps: int) -> float:
    rig = _timed_rig(params, amplitude)
    start = time.perf_counter()
    rig.advance(steps, decimation=steps + 1)  # no samples: the integration alone
    return (time.perf_counter() - start) / steps * 1e9


def scipy_ns_per_step(params: RigParameters, amplitude: float, seconds: float) -> float:
    """RK45 on the same non-dimensional displacement-form equation."""
    rig = LappingRig(params)
    d, zeta = rig.derived, params.damping_ratio
    fa = amplitude * d.ultrasonic_force_per_torque
    eps, nu, omega, fm = d.te_ratio, d.mesh_frequency_ratio, d.frequency_ratio, d.mean_force

    def rhs(tau: float, y: np.ndarray) -> list[float]:
        x = y[0] - eps * math.sin(nu * tau)
        x_dot = y[1] - eps * nu * math.cos(nu * tau)
        f = x - 1.0 if x > 1.0 else (x + 1.0 if x < -1.0 else 0.0)
        return [y[1], fm + fa * math.sin(omega * tau) - 2 * zeta * x_dot - f]

    x0, _ = rig.equilibrium()
    span = seconds * d.natural_angular_frequency
    start = time.perf_counter()
    solution = solve_ivp(rhs, (0.0, span), [x0, eps * nu], method='RK45', rtol=1e-8, atol=1e-10)
    return (time.perf_counter() - start) / (len(solution.t) - 1) * 1e9


def run(params: RigParameters, amplitude: float = 10.0, rounds: int = 7,
        write: Callable[[str], None] = print, seconds: float = 0.5) -> dict[str, float]:
    """Alternate the methods round by round (the machine is noisy) and report medians.

    rk4 and exact: simulated s per wall s with samples kept at the default publishing
    rate (100 kHz), in 0.1 s chunks; the RK4 ns per step (no samples) against scipy RK45.
    The speed-up is the median of the rounds' own ratios, each taken from two runs a
    moment apart, so that a machine whose speed drifts between rounds moves it less. The
    1-minute load average before and after goes with them.
    """
    load_before = machine_load()
    rk4_params, exact_params = params.replace(integrator='rk4'), params.replace(integrator='exact')
    rk4_steps = max(1, round(seconds / LappingRig(rk4_params).grid.step_seconds / 5))
    kernel_runs, scipy_runs, rk4_runs, exact_runs = [], [], [], []
    for i in range(rounds):
        kernel_runs.append(kernel_ns_per_step(rk4_params, amplitude, rk4_steps))
        scipy_runs.append(scipy_ns_per_step(rk4_params, amplitude, 2e-3))
        rk4_runs.append(sim_seconds_per_wall_second(rk4_params, amplitude, seconds / 5))
        exact_runs.append(sim_seconds_per_wall_second(exact_params, amplitude, seconds))
        write(f'round {i + 1}/{rounds}: rk4 {rk4_runs[-1]:.2f} and exact {exact_runs[-1]:.2f} '
              f'simulated s per wall s (ratio {exact_runs[-1] / rk4_runs[-1]:.1f}); rk4 kernel '
              f'{kernel_runs[-1]:.1f} ns/step, scipy RK45 {scipy_runs[-1]:.0f} ns/step')
    kernel_ns, scipy_ns = statistics.median(kernel_runs), statistics.median(scipy_runs)
    rk4, exact = statistics.median(rk4_runs), statistics.median(exact_runs)
    return {'kernel_ns_per_step': kernel_ns, 'scipy_ns_per_step': scipy_ns,
            'ratio': scipy_ns / kernel_ns, 'sim_seconds_per_wall_second': rk4,
            'exact_sim_seconds_per_wall_second': exact,
            'speedup': statistics.median(e / r for e, r in zip(exact_runs, rk4_runs)),
            'load_before': load_before, 'load_after': machine_load()}
