"""Kernel speed against scipy's RK45 on the same equation, measured side by side."""

from __future__ import annotations

import math
import statistics
import time
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from .params import RigParameters
from .rig import LappingRig


def kernel_ns_per_step(params: RigParameters, amplitude: float, steps: int) -> float:
    rig = LappingRig(params)
    rig.amplitude = amplitude
    rig.advance(rig.grid.steps_per_strobe)    # compiled and past the first impacts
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


def run(params: RigParameters, amplitude: float = 10.0, rounds: int = 3,
        write: Callable[[str], None] = print) -> dict[str, float]:
    """Alternate kernel and scipy runs (the machine is noisy) and report medians."""
    kernel_runs, scipy_runs = [], []
    steps = 3_000_000
    for i in range(rounds):
        kernel_runs.append(kernel_ns_per_step(params, amplitude, steps))
        scipy_runs.append(scipy_ns_per_step(params, amplitude, 2e-3))
        write(f'round {i + 1}/{rounds}: kernel {kernel_runs[-1]:.1f} ns/step, '
              f'scipy RK45 {scipy_runs[-1]:.0f} ns/step')
    kernel_ns, scipy_ns = statistics.median(kernel_runs), statistics.median(scipy_runs)
    step_seconds = LappingRig(params).grid.step_seconds
    return {'kernel_ns_per_step': kernel_ns, 'scipy_ns_per_step': scipy_ns,
            'ratio': scipy_ns / kernel_ns,
            'sim_seconds_per_wall_second': step_seconds / (kernel_ns * 1e-9)}
