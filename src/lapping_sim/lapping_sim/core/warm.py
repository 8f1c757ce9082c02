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

from .presets import load_preset
from .rig import LappingRig


def warm() -> float:
    """Run every kernel once on a few steps (both integrators, with and without the
    tangent dynamics); returns the wall seconds it took."""
    start = time.perf_counter()
    for integrator in ('exact', 'rk4'):
        rig = LappingRig(load_preset(integrator=integrator))
        rig.advance(2)
        rig.advance(2, lyapunov=True)
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    argparse.ArgumentParser(prog='python -m lapping_sim.core.warm', description=__doc__,
                            formatter_class=argparse.RawDescriptionHelpFormatter).parse_args(argv)
    print(f'numba kernels ready ({warm():.1f} s)', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
