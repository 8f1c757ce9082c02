"""The machine's speed state over time: the exact kernel timed in short rounds in one process.

    python docs/experiments/machine_state.py [--amplitude 16.5] [--seconds 40]

Integrates 0.5 s simulated of paper-regimes (about 8 ms at 16.5 N m) again and again from one
settled state for --seconds of wall time and prints, per wall second, the median simulated s
per wall s of its rounds, with the 1-minute load average before and after. Run it several
times (under `setarch -R`, `PYTHONHASHSEED=0` and `taskset -c 1` for the same virtual layout
each time) to see whether a state belongs to the process or to the host.
"""

import argparse
import statistics
import time

import numpy as np

from lapping_sim.core import exact, kernel
from lapping_sim.core.bench import machine_load
from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--amplitude', type=float, default=16.5, help='T_a (N m)')
    parser.add_argument('--seconds', type=float, default=40.0, help='wall time to run')
    args = parser.parse_args()
    load = machine_load()
    rig = LappingRig(load_preset())
    rig.amplitude = args.amplitude
    rig.advance(rig.steps_for(0.02))
    n, grid = rig.steps_for(0.5), rig.grid
    samples, strobes, floats, _ = kernel.new_buffers(n, 1, grid.strobe_steps,
                                                     1.0 / grid.steps_per_strobe)
    counts = np.zeros(exact.N_EXACT_INT_STATS, dtype=np.int64)
    per_second: dict[int, list[float]] = {}
    start = time.perf_counter()
    while (now := time.perf_counter()) - start < args.seconds:
        state, clock = rig._state.copy(), rig._clock.copy()
        exact.advance_exact(state, clock, rig._coefficients.copy(), rig._te_code,
                            grid.strobe_steps, grid.mesh_steps, n, 1, False, samples, strobes,
                            floats, counts)
        rate = 0.5 / (time.perf_counter() - now)
        per_second.setdefault(int(now - start), []).append(rate)
    print(' '.join(f'{statistics.median(rates):.0f}' for _, rates in sorted(per_second.items())))
    print(f'load {load:.2f} to {machine_load():.2f}')


if __name__ == '__main__':
    main()
