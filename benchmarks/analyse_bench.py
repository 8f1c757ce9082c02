"""Memory and speed of the offline analysis on a recorded bag:
`python benchmarks/analyse_bench.py BAG [--plots] [--against REV]`.

Runs `lapping-analyse BAG --json FILE` (with --plots, the figures too) as a child process
and reports its peak resident memory (the kernel's ru_maxrss of that child, from wait4),
the simulated seconds the bag covers (from the first segment's start to the last one's end
in the table it wrote), its wall time and the throughput in simulated seconds per wall
second. With --against REV, the same is measured, right before, for REV's lapping-analyse
(its cli/analyse.py taken from git, run on this checkout's other modules; table and JSON
only), and whether the two tables are the same. The last line is machine-readable
key=value pairs, the 1-minute load average before and after the run among them.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import json
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time

from common import executable, load_fields, machine_load

REPOSITORY = Path(__file__).resolve().parents[1]
ANALYSE_SOURCE = 'src/lapping_sim/lapping_sim/cli/analyse.py'


@dataclass(frozen=True)
class Run:
    """One lapping-analyse child: what it printed and what it took."""

    peak_rss_mb: float
    wall_s: float
    simulated_s: float
    returncode: int
    table: str              # the table lines of its stdout
    document: str           # the JSON file it wrote

    @property
    def throughput(self) -> float:
        """Simulated seconds per wall second."""
        return self.simulated_s / self.wall_s if self.wall_s > 0 else float('nan')


def measure(command: list[str], workdir: Path) -> Run:
    """Run command (a lapping-analyse) with --json into workdir; its peak RSS from wait4."""
    table_json = workdir / 'table.json'
    with open(workdir / 'stdout', 'w') as out, open(workdir / 'stderr', 'w') as err:
        started = time.monotonic()
        child = subprocess.Popen([*command, '--json', str(table_json)], stdout=out, stderr=err)
        _, status, usage = os.wait4(child.pid, 0)
        wall = time.monotonic() - started
    child.returncode = os.waitstatus_to_exitcode(status)
    document = table_json.read_text() if table_json.exists() else '{}'
    segments = json.loads(document).get('segments', [])
    simulated = segments[-1]['end'] - segments[0]['start'] if segments else 0.0
    return Run(usage.ru_maxrss / 1024, wall, simulated, child.returncode,
               table_of((workdir / 'stdout').read_text()), document)


def table_of(stdout: str) -> str:
    """The table lines of lapping-analyse's stdout (those before 'json:' and 'plot:')."""
    return '\n'.join(line for line in stdout.splitlines()
                     if not line.startswith(('json: ', 'plot: ')))


def current_command(bag: str, plots: Path | None) -> list[str]:
    return [executable('lapping-analyse'), bag, '--quiet',
            *(['--plots', str(plots)] if plots else [])]


def revision_command(revision: str, bag: str, workdir: Path) -> list[str]:
    """REV's analyse.py from git, run as a script on this checkout's package."""
    source = subprocess.run(['git', '-C', str(REPOSITORY), 'show', f'{revision}:{ANALYSE_SOURCE}'],
                            capture_output=True, text=True, check=True).stdout
    script = workdir / 'analyse_at_revision.py'
    script.write_text(source)
    return [sys.executable, str(script), bag]


def figures(name: str, run: Run) -> dict[str, float]:
    return {f'{name}_peak_rss_mb': round(run.peak_rss_mb, 1),
            f'{name}_wall_s': round(run.wall_s, 2),
            f'{name}_simulated_s': round(run.simulated_s, 3),
            f'{name}_throughput': round(run.throughput, 3)}


def report(runs: dict[str, Run], load_before: float) -> list[str]:
    """Human-readable lines; the last one is machine-readable key=value pairs."""
    lines, fields = [], {}
    for name, run in runs.items():
        lines.append(f'{name}: exit {run.returncode}, peak RSS {run.peak_rss_mb:.1f} MB, '
                     f'{run.simulated_s:.3f} simulated s in {run.wall_s:.2f} s: '
                     f'{run.throughput:.2f} simulated s per wall s')
        fields.update(figures(name, run))
    if len(runs) == 2:
        same = runs['before'].table == runs['after'].table
        same_json = runs['before'].document == runs['after'].document
        lines.append(f'tables the same: {"yes" if same else "no"}; JSON (table and every '
                     f'verdict) byte for byte the same: {"yes" if same_json else "no"}')
        fields.update(same_table=int(same), same_json=int(same_json))
    lines.append(' '.join(f'{k}={v}' for k, v in fields.items()) + ' '
                 + load_fields(load_before))
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('bag', help='rosbag2 directory recorded from the rig')
    parser.add_argument('--plots', action='store_true', help='draw the figures too')
    parser.add_argument('--against', metavar='REV',
                        help='also measure this git revision\'s lapping-analyse (table only)')
    args = parser.parse_args(argv)
    before = machine_load()
    runs = {}
    with tempfile.TemporaryDirectory(prefix='analyse_bench_') as tmp:
        work = Path(tmp)
        if args.against:
            (work / 'before').mkdir()
            runs['before'] = measure(revision_command(args.against, args.bag, work),
                                     work / 'before')
        (work / 'after').mkdir()
        plots = work / 'plots' if args.plots else None
        runs['after'] = measure(current_command(args.bag, plots), work / 'after')
    for line in report(runs, before):
        print(line, flush=True)
    return 0 if all(run.returncode == 0 for run in runs.values()) else 1


if __name__ == '__main__':
    sys.exit(main())
