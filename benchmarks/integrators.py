"""The exact and RK4 integrators side by side in one run, and the RK4 kernel against
scipy's RK45 on the same equation:

    python benchmarks/integrators.py [--amplitude 10] [--rounds 7] [--preset paper-regimes]

Each round times, in turn: the RK4 kernel alone (ns per step, no samples), scipy RK45 on
the same displacement-form equation (ns per step), and both integrators keeping samples
at the default 100 kHz, each advancing in 0.1 s chunks dropped as they come (as the
simulator node does at 10x real time). The speed-up is the median of the rounds' own
ratios, each from two runs a moment apart, so that a machine whose speed drifts between
rounds moves it less. The last line is machine-readable key=value pairs with the
1-minute load average before and after.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
import math
import statistics
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

from common import load_fields, machine_load
from lapping_sim.core.params import DEFAULT_PUBLISH_SAMPLE_RATE, RigParameters
from lapping_sim.core.presets import DEFAULT_PRESET, load_preset, preset_names
from lapping_sim.core.rig import LappingRig


def _timed_rig(params: RigParameters, amplitude: float) -> LappingRig:
    rig = LappingRig(params)
    rig.amplitude = amplitude
    rig.advance(rig.steps_for(0.01))   # compiled and past the first impacts
    return rig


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
    """Alternate the methods round by round (the machine is noisy) and report medians
    (see the module doc)."""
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
            'load_before': load_before}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='python benchmarks/integrators.py', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--preset', default=DEFAULT_PRESET, choices=preset_names())
    parser.add_argument('--amplitude', type=float, default=10.0,
                        help='T_a, N m (default 10: impacting)')
    parser.add_argument('--rounds', type=int, default=7,
                        help='alternating rounds (default 7); the speed-up is the median of their '
                             'ratios')
    args = parser.parse_args(argv)
    figures = run(load_preset(args.preset), args.amplitude, args.rounds,
                  lambda line: print(line, file=sys.stderr, flush=True))
    print(f'T_a={args.amplitude:g} N m ({args.preset}), samples at 100 kHz: rk4 '
          f'{figures["sim_seconds_per_wall_second"]:.2f}, exact '
          f'{figures["exact_sim_seconds_per_wall_second"]:.2f} simulated s per wall s, speedup '
          f'{figures["speedup"]:.1f}x (median of the rounds\' ratios); rk4 kernel '
          f'{figures["kernel_ns_per_step"]:.1f} ns/step against scipy RK45 '
          f'{figures["scipy_ns_per_step"]:.0f} ns/step, ratio {figures["ratio"]:.0f}')
    print(' '.join(f'{k}={v:.4g}' for k, v in figures.items() if k != 'load_before') + ' '
          + load_fields(figures['load_before']))
    return 0


if __name__ == '__main__':
    sys.exit(main())
