"""Exact kernel against the exact kernel of another commit, side by side in one run.

    python -m lapping_sim.core.kernel_ab REV [--patch FILE] [--amplitude 0 10 16.5]

A is the exact kernel of git revision REV. B is this tree's; with --patch, it is REV's
with FILE (a diff of the repository, as `git diff` writes it) applied: a variant measured
against the revision it was made on, however far the tree has moved since (the variants
the record cites are in docs/experiments).
Both kernels integrate the same paper-regimes rig state (settled 0.02 s), alternated
round by round (median of --rounds), into one reused sample buffer at 100 kHz; printed
as simulated s per wall s and their ratio (B/A above 1: B is faster), with the
closed-form evaluations each did per impact (the kernels' own count), and per step of B
the share of steps off the fast path, the crossings, the segments it screened by the
septic and those whose interior extremum it searched; and the 1-minute load average
before and after each T_a. A B whose exact module defines PROFILE (name, cycles slot,
count slot), as docs/experiments/profile.patch does, has its profile printed too: each
kind's share of the CPU cycles, its cycles each time, and how often it came per step.
REV's core package is taken from git into a temporary package of its own, so its
exact.py runs with the kernel.py helpers of REV, on coefficients its own rig made (their
slots may differ between revisions; the state's and clock's do not).
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import io
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

from . import exact, kernel
from .bench import machine_load
from .presets import load_preset
from .rig import LappingRig

CORE = 'src/lapping_sim/lapping_sim/core'


def exact_at(rev: str, root: Path, name: str = 'lapping_sim.core._at_rev',
             patch: Path | None = None):
    """core/exact.py and core/rig.py as of git revision rev, with the rest of that revision's
    core package, unpacked under root and imported as the package name, after patch (if
    given) is applied; its numba cache goes there too, so that it goes with root (its path
    is new in every run: a cache beside this tree's would only pile up)."""
    repo = Path(__file__).resolve().parents[4]
    archived = subprocess.run(['git', '-C', str(repo), 'archive', rev, CORE], capture_output=True)
    if archived.returncode != 0:   # an unknown revision, or one a shallow clone lacks
        raise SystemExit(f'kernel_ab: no revision {rev!r} in {repo}: '
                         f'{archived.stderr.decode(errors="replace").strip()}')
    archive = archived.stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(root, filter='data')
    if patch is not None:
        applied = subprocess.run(['git', 'apply', '--include', CORE + '/*', str(patch.resolve())],
                                 cwd=root, capture_output=True, text=True)
        if applied.returncode != 0:
            raise SystemExit(f'kernel_ab: --patch {patch} does not apply to {rev}: '
                             f'{applied.stderr.strip()}')
    spec = importlib.util.spec_from_file_location(name, root / CORE / '__init__.py',
                                                  submodule_search_locations=[str(root / CORE)])
    package = importlib.util.module_from_spec(spec)
    sys.modules[name] = package
    spec.loader.exec_module(package)
    cache_dir = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(root / 'numba_cache')   # read as the kernels are declared
    try:
        return importlib.import_module(name + '.exact'), importlib.import_module(name + '.rig')
    finally:
        numba.config.CACHE_DIR = cache_dir


def _coefficients_by(rig_module, rig: LappingRig):
    """A rig of rig_module (another revision's rig.py) on rig's parameters and T_a: its
    coefficients are what that revision's kernel reads (their slots may differ)."""
    made = rig_module.LappingRig(rig.params)
    made.amplitude = rig.amplitude
    made.advance(0)     # sets the amplitude's slot
    return made


def compare(other, other_rig, amplitude: float, seconds: float, rounds: int,
            mine=exact, my_rig=None) -> tuple[float, float, float, float, tuple[float, ...],
                                              list[tuple[str, float, float, float]]]:
    """Simulated s per wall s of A (other) and B (mine, with my_rig's coefficients: this
    tree's unless given), the closed-form evaluations per impact of each (NaN without
    impacts), B's work per step (the share of steps off the fast path, crossings, septic
    screens, extremum searches), and B's profile if it keeps one: per kind its name, share
    of the cycles, cycles each time and count per step."""
    rig = LappingRig(load_preset())
    rig.amplitude = amplitude
    rig.advance(rig.steps_for(0.02))
    theirs = _coefficients_by(other_rig, rig)
    made_b = rig if my_rig is None else _coefficients_by(my_rig, rig)
    n, g = rig.steps_for(seconds), rig.grid
    # kernels before e31e7c3 kept a time row (7 sample rows): a buffer that tall serves both
    samples, strobes, floats, _ = kernel.new_buffers(
        n, 1, g.strobe_steps, 1.0 / g.steps_per_strobe,
        samples=np.empty((max(kernel.SAMPLE_ROWS, 7), n + 1)))
    counts = np.zeros(max(module.N_EXACT_INT_STATS for module in (exact, other, mine)),
                      dtype=np.int64)
    times: dict[str, list[float]] = {'this': [], 'other': []}
    work: dict[str, float] = {}
    for _ in range(rounds):
        for name, module, made in (('other', other, theirs), ('this', mine, made_b)):
            state, clock, coefficients = rig._state.copy(), rig._clock.copy(), made._coefficients.copy()
            start = time.perf_counter()
            module.advance_exact(state, clock, coefficients, rig._te_code, g.strobe_steps,
                                 g.mesh_steps, n, 1, False, samples, strobes, floats, counts)
            times[name].append(time.perf_counter() - start)
            impacts = counts[kernel.I_DRIVE_IMPACTS] + counts[kernel.I_BACK_IMPACTS]
            work[name] = counts[module.I_EVALUATIONS] / impacts if impacts else float('nan')
    # B ran last; a revision from before a counter has none
    per_step = tuple(counts[getattr(mine, slot)] / n if hasattr(mine, slot) else float('nan')
                     for slot in ('I_SLOW_STEPS', 'I_CROSSINGS', 'I_SEPTIC_SCREENS', 'I_SEARCHES'))
    kinds = getattr(mine, 'PROFILE', ())
    total = max(1, sum(int(counts[cycles]) for _, cycles, _ in kinds))
    profile = [(kind, counts[cycles] / total, counts[cycles] / max(1, counts[count]),
                counts[count] / n) for kind, cycles, count in kinds]
    return (seconds / statistics.median(times['other']), seconds / statistics.median(times['this']),
            work['other'], work['this'], per_step, profile)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='python -m lapping_sim.core.kernel_ab',
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('rev', help='git revision whose core/exact.py is A')
    parser.add_argument('--patch', type=Path, help='B is REV with this diff applied, '
                        'not this tree (a variant, e.g. docs/experiments/*.patch)')
    parser.add_argument('--amplitude', type=float, nargs='+', default=[0.0, 10.0, 16.5])
    # a run of 0.2 s (0.4 ms at 0 N m) put an identical copy at 0.93; 1 s runs within 3 %
    parser.add_argument('--seconds', type=float, default=1.0, help='simulated per run')
    parser.add_argument('--rounds', type=int, default=5)
    args = parser.parse_args(argv)
    if args.patch is not None and not args.patch.is_file():
        parser.error(f'--patch {args.patch}: no such file')
    with tempfile.TemporaryDirectory(prefix='kernel_ab_') as root:
        other, other_rig = exact_at(args.rev, Path(root) / 'a')
        mine, my_rig, label = exact, None, 'this tree'
        if args.patch is not None:
            mine, my_rig = exact_at(args.rev, Path(root) / 'b', 'lapping_sim.core._at_rev_b',
                                    args.patch)
            label = f'{args.rev} + {args.patch.name}'
        for amplitude in args.amplitude:
            load = machine_load()
            a, b, work_a, work_b, (slow, crossings, screens, searches), profile = compare(
                other, other_rig, amplitude, args.seconds, args.rounds, mine, my_rig)
            print(f'T_a={amplitude:g} N m: A ({args.rev}) {a:.1f}, B ({label}) {b:.1f} '
                  f'simulated s per wall s, B/A {b / a:.2f}; closed-form evaluations per '
                  f'impact A {work_a:.2f}, B {work_b:.2f}; load {load:.2f} to '
                  f'{machine_load():.2f}', flush=True)
            print(f'  B per step: {100 * slow:.1f} % off the fast path, {crossings:.3f} '
                  f'crossings, {screens:.3f} septic screens, {searches:.3f} extremum searches',
                  flush=True)
            if profile:
                print('  B profile, CPU cycles: ' + '; '.join(
                    f'{kind} {100 * share:.1f} % ({each:.0f} each, {per_step:.3f} per step)'
                    for kind, share, each, per_step in profile), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
