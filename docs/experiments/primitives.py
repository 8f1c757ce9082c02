"""The exact kernel's primitives, each timed alone: nanoseconds per call in a dependent chain.

    python docs/experiments/primitives.py [--calls 2000000] [--rounds 7]

The README's estimate of the least arithmetic per exact step ("What 10x asks") adds up the
primitives a step cannot do without. This times each of them as the kernel calls it, on the
default rig's (paper-regimes) tables, in a chain where each call's input depends on the last
call's output, so that what is timed is the latency the kernel's iterations see, not the
throughput of calls that overlap:
- a closed-form evaluation at an offset into a contact segment (`exact._state_at`: the node
  table, the short series, both phases moved on), as in a halving or a Halley iteration;
- the degree-6 Taylor root near a crossing (`exact._taylor_root`), which ends a Halley loop
  without a second evaluation;
- a whole step's map (`exact._whole_step`, the fast path's arithmetic without its check).
A chain of the loop's own arithmetic alone is timed too; each primitive's figure is its
chain less that one. Median of --rounds, with the 1-minute load average before and after.
"""

import argparse
import math
import statistics
import time

import numpy as np
from numba import njit

from lapping_sim.core import exact, kernel
from lapping_sim.core.bench import machine_load
from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig

OFFSETS = 64   # offsets the chains cycle through (all nodes of a step are met)


@njit
def _chain_alone(calls, offsets):
    x = 0.0
    for i in range(calls):
        t = offsets[i & (OFFSETS - 1)] + 1e-9 * x
        x = 0.5 * x + t
    return x


@njit
def _evaluations(calls, offsets, tables):
    zeta, damped, c, har, hai, her, hei, omega, nu, nodes, nodes_per_length = tables
    x = 0.0
    for i in range(calls):
        t = offsets[i & (OFFSETS - 1)] + 1e-9 * x
        xr, vr, ca, sa, ce, se = exact._state_at(t, True, zeta, damped, 0.3, -0.2, c, har, hai,
                                                  her, hei, omega, nu, 0.6, 0.8, 1.0, 0.0,
                                                  nodes, nodes_per_length)
        x = 0.5 * x + xr + 1e-3 * (vr + sa + se)
    return x


@njit
def _taylor_roots(calls, offsets, forcing):
    c, fa, te_force, omega, nu, two_zeta, kappa = forcing
    bend = c + fa * 0.8 + te_force * 0.0 - two_zeta * -0.5 - kappa * 1.0   # x'' at r
    x = 0.0
    accepted = 0
    for i in range(calls):
        # x 1e-4 to 2e-4 above the boundary at r and falling at 0.5: the root 2e-4 to 4e-4
        # on, as Halley's first step from the Hermite guess mostly leaves it (the record)
        g = 1e-4 * (1.0 + offsets[i & (OFFSETS - 1)] / offsets[OFFSETS - 1]) + 1e-12 * x
        step = g / 0.5          # Halley's step from r, as the kernel takes it (x' = -0.5)
        step /= 1.0 + 0.5 * bend * step / -0.5
        settled, root, v_root, ca, sa, ce, se = exact._taylor_root(
            1.0, step, 1.0 + g, -0.5, (0.6, 0.8, 1.0, 0.0), 1.0, 0.5, 1.5, 1.0, forcing)
        accepted += settled
        x = 0.5 * x + root + 1e-3 * (v_root + sa + se)
    return x, accepted


@njit
def _whole_steps(calls, offsets, rows):
    x = v = 0.0
    for i in range(calls):
        mesh_cos = offsets[i & (OFFSETS - 1)] / offsets[OFFSETS - 1]
        xe, ve = exact._whole_step(rows, 2, 0.3 + 1e-9 * x, -0.2 + 1e-9 * v, 0.6, 0.8, mesh_cos,
                                   0.0)
        x, v = 0.5 * x + xe, 0.5 * v + ve
    return x + v


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--calls', type=int, default=2_000_000, help='calls per round')
    parser.add_argument('--rounds', type=int, default=7, help='rounds (the median is printed)')
    args = parser.parse_args()
    load = machine_load()
    rig = LappingRig(load_preset())
    rig.amplitude = 10.0
    rig.advance(0)     # sets the amplitude's slot
    c = rig._coefficients
    h, zeta, omega, nu = c[kernel.C_STEP], c[kernel.C_ZETA], c[kernel.C_OMEGA], c[kernel.C_NU]
    fa, eps = c[kernel.C_FA], c[kernel.C_EPS]
    damped = math.sqrt(1.0 - zeta * zeta)
    nodes = exact._node_table(h, zeta, damped, omega, nu)   # as advance_exact tables them
    nodes_per_length = (nodes.shape[0] - 1) / h
    # an illustrative drive contact's particular coefficients, as advance_exact makes them
    har, hai, her, hei = 0.2, -0.01, 0.05, -0.001
    full = np.zeros((3, 6))
    for ri in range(3):
        full[ri] = exact._transition(ri != 1, h, zeta, damped)
    zero = np.zeros(3)
    rows = exact._whole_step_rows(full, zero + har, zero + hai, zero + her, zero + hei,
                                  np.array([-1.0, 0.07, 1.07]), omega, nu, math.cos(omega * h),
                                  math.sin(omega * h), math.cos(nu * h), math.sin(nu * h))
    offsets = np.linspace(0.0, h, OFFSETS)
    forcing = (1.07, fa, eps * nu * nu, omega, nu, 2.0 * zeta, 1.0)   # the drive contact's
    cases = {
        'chain alone': lambda n: _chain_alone(n, offsets),
        'closed-form evaluation': lambda n: _evaluations(
            n, offsets, (zeta, damped, 1.07, har, hai, her, hei, omega, nu, nodes,
                         nodes_per_length)),
        'Taylor root': lambda n: _taylor_roots(n, offsets, forcing),
        'whole step map': lambda n: _whole_steps(n, offsets, rows),
    }
    for run in cases.values():   # compile
        run(10)
    times: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(args.rounds):
        for name, run in cases.items():
            start = time.perf_counter()
            run(args.calls)
            times[name].append((time.perf_counter() - start) / args.calls * 1e9)
    alone = statistics.median(times['chain alone'])
    print(f'chain alone: {alone:.1f} ns per call')
    for name in list(cases)[1:]:
        each = statistics.median(times[name])
        print(f'{name}: {each:.1f} ns per call, {each - alone:.1f} ns beyond the chain')
    _, accepted = _taylor_roots(1000, offsets, forcing)
    print(f'(the Taylor root settled in {accepted} of 1000 calls)')
    print(f'load {load:.2f} to {machine_load():.2f}')


if __name__ == '__main__':
    main()
