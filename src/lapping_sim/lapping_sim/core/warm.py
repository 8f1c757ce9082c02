"""Compile the numba kernels into numba's cache (NUMBA_CACHE_DIR), once, after a change.

    python -m lapping_sim.core.warm

A cold compile takes about a minute, on a loaded machine several; without this the first
node to start (or the first test) pays for it, and several nodes starting at once would
each compile the same kernels. launch_scripts/setup runs it; from a warm cache it only
loads the kernels (a few seconds).

numba checks only a cached function's own source file, not those of the functions
compiled into it (the exact kernel's phases live in several modules), so the cache is
emptied first whenever the core package's sources differ from those it was made from.
"""

from __future__ import annotations

import argparse
import hashlib
import os
from pathlib import Path
import shutil
import sys
import time

from numba.core.registry import CPUDispatcher

CORE = Path(__file__).resolve().parent
STAMP = 'lapping_sim_core.sha256'   # in the cache directory: the sources it was made from


def sources_digest() -> str:
    """A hash of every source file of the core package."""
    digest = hashlib.sha256()
    for path in sorted(CORE.rglob('*.py')):
        digest.update(path.relative_to(CORE).as_posix().encode() + b'\0' + path.read_bytes())
    return digest.hexdigest()


def clear_stale_cache(cache: Path) -> bool:
    """Empty cache if it was made from other core sources; True if it was emptied."""
    stamp, digest = cache / STAMP, sources_digest()
    if stamp.is_file() and stamp.read_text() == digest:
        return False
    shutil.rmtree(cache, ignore_errors=True)
    cache.mkdir(parents=True, exist_ok=True)
    stamp.write_text(digest)
    return True


def warm() -> tuple[float, int, int]:
    """Run every kernel once on a few steps (both integrators, with and without the
    tangent dynamics); returns the wall seconds it took and how many compiled functions
    numba loaded from its cache and how many it had to compile."""
    # imported here, so that a stale cache is cleared before numba reads it
    from lapping_sim.core import kernel_interface, rk4
    from lapping_sim.core.exact import advance, closed_form, extremes, settled
    from lapping_sim.core.presets import load_preset
    from lapping_sim.core.rig import LappingRig

    start = time.perf_counter()
    for integrator in ('exact', 'rk4'):
        rig = LappingRig(load_preset(integrator=integrator))
        rig.advance(2)
        rig.advance(2, lyapunov=True)
    dispatchers = [f for module in (kernel_interface, rk4, advance, closed_form, extremes, settled)
                   for f in vars(module).values() if isinstance(f, CPUDispatcher)]
    loaded = sum(sum(f.stats.cache_hits.values()) for f in dispatchers)
    compiled = sum(sum(f.stats.cache_misses.values()) for f in dispatchers)
    return time.perf_counter() - start, loaded, compiled


def main(argv: list[str] | None = None) -> int:
    argparse.ArgumentParser(prog='python -m lapping_sim.core.warm', description=__doc__,
                            formatter_class=argparse.RawDescriptionHelpFormatter).parse_args(argv)
    cache = os.environ.get('NUMBA_CACHE_DIR')
    cleared = cache is not None and clear_stale_cache(Path(cache))
    seconds, loaded, compiled = warm()
    emptied = '; the cache was made from other sources: emptied' if cleared else ''
    print(f'numba kernels ready: {loaded} loaded from the cache, {compiled} compiled '
          f'({seconds:.1f} s{emptied})', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
