"""The machine's speed state over time: the exact kernel timed in short rounds in one process.

    python benchmarks/machine_state.py [--amplitude 16.5] [--seconds 40]

Integrates 0.5 s simulated of paper-regimes again and again from one settled state for
--seconds of wall time and prints, per wall second, the median simulated s per wall s of
its rounds, then the 1-minute load average before and after. On a shared machine the
speed of one and the same code swings between states minutes apart: run it beside a
benchmark to see which state that benchmark ran in.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

from common import load_fields, machine_load
from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig

ROUND_SECONDS = 0.5   # simulated s a round


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='python benchmarks/machine_state.py',
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--amplitude', type=float, default=16.5, help='T_a, N m (default 16.5)')
    parser.add_argument('--seconds', type=float, default=40.0, help='wall time to run (default 40)')
    args = parser.parse_args(argv)
    load = machine_load()
    settled = LappingRig(load_preset())
    settled.amplitude = args.amplitude
    settled.advance(settled.steps_for(0.02))
    n = settled.steps_for(ROUND_SECONDS)
    per_second: dict[int, list[float]] = {}
    start = time.perf_counter()
    while (now := time.perf_counter()) - start < args.seconds:
        settled.copy().advance(n)
        rate = ROUND_SECONDS / (time.perf_counter() - now)
        per_second.setdefault(int(now - start), []).append(rate)
    print(' '.join(f'{statistics.median(rates):.0f}' for _, rates in sorted(per_second.items())))
    print(load_fields(load))
    return 0


if __name__ == '__main__':
    sys.exit(main())
