"""Compile the numba kernels into numba's cache (NUMBA_CACHE_DIR), once, after a build.

    python -m lapping_sim.core.warm

A cold compile takes about 45 s, on a loaded machine minutes; without this the first
node to start (or the first test) pays for it, and several nodes starting at once
each compile the same kernels. launch_scripts/setup runs it; from a warm cache it
only loads the kernels (a few seconds).
"""

from __future__ import annotations

import argparse
import sys
import time

from numba.core.registry import CPUDispatcher

from . import exact, kernel
from .presets import load_preset
from .rig import LappingRig


def warm() -> tuple[float, int, int]:
    """Run every kernel once on a few steps (both integrators, with and without the
    tangent dynamics); returns the wall seconds it took and how many compiled functions
    numba loaded from its cache and how many it had to compile."""
    start = time.perf_counter()
    for integrator in ('exact', 'rk4'):
        rig = LappingRig(load_preset(integrator=integrator))
        rig.advance(2)
        rig.advance(2, lyapunov=True)
    dispatchers = [f for module in (kernel, exact) for f in vars(module).values()
                   if isinstance(f, CPUDispatcher)]
    loaded = sum(sum(f.stats.cache_hits.values()) for f in dispatchers)
    compiled = sum(sum(f.stats.cache_misses.values()) for f in dispatchers)
    return time.perf_counter() - start, loaded, compiled


def main(argv: list[str] | None = None) -> int:
    argparse.ArgumentParser(prog='python -m lapping_sim.core.warm', description=__doc__,
                            formatter_class=argparse.RawDescriptionHelpFormatter).parse_args(argv)
    seconds, loaded, compiled = warm()
    print(f'numba kernels ready: {loaded} loaded from the cache, {compiled} compiled '
          f'({seconds:.1f} s)', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
