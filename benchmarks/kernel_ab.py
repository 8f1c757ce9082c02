"""The exact kernel of this checkout against that of another revision, side by side in one run.

    python benchmarks/kernel_ab.py [REV] [--patch FILE] [--amplitudes 0 10 16.5] [--rounds 7]

A is revision REV's lapping_sim (default HEAD), taken from git into a directory of its own
(with --patch FILE, a diff as `git diff` writes it, applied to it); B is this checkout's
working tree. Each runs in a worker process of its own, on its own numba cache, through
the public API only: a paper-regimes LappingRig at T_a, settled for 0.02 s, then, round
by round and alternating A and B, 1 s of simulated time integrated from that same
settled state in 0.1 s chunks keeping samples at 100 kHz (as the simulator node does at
10x real time). Printed per T_a: each side's simulated s per wall s (median of the
rounds), B/A (the median of the rounds' own ratios; above 1: B is faster), whether the
two produced the same chunks bit for bit (samples, strobes, statistics and impact
counts of the first round), and the 1-minute load average before and after; the last
line is machine-readable key=value pairs.
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import os
from pathlib import Path
import shutil
import statistics
import subprocess
import sys
import tarfile
import time

REPO = Path(__file__).resolve().parents[1]
PACKAGE = 'src/lapping_sim/lapping_sim'
CACHE = REPO / 'ros2_ws' / 'build' / 'kernel_ab'   # extracted revisions and their numba caches
SETTLE_SECONDS = 0.02
CHUNK_SECONDS = 0.1


def source_key(tree: Path) -> str:
    """A hash of a tree's package sources. numba checks only a cached function's own file,
    not those of the functions compiled into it, so each state of the sources gets a numba
    cache of its own."""
    digest = hashlib.sha256()
    for path in sorted((tree / PACKAGE).rglob('*.py')):
        digest.update(path.relative_to(tree).as_posix().encode() + path.read_bytes())
    return digest.hexdigest()[:16]


def revision_tree(rev: str, patch: Path | None) -> Path:
    """REV's package unpacked under CACHE (once per revision and patch), patch applied."""
    found = subprocess.run(['git', '-C', str(REPO), 'rev-parse', '--verify', f'{rev}^{{commit}}'],
                           capture_output=True, text=True)
    if found.returncode != 0:
        raise SystemExit(f'kernel_ab: no revision {rev!r} in {REPO} (a shallow clone may lack '
                         f'it): {found.stderr.strip()}')
    sha = found.stdout.strip()
    key = sha[:12] + ('' if patch is None else '-' + hashlib.sha256(
        patch.read_bytes()).hexdigest()[:12])
    root = CACHE / key
    if (root / 'ready').exists():
        return root
    shutil.rmtree(root, ignore_errors=True)
    archive = subprocess.run(['git', '-C', str(REPO), 'archive', sha, 'src'], check=True,
                             capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(root, filter='data')
    if patch is not None:
        # outside any repository: inside one, git apply skips paths outside the cwd
        applied = subprocess.run(['git', 'apply', str(patch.resolve())], cwd=root,
                                 capture_output=True, text=True,
                                 env=dict(os.environ, GIT_CEILING_DIRECTORIES=str(CACHE)))
        if applied.returncode != 0:
            shutil.rmtree(root, ignore_errors=True)
            raise SystemExit(f'kernel_ab: --patch {patch} does not apply to {rev}: '
                             f'{applied.stderr.strip()}')
    (root / 'ready').touch()
    return root


class Side:
    """A worker process on one tree's package: settle(amplitude), then round() timings."""

    def __init__(self, name: str, tree: Path, cache: Path) -> None:
        env = dict(os.environ, PYTHONPATH=f'{tree / PACKAGE.rsplit("/", 1)[0]}',
                   NUMBA_CACHE_DIR=str(cache))
        self.name = name
        self.process = subprocess.Popen([sys.executable, __file__, '--worker'], env=env,
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def ask(self, **request: object) -> dict:
        assert self.process.stdin and self.process.stdout
        self.process.stdin.write(json.dumps(request) + '\n')
        self.process.stdin.flush()
        line = self.process.stdout.readline()
        if not line:
            raise SystemExit(f'kernel_ab: worker {self.name} ended (see its error above)')
        return json.loads(line)

    def close(self) -> None:
        if self.process.stdin:
            self.process.stdin.close()
        self.process.wait(30)


def worker() -> None:
    """Serve requests on stdin with the lapping_sim on PYTHONPATH (public API only)."""
    import numpy as np

    from lapping_sim.core.presets import load_preset
    from lapping_sim.core.rig import LappingRig

    settled = None
    for line in sys.stdin:
        request = json.loads(line)
        if request['do'] == 'settle':
            settled = LappingRig(load_preset())
            settled.amplitude = request['amplitude']
            settled.advance(settled.steps_for(SETTLE_SECONDS))
            reply: dict = {'ok': True}
        else:
            rig = settled.copy()
            chunk_steps = rig.steps_for(request['chunk'])
            chunks = max(1, round(request['seconds'] / request['chunk']))
            digest = hashlib.sha256()
            start = time.perf_counter()
            for _ in range(chunks):
                c = rig.advance(chunk_steps)
                if request['digest']:
                    for array in (c.x, c.x_dot, c.force_nondim, c.strobe_time, c.strobe_x,
                                  c.strobe_x_dot):
                        digest.update(np.ascontiguousarray(array).tobytes())
                    digest.update(repr((c.peak_force, c.rms_force, c.min_deflection,
                                        c.max_deflection, c.drive_side_impacts,
                                        c.back_side_impacts, c.status)).encode())
            wall = time.perf_counter() - start
            reply = {'rate': chunks * chunk_steps * rig.grid.step_seconds / wall,
                     'digest': digest.hexdigest()}
        print(json.dumps(reply), flush=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='python benchmarks/kernel_ab.py', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('rev', nargs='?', default='HEAD', help='revision A (default HEAD)')
    parser.add_argument('--patch', type=Path, help='a diff applied to revision A')
    parser.add_argument('--amplitudes', type=float, nargs='+', default=[0.0, 10.0, 16.5],
                        metavar='T_A', help='N m (default 0 10 16.5)')
    parser.add_argument('--rounds', type=int, default=7, help='alternating rounds (default 7)')
    parser.add_argument('--seconds', type=float, default=1.0,
                        help='simulated seconds a round (default 1)')
    parser.add_argument('--chunk', type=float, default=CHUNK_SECONDS,
                        help=f'simulated seconds a chunk (default {CHUNK_SECONDS:g})')
    parser.add_argument('--worker', action='store_true', help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        worker()
        return 0
    from common import load_fields, machine_load  # not in a worker: REV may predate it

    tree = revision_tree(args.rev, args.patch)
    sides = [Side('A', tree, tree / 'numba_cache'),
             Side('B', REPO, CACHE / f'tree-{source_key(REPO)}')]
    figures, load_before = [], machine_load()
    try:
        print(f'A = {args.rev}{f" + {args.patch}" if args.patch else ""}, B = this checkout; '
              f'{args.rounds} rounds of {args.seconds:g} s simulated', flush=True)
        for amplitude in args.amplitudes:
            load = machine_load()
            for side in sides:
                side.ask(do='settle', amplitude=amplitude)
                # compiled and warm before the rounds
                side.ask(do='round', seconds=args.chunk, chunk=args.chunk, digest=False)
            rates: dict[str, list[float]] = {'A': [], 'B': []}
            digests = {}
            for i in range(args.rounds):
                order = sides if i % 2 == 0 else sides[::-1]
                for side in order:
                    reply = side.ask(do='round', seconds=args.seconds, chunk=args.chunk,
                                     digest=i == 0)
                    rates[side.name].append(reply['rate'])
                    digests.setdefault(side.name, reply['digest'])
            ratio = statistics.median(b / a for a, b in zip(rates['A'], rates['B']))
            figures += [f'ratio_{amplitude:g}={ratio:.4g}',
                        f'identical_{amplitude:g}={int(digests["A"] == digests["B"])}']
            print(f'T_a {amplitude:g} N m: A {statistics.median(rates["A"]):.1f}, B '
                  f'{statistics.median(rates["B"]):.1f} simulated s per wall s, B/A {ratio:.3f}; '
                  f'identical chunks: {"yes" if digests["A"] == digests["B"] else "no"}; '
                  f'load {load:.2f} to {machine_load():.2f}', flush=True)
    finally:
        for side in sides:
            side.close()
    print(' '.join(figures) + ' ' + load_fields(load_before))
    return 0


if __name__ == '__main__':
    sys.exit(main())
